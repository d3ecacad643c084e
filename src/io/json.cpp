#include "mhbs/io/json.hpp"

#include "mhbs/core/error.hpp"
#include "mhbs/core/files.hpp"

namespace mhbs::io {

const Json* find(const Json& j, const std::string& key) {
  if (!j.is_object()) return nullptr;
  const auto it = j.find(key);
  return it == j.end() ? nullptr : &*it;
}

double number_or(const Json& j, const std::string& key, double def) {
  const Json* v = find(j, key);
  return v && v->is_number() ? v->get<double>() : def;
}

std::string string_or(const Json& j, const std::string& key, const std::string& def) {
  const Json* v = find(j, key);
  return v && v->is_string() ? v->get<std::string>() : def;
}

bool bool_or(const Json& j, const std::string& key, bool def) {
  const Json* v = find(j, key);
  return v && v->is_boolean() ? v->get<bool>() : def;
}

Json parse_json(const std::string& text, const std::string& origin) {
  try {
    return Json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte is 1-based; name the line and column as the TOML errors do
    size_t line = 1, col = 1;
    for (size_t k = 0; k + 1 < e.byte && k < text.size(); ++k) {
      if (text[k] == '\n') { ++line; col = 1; } else { ++col; }
    }
    std::string what = e.what();
    if (const auto at = what.find("syntax error"); at != std::string::npos) what = what.substr(at);
    throw Error(origin + ":" + std::to_string(line) + ":" + std::to_string(col) + ": invalid JSON: " + what);
  }
}

Json read_json(const std::string& path) { return parse_json(read_file(path), path); }

std::string dump(const Json& j) { return j.dump(2, ' ', false, Json::error_handler_t::replace); }

}  // namespace mhbs::io
