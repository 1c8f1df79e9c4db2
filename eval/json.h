#pragma once
/// @file json.h
/// @brief A small ordered JSON value for rolab's reports (metrics.json, summaries). Keys keep their
/// insertion order so files are byte-stable; doubles print with 17 significant digits (round trip),
/// non-finite numbers as null.
#include <map>
#include <limits>
#include <string>
#include <variant>
#include <vector>

namespace rolab::eval {

class Json {
 public:
  Json() : v_(nullptr) {}
  Json(double d) : v_(d) {}
  Json(int i) : v_(static_cast<double>(i)) {}
  Json(long i) : v_(static_cast<double>(i)) {}
  Json(long long i) : v_(static_cast<double>(i)) {}
  Json(unsigned long i) : v_(static_cast<double>(i)) {}
  Json(unsigned long long i) : v_(static_cast<double>(i)) {}
  Json(bool b) : v_(b) {}
  Json(const char* s) : v_(std::string(s)) {}
  Json(std::string s) : v_(std::move(s)) {}

  static Json object();
  static Json array();

  /// Object member (created when missing; turns a null into an object).
  Json& operator[](const std::string& key);
  /// Appends to an array (turns a null into an array).
  Json& push(Json v);
  bool isObject() const;
  std::string dump(int indent = 2) const;
  /// Object member `key`, or nullptr (not an object, or no such key).
  const Json* find(const std::string& key) const {
    const Object* o = std::get_if<Object>(&v_);
    if (o == nullptr) return nullptr;
    for (const auto& [k, v] : *o) {
      if (k == key) return &v;
    }
    return nullptr;
  }
  /// The number, or NaN when this is not a number.
  double number() const {
    const double* d = std::get_if<double>(&v_);
    return d != nullptr ? *d : std::numeric_limits<double>::quiet_NaN();
  }

 private:
  using Object = std::vector<std::pair<std::string, Json>>;
  using Array = std::vector<Json>;
  void dumpTo(std::string& out, int indent, int depth) const;
  std::variant<std::nullptr_t, bool, double, std::string, Object, Array> v_;
};

}  // namespace rolab::eval
