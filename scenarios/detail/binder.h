#pragma once
/// @file binder.h
/// @brief Internal to scenarios/ (yaml-cpp must not leak into other modules): a table-driven
/// binding between YAML maps and the option structs each module declares (sim/sim_options.h,
/// estimator/options.h, render/render_options.h).
///
/// A Section<T> is a list of Field<T>s. Each field knows its key, how to read and validate its
/// node into a T, and how to write its value back, so loading, dumping and checking --set paths
/// all come from one table. Adding a key is one line in a section table:
///   F::value("rate_hz", &UwbConfig::rate_hz, positive())
#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <type_traits>
#include <unordered_map>
#include <utility>
#include <vector>

#include "core/types.h"
#include "scenarios/keys.h"

namespace rolab::scenarios {
class ScenarioError;
}

namespace rolab::scenarios::detail {

/// A yaml-cpp parse error as a ScenarioError at its 1-based line and column (0:0 when yaml-cpp
/// gives no position). yaml-cpp 0.7 calls its nesting guard "bad file"; that one is reworded.
ScenarioError fromYaml(const std::string& file, const YAML::Exception& e);

// --------------------------------------------------------------------------- error positions ----

/// A node that did not come from the file (a --set value, a map made to hold one, or the value of
/// an overlay file's key) and where errors inside it are reported.
struct Origin {
  YAML::Node root;   ///< the node and everything below it
  std::string file;  ///< e.g. "--set", or the overlay file
  int line = 0;      ///< e.g. the 1-based position of the override
  int column = 1;    ///< 1-based column of the root's first character
  /// The nodes carry their own positions in `file` (they were parsed from it: an overlay file);
  /// line and column are then unused, and an empty value is reported at its key as in the file.
  bool marks = false;
};

/// A node being read: the node, the key it hangs under (none for list entries) and its dotted
/// path for messages ("sensors.uwb.sigma_m", "beacons.2.id").
struct Cursor {
  YAML::Node node;
  YAML::Node key;
  std::string path;

  // YAML::Node's operator= writes through to the node it refers to (it does not rebind the
  // handle), so assigning a Cursor would silently rewrite the tree. Copy-construct instead.
  Cursor& operator=(const Cursor&) = delete;

  Cursor child(const YAML::Node& child_key, const YAML::Node& child_node,
               std::string_view name) const;
  /// The index-th element of a list, or this cursor when there is none.
  Cursor entry(std::size_t index) const;
  /// The value under `name` (its first occurrence), or this cursor when the key is absent.
  Cursor at(std::string_view name) const;
};

/// Turns a node into a "file:line:col" position and throws ScenarioError there.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}
  void addOrigin(Origin origin) { origins_.push_back(std::move(origin)); }

  /// Throws at the cursor's node, prefixing the message with its path ("robot.speed_mps: ...").
  [[noreturn]] void fail(const Cursor& at, const std::string& message) const;
  /// Throws at `node` with the message as is. An empty value is reported at `key` instead,
  /// because yaml-cpp marks an implicit null at the token after it.
  [[noreturn]] void failAt(const YAML::Node& node, const std::string& message,
                           const YAML::Node& key = YAML::Node()) const;

 private:
  bool locate(const YAML::Node& node, std::string* file, int* line, int* column) const;

  std::string file_;
  std::vector<Origin> origins_;
};

/// "nothing", "a list", "a map", "'abc'" or "'7' (quoted, so text)": what the user wrote.
std::string describe(const YAML::Node& node);

// ---------------------------------------------------------------------------------- codecs ----

// Each value type has readValue (throws on a wrong type), writeValue (reads back exactly) and
// showValue (for messages). Overloads rather than a traits template: one line per type.
void readValue(const Reader& reader, const Cursor& at, double& out);
void readValue(const Reader& reader, const Cursor& at, int& out);
void readValue(const Reader& reader, const Cursor& at, std::uint32_t& out);
void readValue(const Reader& reader, const Cursor& at, std::uint64_t& out);
void readValue(const Reader& reader, const Cursor& at, bool& out);
void readValue(const Reader& reader, const Cursor& at, std::string& out);
void readValue(const Reader& reader, const Cursor& at, Vec2& out);

