#include "mhbs/io/json.hpp"

#include <charconv>
#include <cmath>

namespace mhbs::io {

Json& Json::operator[](const std::string& key) {
  if (std::holds_alternative<std::nullptr_t>(v_)) v_ = Object{};
  auto& obj = std::get<Object>(v_);
  for (auto& [k, v] : obj)
    if (k == key) return v;
  obj.emplace_back(key, Json());
  return obj.back().second;
}

const Json* Json::find(const std::string& key) const {
  if (!is_object()) return nullptr;
  for (const auto& [k, v] : std::get<Object>(v_))
    if (k == key) return &v;
  return nullptr;
}

void Json::push_back(Json v) {
  if (std::holds_alternative<std::nullptr_t>(v_)) v_ = Array{};
  std::get<Array>(v_).push_back(std::move(v));
}

namespace {
void escape(std::string& out, const std::string& s) {
  out += '"';
  for (char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  out += '"';
}
}  // namespace

void Json::dump_to(std::string& out, int indent, int level) const {
  std::string pad, end;
  if (indent > 0) {
    pad.assign(static_cast<size_t>(indent * (level + 1)) + 1, ' ');
    pad[0] = '\n';
    end.assign(static_cast<size_t>(indent * level) + 1, ' ');
    end[0] = '\n';
  }
  if (std::holds_alternative<std::nullptr_t>(v_)) out += "null";
  else if (auto* b = std::get_if<bool>(&v_)) out += *b ? "true" : "false";
  else if (auto* d = std::get_if<double>(&v_)) {
    if (!std::isfinite(*d)) out += "null";
    else {
      char buf[32];
      auto r = std::to_chars(buf, buf + sizeof buf, *d);
      out.append(buf, r.ptr);
    }
  } else if (auto* s = std::get_if<std::string>(&v_)) escape(out, *s);
  else if (auto* a = std::get_if<Array>(&v_)) {
    if (a->empty()) { out += "[]"; return; }
    out += "[";
    for (size_t i = 0; i < a->size(); ++i) {
      out += i ? "," : "";
      out += pad;
      (*a)[i].dump_to(out, indent, level + 1);
    }
    out += end;
    out += "]";
  } else {
    const auto& o = std::get<Object>(v_);
    if (o.empty()) { out += "{}"; return; }
    out += "{";
    for (size_t i = 0; i < o.size(); ++i) {
      out += i ? "," : "";
      out += pad;
      escape(out, o[i].first);
      out += indent > 0 ? ": " : ":";
      o[i].second.dump_to(out, indent, level + 1);
    }
    out += end;
    out += "}";
  }
}

std::string Json::dump(int indent) const {
  std::string out;
  dump_to(out, indent, 0);
  return out;
}

}  // namespace mhbs::io
