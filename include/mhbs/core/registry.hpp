// The one name -> factory table behind every swappable model (design.md §1): a TOML
// `type = "..."` string selects an entry; unknown names are refused with the valid ones.
//   const Registry<std::unique_ptr<DragLaw>, Args...> kDragLaws{"drag law", {{"gidaspow", make}, ...}};
#pragma once
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "mhbs/core/error.hpp"

namespace mhbs {

/// Entries in registration order; the first is the default where a default applies.
template <class Product, class... Args>
class Registry {
 public:
  using Factory = std::function<Product(Args...)>;
  Registry(std::string what, std::vector<std::pair<std::string, Factory>> entries)
      : what_(std::move(what)), entries_(std::move(entries)) {}

  std::vector<std::string> names() const {
    std::vector<std::string> v;
    for (const auto& e : entries_) v.push_back(e.first);
    return v;
  }
  bool has(const std::string& name) const {
    for (const auto& e : entries_)
      if (e.first == name) return true;
    return false;
  }
  /// The product of entry `name`; ConfigError naming the valid entries otherwise.
  Product make(const std::string& name, Args... args) const {
    for (const auto& e : entries_)
      if (e.first == name) return e.second(std::forward<Args>(args)...);
    std::string valid;
    for (const auto& e : entries_) valid += (valid.empty() ? "" : ", ") + e.first;
    throw ConfigError("unknown " + what_ + " '" + name + "'; expected one of: " + valid);
  }

 private:
  std::string what_;
  std::vector<std::pair<std::string, Factory>> entries_;
};

}  // namespace mhbs
