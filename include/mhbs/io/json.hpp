// A small ordered JSON value for summaries and manifests (keys keep insertion order).
#pragma once
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace mhbs::io {

class Json {
 public:
  using Object = std::vector<std::pair<std::string, Json>>;
  using Array = std::vector<Json>;
  Json() : v_(nullptr) {}
  Json(std::nullptr_t) : v_(nullptr) {}
  Json(bool b) : v_(b) {}
  Json(double d) : v_(d) {}
  Json(int i) : v_(static_cast<double>(i)) {}
  Json(long i) : v_(static_cast<double>(i)) {}
  Json(long long i) : v_(static_cast<double>(i)) {}
  Json(unsigned long i) : v_(static_cast<double>(i)) {}
  Json(const char* s) : v_(std::string(s)) {}
  Json(std::string s) : v_(std::move(s)) {}
  Json(Array a) : v_(std::move(a)) {}
  static Json object() { Json j; j.v_ = Object{}; return j; }
  static Json array() { Json j; j.v_ = Array{}; return j; }

  /// Object member access; inserts (turning null into an object) if missing.
  Json& operator[](const std::string& key);
  const Json* find(const std::string& key) const;
  void push_back(Json v);
  bool is_object() const { return std::holds_alternative<Object>(v_); }
  bool is_array() const { return std::holds_alternative<Array>(v_); }
  bool is_number() const { return std::holds_alternative<double>(v_); }
  bool is_string() const { return std::holds_alternative<std::string>(v_); }
  bool is_null() const { return std::holds_alternative<std::nullptr_t>(v_); }
  double number() const { return std::get<double>(v_); }
  const std::string& str() const { return std::get<std::string>(v_); }
  const Array& items() const { return std::get<Array>(v_); }
  Array& items() { return std::get<Array>(v_); }
  const Object& members() const { return std::get<Object>(v_); }
  /// Member `key` as a number / string, or `def` when missing or of another type.
  double number_or(const std::string& key, double def) const;
  std::string string_or(const std::string& key, const std::string& def) const;
  bool bool_or(const std::string& key, bool def) const;

  /// Parse JSON text; throws Error naming `origin` and the offset on bad input.
  static Json parse(const std::string& text, const std::string& origin);
  /// Read and parse a file; throws Error naming the file.
  static Json read_file(const std::string& path);

  /// Serialise; non-finite numbers become null (JSON has no NaN).
  std::string dump(int indent = 2) const;

 private:
  void dump_to(std::string& out, int indent, int level) const;
  std::variant<std::nullptr_t, bool, double, std::string, Array, Object> v_;
};

}  // namespace mhbs::io
