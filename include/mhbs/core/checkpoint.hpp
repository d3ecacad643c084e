// Checkpoints: a binary file of named blobs ("dem", "fluid", "scene"...), with a magic
// number, a format version and a checksum, written atomically. A file from another format
// version, truncated or corrupted, is refused with a message saying which.
#pragma once
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "mhbs/core/error.hpp"

namespace mhbs {

constexpr uint32_t kCheckpointFormat = 4;  // bump whenever a blob layout changes

class BinaryWriter {
 public:
  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    buf_.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  template <class T>
  void put_vec(const std::vector<T>& v) {
    put<uint64_t>(v.size());
    if (!v.empty()) buf_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  void put_str(const std::string& s) {
    put<uint64_t>(s.size());
    buf_ += s;
  }
  const std::string& data() const { return buf_; }

 private:
  std::string buf_;
};

class BinaryReader {
 public:
  BinaryReader(const std::string& data, std::string what) : d_(data), what_(std::move(what)) {}
  template <class T>
  T get() {
    static_assert(std::is_trivially_copyable_v<T>);
    need(sizeof(T));
    T v;
    std::memcpy(&v, d_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  template <class T>
  std::vector<T> get_vec() {
    const auto n = get<uint64_t>();
    if (n > (d_.size() - pos_) / sizeof(T)) fail();
    std::vector<T> v(n);
    if (n) std::memcpy(v.data(), d_.data() + pos_, n * sizeof(T));
    pos_ += n * sizeof(T);
    return v;
  }
  std::string get_str() {
    const auto n = get<uint64_t>();
    need(n);
    std::string s = d_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  bool done() const { return pos_ == d_.size(); }

 private:
  void need(size_t n) const {
    if (n > d_.size() - pos_) fail();
  }
  [[noreturn]] void fail() const { throw Error(what_ + ": checkpoint data ends early (corrupt file)"); }
  const std::string& d_;
  std::string what_;
  size_t pos_ = 0;
};

struct Checkpoint {
  std::string scene;  ///< scene type that wrote it
  std::string stage;  ///< stage name at which it was written
  std::vector<std::pair<std::string, std::string>> blobs;
  const std::string* blob(const std::string& name) const;
  void set(const std::string& name, std::string data);
};

void write_checkpoint(const std::string& path, const Checkpoint& c);
Checkpoint read_checkpoint(const std::string& path);

}  // namespace mhbs