void writeValue(YAML::Emitter& out, double value);
void writeValue(YAML::Emitter& out, int value);
void writeValue(YAML::Emitter& out, std::uint32_t value);
void writeValue(YAML::Emitter& out, std::uint64_t value);
void writeValue(YAML::Emitter& out, bool value);
void writeValue(YAML::Emitter& out, const std::string& value);
void writeValue(YAML::Emitter& out, const Vec2& value);

std::string showValue(double value);
std::string showValue(int value);
std::string showValue(std::uint32_t value);
std::string showValue(std::uint64_t value);
std::string showValue(const std::string& value);
std::string showValue(const Vec2& value);

// ---------------------------------------------------------------------------------- checks ----

/// A check and a printable description of what it accepts, as `rolab keys` prints it ("> 0",
/// "[0, 1]", "not empty"). Empty (false) when a key takes any value of its type.
template <class Signature>
class Described;

template <class R, class... A>
class Described<R(A...)> {
 public:
  Described() = default;
  template <class Fn>
  Described(std::string accepts, Fn fn) : accepts_(std::move(accepts)), fn_(std::move(fn)) {}

  explicit operator bool() const { return static_cast<bool>(fn_); }
  R operator()(A... args) const { return fn_(std::forward<A>(args)...); }
  const std::string& accepts() const { return accepts_; }

 private:
  std::string accepts_;
  std::function<R(A...)> fn_;
};

/// A value check: returns "" when the value is acceptable, else the complete message
/// ("must be > 0, got -1").
template <class V>
using Check = Described<std::string(const V&)>;

Check<double> positive();
Check<double> nonNegative();
Check<double> probability();  ///< in (0, 1]
Check<int> evenAtLeast(int min);
Check<std::string> nonEmpty();

template <class I>
Check<I> atLeast(I min) {
  return {">= " + showValue(min), [min](const I& v) {
            return v >= min ? std::string() : "must be >= " + showValue(min) + ", got " + showValue(v);
          }};
}

/// In [min, max]; below min gives atLeast's message.
template <class I>
Check<I> atLeastAtMost(I min, I max) {
  return {"[" + showValue(min) + ", " + showValue(max) + "]", [min, max](const I& v) {
            if (v < min) return atLeast(min)(v);
            return v <= max ? std::string() : "must be <= " + showValue(max) + ", got " + showValue(v);
          }};
}

/// Checks a whole list after its entries are read (uniqueness, non-emptiness).
template <class U>
using ListCheck = Described<void(const Reader&, const Cursor& list, const std::vector<U>&)>;

template <class U>
ListCheck<U> notEmptyList(std::string what) {
  return {"not empty", [what](const Reader& reader, const Cursor& list, const std::vector<U>& items) {
            if (items.empty()) reader.fail(list, "expected at least one " + what);
          }};
}

/// Runs `first`, then `second` (e.g. non-empty, then unique).
template <class U>
ListCheck<U> allOf(ListCheck<U> first, ListCheck<U> second) {
  return {first.accepts() + ", " + second.accepts(),
          [first, second](const Reader& reader, const Cursor& list, const std::vector<U>& items) {
            first(reader, list, items);
            second(reader, list, items);
          }};
}

/// Rejects two entries with the same key(entry): the first entry whose key an earlier one has, and
/// the first of those earlier ones. One pass with a hash map (key_of is called once per entry), so
/// a list of 10^5 beacons costs 10^5 lookups, not 10^10 comparisons.
template <class U, class KeyOf>
ListCheck<U> uniqueBy(std::string key_name, std::string what, KeyOf key_of) {
  return {"unique " + key_name, [key_name, what, key_of](const Reader& reader, const Cursor& list,
                                                         const std::vector<U>& items) {
            using Key = std::remove_cvref_t<std::invoke_result_t<KeyOf, const U&>>;
            std::unordered_map<Key, std::size_t> first;
            first.reserve(items.size());
            for (std::size_t i = 0; i < items.size(); ++i) {
              const auto [at, inserted] = first.emplace(key_of(items[i]), i);
              if (inserted) continue;
              reader.fail(list.entry(i).at(key_name), "duplicate " + what + " " + showValue(at->first) +
                                                          " (also used by " + list.entry(at->second).path + ")");
            }
          }};
}

