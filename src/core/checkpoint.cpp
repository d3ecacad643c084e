#include "mhbs/core/checkpoint.hpp"

#include <filesystem>

#include <fmt/format.h>

#include "mhbs/core/files.hpp"

namespace mhbs {
namespace {

constexpr char kMagic[8] = {'M', 'H', 'B', 'S', 'C', 'K', 'P', 'T'};

uint64_t fnv1a(const std::string& s) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

}  // namespace

const std::string* Checkpoint::blob(const std::string& name) const {
  for (const auto& [k, v] : blobs)
    if (k == name) return &v;
  return nullptr;
}

void Checkpoint::set(const std::string& name, std::string data) {
  for (auto& [k, v] : blobs)
    if (k == name) { v = std::move(data); return; }
  blobs.emplace_back(name, std::move(data));
}

void write_checkpoint(const std::string& path, const Checkpoint& c) {
  BinaryWriter payload;
  payload.put_str(MHBS_VERSION);
  payload.put_str(c.scene);
  payload.put_str(c.stage);
  payload.put<uint64_t>(c.blobs.size());
  for (const auto& [k, v] : c.blobs) {
    payload.put_str(k);
    payload.put_str(v);
  }
  BinaryWriter file;
  std::string out(kMagic, sizeof kMagic);
  file.put<uint32_t>(kCheckpointFormat);
  file.put<uint64_t>(payload.data().size());
  out += file.data();
  out += payload.data();
  BinaryWriter tail;
  tail.put<uint64_t>(fnv1a(payload.data()));
  out += tail.data();
  write_file_atomic(path, out);
}

Checkpoint read_checkpoint(const std::string& path) {
  if (!std::filesystem::exists(path)) throw Error("cannot open checkpoint " + path);
  const std::string d = read_file(path);
  if (d.size() < sizeof kMagic + 12 || d.compare(0, sizeof kMagic, kMagic, sizeof kMagic) != 0)
    throw Error(path + " is not an mhbs checkpoint");
  BinaryReader head(d, path);
  for (size_t k = 0; k < sizeof kMagic; ++k) head.get<char>();
  const auto format = head.get<uint32_t>();
  if (format != kCheckpointFormat)
    throw Error(fmt::format("{} has checkpoint format {}; this mhbs (" MHBS_VERSION ") reads format {}. "
                       "Rerun the stage that wrote it with this version.", path.c_str(), format, kCheckpointFormat));
  const auto size = head.get<uint64_t>();
  const size_t start = sizeof kMagic + 12;
  if (d.size() != start + size + 8)
    throw Error(fmt::format("{} is truncated or has trailing data ({} bytes, expected {})", path.c_str(),
                       d.size(), static_cast<size_t>(start + size + 8)));
  const std::string payload = d.substr(start, size);
  uint64_t stored;
  std::memcpy(&stored, d.data() + start + size, 8);
  if (stored != fnv1a(payload)) throw Error(path + " fails its checksum (corrupt checkpoint)");
  BinaryReader r(payload, path);
  Checkpoint c;
  const std::string version = r.get_str();
  c.scene = r.get_str();
  c.stage = r.get_str();
  const auto nb = r.get<uint64_t>();
  for (uint64_t k = 0; k < nb; ++k) {
    std::string name = r.get_str();
    std::string blob = r.get_str();
    c.blobs.emplace_back(std::move(name), std::move(blob));
  }
  (void)version;
  return c;
}

}  // namespace mhbs
