#pragma once
/// @file json.h
/// @brief rolab's one JSON model: the ordered value its reports are written with (metrics.json,
/// summaries, study.json) and read back with (parse). Keys keep their insertion (or file) order so
/// files are byte-stable; doubles print with 17 significant digits (round trip), non-finite numbers
/// as null; every number is a double.
#include <filesystem>
#include <map>
#include <limits>
#include <string>
#include <variant>
#include <vector>

namespace rolab::eval {

class Json {
 public:
  using Object = std::vector<std::pair<std::string, Json>>;
  using Array = std::vector<Json>;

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
  /// Parses one JSON value (surrounding white space allowed; \uXXXX escapes become UTF-8, without
  /// surrogate pairs; duplicate keys are kept in order, find() sees the first). Throws
  /// std::runtime_error "WHERE:LINE:COL: what" on malformed text.
  static Json parse(const std::string& text, const std::string& where);
  /// parse() of a whole file; `where` is its path. Throws std::runtime_error when unreadable.
  static Json parseFile(const std::filesystem::path& path);

  /// Object member (created when missing; turns a null into an object).
  Json& operator[](const std::string& key);
  /// Appends to an array (turns a null into an array).
  Json& push(Json v);
  bool isObject() const;
  bool isArray() const { return std::holds_alternative<Array>(v_); }
  bool isNull() const { return std::holds_alternative<std::nullptr_t>(v_); }
  bool isBool() const { return std::holds_alternative<bool>(v_); }
  bool isNumber() const { return std::holds_alternative<double>(v_); }
  bool isString() const { return std::holds_alternative<std::string>(v_); }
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
  /// The boolean, or false when this is not a boolean.
  bool boolean() const {
    const bool* b = std::get_if<bool>(&v_);
    return b != nullptr && *b;
  }
  /// The string, or an empty one when this is not a string.
  const std::string& text() const;
  /// The elements of an array (empty for any other value).
  const Array& items() const;
  /// The members of an object in order (empty for any other value).
  const Object& members() const;
  /// Member `key`'s number (NaN when missing or not a number) and text (empty likewise).
  double number(const std::string& key) const {
    const Json* j = find(key);
    return j != nullptr ? j->number() : std::numeric_limits<double>::quiet_NaN();
  }
  std::string text(const std::string& key) const {
    const Json* j = find(key);
    return j != nullptr ? j->text() : std::string();
  }

 private:
  class Parser;
  void dumpTo(std::string& out, int indent, int depth) const;
  std::variant<std::nullptr_t, bool, double, std::string, Object, Array> v_;
};

}  // namespace rolab::eval