/// The type of a leaf as `rolab keys` prints it.
template <class V>
std::string typeName();
template <>
inline std::string typeName<double>() { return "number"; }
template <>
inline std::string typeName<int>() { return "integer"; }
template <>
inline std::string typeName<std::uint32_t>() { return "integer"; }
template <>
inline std::string typeName<std::uint64_t>() { return "integer"; }
template <>
inline std::string typeName<bool>() { return "bool"; }
template <>
inline std::string typeName<std::string>() { return "text"; }
template <>
inline std::string typeName<Vec2>() { return "[x, y]"; }

/// What any value of the type already is: unsigned integers are >= 0.
template <class V>
std::string implicitRange() {
  return std::is_unsigned_v<V> && !std::is_same_v<V, bool> ? ">= 0" : "";
}

// ---------------------------------------------------------------------------------- tables ----

/// What a key holds; --set paths are checked against this without touching any struct.
enum class Shape { kLeaf, kSection, kSectionList, kLeafList };

class SectionBase;

struct FieldInfo {
  std::string key;
  Shape shape = Shape::kLeaf;
  const SectionBase* child = nullptr;  ///< for kSection and kSectionList
  bool required = false;
  bool early = false;  ///< read before the other keys (e.g. version: a newer file's keys differ)
  // What `rolab keys` prints (scenarios/keys.h): type and range come with the field's factory and
  // check, unit and meaning from doc().
  std::string type;     ///< "number", "choice", "list", ... (KeyDoc::type)
  std::string range;    ///< the check's description, or a choice's names ("mc|sog")
  std::string unit;     ///< "m", "Hz", ...
  std::string meaning;  ///< one line
  bool listed = true;   ///< false: a key refused with a pointer elsewhere (Fields::refused); not listed
};

/// The untyped view of a section: its keys and what they hold.
class SectionBase {
 public:
  virtual ~SectionBase() = default;
  const std::vector<FieldInfo>& fields() const { return infos_; }
  const FieldInfo* find(std::string_view key) const;
  std::vector<std::string> keys() const;
  /// The section's value in a default-constructed struct, as YAML (the defaults `rolab keys` prints).
  virtual std::string defaultsYaml() const = 0;

 protected:
  /// One key/value pair of a map being read; field is npos for an unknown key.
  struct Entry {
    YAML::Node key, value;
    std::size_t field;  ///< index into fields(), npos for an unknown key
    YAML::Node first;   ///< the earlier key of the same name, when repeated
    bool repeated = false;
  };
  /// The map's pairs in document order. Throws only when the node is not a map (null is an empty
  /// map: "odometry:" with every key commented out keeps the defaults) or a key is not a name.
  std::vector<Entry> entries(const Reader& reader, const Cursor& at) const;
  /// Throws for an unknown or repeated key.
  void checkKey(const Reader& reader, const Entry& entry) const;
  void checkRequired(const Reader& reader, const Cursor& at, const std::vector<Entry>& seen) const;

  std::vector<FieldInfo> infos_;
};

template <class T>
struct Field {
  FieldInfo info;
  std::function<void(const Reader&, const Cursor&, T&)> read;
  std::function<void(YAML::Emitter&, const T&)> write;

  /// The key's unit ("m", "Hz", "rad/s"; "" for none) and one line of what it means, for
  /// `rolab keys`: F::value("rate_hz", &UwbConfig::rate_hz, positive()).doc("Hz", "ranging slots per second").
  Field doc(std::string unit, std::string meaning) && {
    info.unit = std::move(unit);
    info.meaning = std::move(meaning);
    return std::move(*this);
  }
};

template <class T>
Field<T> required(Field<T> field) {
  field.info.required = true;
  return field;
}

template <class T>
Field<T> early(Field<T> field) {
  field.info.early = true;
  return field;
}

