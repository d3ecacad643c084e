// JSON for summaries, manifests and fits: nlohmann::ordered_json (keys keep insertion
// order), plus the few lookups the code needs with a default and errors that name the file.
// Numbers keep full precision (shortest round-trip form); NaN and infinities become null.
#pragma once
#include <string>

#include <nlohmann/json.hpp>

namespace mhbs::io {

using Json = nlohmann::ordered_json;

/// Member `key` of an object, or nullptr when `j` is not an object or has no such member.
const Json* find(const Json& j, const std::string& key);
/// Member `key` as a number / string / boolean, or `def` when missing or of another type.
double number_or(const Json& j, const std::string& key, double def);
std::string string_or(const Json& j, const std::string& key, const std::string& def);
bool bool_or(const Json& j, const std::string& key, bool def);

/// Parse JSON text; throws Error naming `origin` and the position on bad input.
Json parse_json(const std::string& text, const std::string& origin);
/// Read and parse a file; throws Error naming the file.
Json read_json(const std::string& path);
/// Indented text (2 spaces); invalid UTF-8 in strings is replaced, never an exception.
std::string dump(const Json& j);

}  // namespace mhbs::io
