#include "mhbs/io/json.hpp"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "mhbs/core/error.hpp"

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


double Json::number_or(const std::string& key, double def) const {
  const Json* j = find(key);
  return j && j->is_number() ? j->number() : def;
}

std::string Json::string_or(const std::string& key, const std::string& def) const {
  const Json* j = find(key);
  return j && j->is_string() ? j->str() : def;
}

bool Json::bool_or(const std::string& key, bool def) const {
  const Json* j = find(key);
  return j && std::holds_alternative<bool>(j->v_) ? std::get<bool>(j->v_) : def;
}

namespace {

// Recursive-descent reader for the JSON this program writes (and any standard JSON).
class Reader {
 public:
  Reader(const std::string& t, const std::string& origin) : t_(t), origin_(origin) {}
  Json document() {
    Json v = value(0);
    ws();
    if (i_ != t_.size()) fail("trailing characters after the JSON value");
    return v;
  }

 private:
  const std::string& t_;
  const std::string& origin_;
  size_t i_ = 0;

  [[noreturn]] void fail(const std::string& what) const {
    size_t line = 1;
    for (size_t k = 0; k < i_ && k < t_.size(); ++k) line += t_[k] == '\n';
    throw Error(origin_ + ":" + std::to_string(line) + ": invalid JSON: " + what);
  }
  void ws() {
    while (i_ < t_.size() && (t_[i_] == ' ' || t_[i_] == '\n' || t_[i_] == '\t' || t_[i_] == '\r')) ++i_;
  }
  bool literal(const char* w) {
    const size_t n = std::char_traits<char>::length(w);
    if (t_.compare(i_, n, w) != 0) return false;
    i_ += n;
    return true;
  }
  Json value(int depth) {
    if (depth > 200) fail("nested too deeply");
    ws();
    if (i_ >= t_.size()) fail("unexpected end of input");
    const char c = t_[i_];
    if (c == '{') return object(depth);
    if (c == '[') return array(depth);
    if (c == '"') return Json(string());
    if (literal("true")) return Json(true);
    if (literal("false")) return Json(false);
    if (literal("null")) return Json();
    return Json(number());
  }
  Json object(int depth) {
    ++i_;
    Json o = Json::object();
    ws();
    if (i_ < t_.size() && t_[i_] == '}') { ++i_; return o; }
    for (;;) {
      ws();
      if (i_ >= t_.size() || t_[i_] != '"') fail("expected a member name");
      std::string k = string();
      ws();
      if (i_ >= t_.size() || t_[i_] != ':') fail("expected ':' after \"" + k + "\"");
      ++i_;
      o[k] = value(depth + 1);
      ws();
      if (i_ < t_.size() && t_[i_] == ',') { ++i_; continue; }
      if (i_ < t_.size() && t_[i_] == '}') { ++i_; return o; }
      fail("expected ',' or '}'");
    }
  }
  Json array(int depth) {
    ++i_;
    Json a = Json::array();
    ws();
    if (i_ < t_.size() && t_[i_] == ']') { ++i_; return a; }
    for (;;) {
      a.push_back(value(depth + 1));
      ws();
      if (i_ < t_.size() && t_[i_] == ',') { ++i_; continue; }
      if (i_ < t_.size() && t_[i_] == ']') { ++i_; return a; }
      fail("expected ',' or ']'");
    }
  }
  std::string string() {
    ++i_;
    std::string s;
    while (i_ < t_.size() && t_[i_] != '"') {
      char c = t_[i_++];
      if (c != '\\') { s += c; continue; }
      if (i_ >= t_.size()) break;
      c = t_[i_++];
      switch (c) {
        case 'n': s += '\n'; break;
        case 't': s += '\t'; break;
        case 'r': s += '\r'; break;
        case 'b': s += '\b'; break;
        case 'f': s += '\f'; break;
        case 'u': {
          if (i_ + 4 > t_.size()) fail("short \\u escape");
          const unsigned cp = static_cast<unsigned>(std::strtoul(t_.substr(i_, 4).c_str(), nullptr, 16));
          i_ += 4;
          if (cp < 0x80) s += static_cast<char>(cp);
          else if (cp < 0x800) { s += static_cast<char>(0xC0 | (cp >> 6)); s += static_cast<char>(0x80 | (cp & 0x3F)); }
          else {
            s += static_cast<char>(0xE0 | (cp >> 12));
            s += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
            s += static_cast<char>(0x80 | (cp & 0x3F));
          }
          break;
        }
        default: s += c;
      }
    }
    if (i_ >= t_.size()) fail("unterminated string");
    ++i_;
    return s;
  }
  double number() {
    const char* begin = t_.c_str() + i_;
    char* end = nullptr;
    const double d = std::strtod(begin, &end);
    if (end == begin) fail(std::string("unexpected character '") + t_[i_] + "'");
    i_ += static_cast<size_t>(end - begin);
    return d;
  }
};

}  // namespace

Json Json::parse(const std::string& text, const std::string& origin) { return Reader(text, origin).document(); }

Json Json::read_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error("cannot read " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  return parse(ss.str(), path);
}

}  // namespace mhbs::io