template <class T>
class Section : public SectionBase {
 public:
  /// Runs after all keys are read: cross-field checks and derived defaults.
  using Finish = std::function<void(const Reader&, const Cursor&, T&)>;

  explicit Section(std::vector<Field<T>> fields, Finish finish = {})
      : fields_(std::move(fields)), finish_(std::move(finish)) {
    for (const Field<T>& f : fields_) infos_.push_back(f.info);
  }

  /// Reads the map at `at` into `out`; keys that are absent keep out's current values.
  void read(const Reader& reader, const Cursor& at, T& out) const {
    const std::vector<Entry> all = entries(reader, at);
    for (const Entry& e : all) {
      if (e.field != npos && fields_[e.field].info.early && !e.repeated) readEntry(reader, at, e, out);
    }
    for (const Entry& e : all) {
      checkKey(reader, e);
      if (!fields_[e.field].info.early) readEntry(reader, at, e, out);
    }
    checkRequired(reader, at, all);
    if (finish_) finish_(reader, at, out);
  }

  void write(YAML::Emitter& out, const T& value) const {
    out << YAML::BeginMap;
    for (const Field<T>& f : fields_) {
      out << YAML::Key << f.info.key << YAML::Value;
      f.write(out, value);
    }
    out << YAML::EndMap;
  }

  std::string defaultsYaml() const override {
    YAML::Emitter out;
    write(out, T{});
    return out.c_str();
  }

  const std::vector<Field<T>>& fieldList() const { return fields_; }

 private:
  static constexpr std::size_t npos = static_cast<std::size_t>(-1);

  void readEntry(const Reader& reader, const Cursor& at, const Entry& e, T& out) const {
    fields_[e.field].read(reader, at.child(e.key, e.value, fields_[e.field].info.key), out);
  }

  std::vector<Field<T>> fields_;
  Finish finish_;
};

/// The type a projection reaches inside T (a member pointer or a lambda returning a reference).
template <class T, class Proj>
using Member = std::remove_cvref_t<std::invoke_result_t<Proj, T&>>;

/// Field factories for sections over T: `using F = Fields<UwbConfig>;`.
template <class T>
struct Fields {
  /// A scalar (or [x, y]) leaf, read with readValue and checked with `check`.
  template <class Proj, class V = Member<T, Proj>>
  static Field<T> value(std::string key, Proj proj, std::type_identity_t<Check<V>> check = {}) {
    return {info(std::move(key), Shape::kLeaf, nullptr, typeName<V>(), check ? check.accepts() : implicitRange<V>()),
            [proj, check](const Reader& reader, const Cursor& at, T& obj) {
              V v{};
              readValue(reader, at, v);
              if (check) {
                if (const std::string problem = check(v); !problem.empty()) reader.fail(at, problem);
              }
              std::invoke(proj, obj) = std::move(v);
            },
            [proj](YAML::Emitter& out, const T& obj) { writeValue(out, std::invoke(proj, obj)); }};
  }

  /// A key that is refused with `why` (e.g. "the estimator is rolab replay's --estimator"):
  /// where a command takes a value from elsewhere, a clearer error than "unknown key".
  static Field<T> refused(std::string key, std::string why) {
    FieldInfo i = info(std::move(key), Shape::kLeaf, nullptr, "", "");
    i.listed = false;
    return {std::move(i), [why](const Reader& reader, const Cursor& at, T&) { reader.fail(at, why); },
            [](YAML::Emitter& out, const T&) { out << YAML::Null; }};
  }

  /// A nested map read into the struct `proj` reaches (which may be obj itself).
  template <class Proj, class U = Member<T, Proj>>
  static Field<T> section(std::string key, Proj proj, const Section<U>& sub) {
    return {info(std::move(key), Shape::kSection, &sub, "map", ""),
            [proj, &sub](const Reader& reader, const Cursor& at, T& obj) {
              sub.read(reader, at, std::invoke(proj, obj));
            },
            [proj, &sub](YAML::Emitter& out, const T& obj) { sub.write(out, std::invoke(proj, obj)); }};
  }

  /// A list of maps, each read into a default-constructed U.
  template <class Proj, class U = typename Member<T, Proj>::value_type>
  static Field<T> list(std::string key, Proj proj, const Section<U>& sub,
                       std::type_identity_t<ListCheck<U>> check = {}) {
    return {info(std::move(key), Shape::kSectionList, &sub, "list", check ? check.accepts() : ""),
            [proj, &sub, check](const Reader& reader, const Cursor& at, T& obj) {
              std::invoke(proj, obj) = readList<U>(reader, at, check, [&sub](const Reader& r, const Cursor& c) {
                U item{};
                sub.read(r, c, item);
                return item;
              });
            },
            [proj, &sub](YAML::Emitter& out, const T& obj) {
              out << YAML::BeginSeq;
              for (const U& item : std::invoke(proj, obj)) sub.write(out, item);
              out << YAML::EndSeq;
            }};
  }

  /// A list of leaves (e.g. waypoints [[x, y], ...]).
  template <class Proj, class V = typename Member<T, Proj>::value_type>
  static Field<T> values(std::string key, Proj proj, std::type_identity_t<ListCheck<V>> check = {}) {
    return {info(std::move(key), Shape::kLeafList, nullptr, listOf(typeName<V>()), check ? check.accepts() : ""),
            [proj, check](const Reader& reader, const Cursor& at, T& obj) {
              std::invoke(proj, obj) = readList<V>(reader, at, check, [](const Reader& r, const Cursor& c) {
                V v{};
                readValue(r, c, v);
                return v;
              });
            },
            [proj](YAML::Emitter& out, const T& obj) {
              out << YAML::BeginSeq;
              for (const V& item : std::invoke(proj, obj)) writeValue(out, item);
              out << YAML::EndSeq;
            }};
  }

 private:
  // Appended, not `"[" + ...`: that makes GCC 12 warn falsely (-Wrestrict).
  static std::string listOf(const std::string& type) {
    std::string out = "[";
    out += type;
    out += ']';
    return out;
  }

  static FieldInfo info(std::string key, Shape shape, const SectionBase* child, std::string type, std::string range) {
    FieldInfo i;
    i.key = std::move(key);
    i.shape = shape;
    i.child = child;
    i.type = std::move(type);
    i.range = std::move(range);
    return i;
  }

  template <class U, class ReadOne>
  static std::vector<U> readList(const Reader& reader, const Cursor& at, const ListCheck<U>& check,
                                 ReadOne read_one) {
    if (!at.node.IsSequence()) reader.fail(at, "expected a list, got " + describe(at.node));
    std::vector<U> items;
    items.reserve(at.node.size());
    std::size_t index = 0;
    for (const YAML::Node& element : at.node) {
      items.push_back(read_one(reader, at.child(YAML::Node(), element, std::to_string(index++))));
    }
    if (check) check(reader, at, items);
    return items;
  }
};

/// The fields of a section over U as fields of T that reach U through `proj`: U's keys beside T's
/// own, in one map (rolab replay's keys: an estimator's and limits).
template <class T, class U, class Proj>
std::vector<Field<T>> lifted(const std::vector<Field<U>>& fields, Proj proj) {
  std::vector<Field<T>> out;
  for (const Field<U>& f : fields) {
    out.push_back({f.info,
                   [f, proj](const Reader& reader, const Cursor& at, T& obj) { f.read(reader, at, std::invoke(proj, obj)); },
                   [f, proj](YAML::Emitter& e, const T& obj) { f.write(e, std::invoke(proj, obj)); }});
  }
  return out;
}

// ---------------------------------------------------------------------------------- key docs ----

/// Appends a KeyDoc (scenarios/keys.h) for every key of `section` and of its sub-sections, whose
/// map sits at `path` ("" at the top); defaults from section.defaultsYaml(), list entries' from
/// their own section's.
void describeKeys(const SectionBase& section, const std::string& path, std::vector<KeyDoc>& out);

/// Appends `more` to `fields` (sections that share a group of keys).
template <class T>
std::vector<Field<T>> concat(std::vector<Field<T>> fields, std::vector<Field<T>> more) {
  for (Field<T>& f : more) fields.push_back(std::move(f));
  return fields;
}

}  // namespace rolab::scenarios::detail
