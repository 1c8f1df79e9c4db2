#include "scenarios/detail/binder.h"

#include <yaml-cpp/depthguard.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>
#include <string_view>
#include <system_error>
#include <unordered_map>

#include "core/suggest.h"
#include "scenarios/loader.h"

namespace rolab::scenarios::detail {
namespace {

constexpr std::size_t kNoField = static_cast<std::size_t>(-1);

bool contains(const YAML::Node& root, const YAML::Node& node) {
  if (root.is(node)) return true;
  if (root.IsMap()) {
    for (const auto& pair : root) {
      if (contains(pair.first, node) || contains(pair.second, node)) return true;
    }
  } else if (root.IsSequence()) {
    for (const YAML::Node& element : root) {
      if (contains(element, node)) return true;
    }
  }
  return false;
}

// Numbers and booleans must be plain scalars: in YAML a quoted "0.1" is text, and accepting it
// would hide a mistake (a spreadsheet export quoting everything, say) instead of reporting it.
const std::string& plainScalar(const Reader& reader, const Cursor& at, const std::string& what) {
  if (!at.node.IsScalar() || at.node.Tag() == "!") {
    reader.fail(at, "expected " + what + ", got " + describe(at.node));
  }
  return at.node.Scalar();
}

// from_chars rejects a leading '+', which YAML allows for numbers.
std::string_view withoutPlus(std::string_view text) {
  if (text.size() > 1 && text[0] == '+' && (std::isdigit(static_cast<unsigned char>(text[1])) || text[1] == '.')) {
    text.remove_prefix(1);
  }
  return text;
}

template <class I>
void readInteger(const Reader& reader, const Cursor& at, I& out) {
  const std::string_view text = withoutPlus(plainScalar(reader, at, "an integer"));
  I value{};
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  const bool negative_unsigned =
      std::is_unsigned_v<I> && text.size() > 1 && text[0] == '-' &&
      std::all_of(text.begin() + 1, text.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); });
  if (error == std::errc::result_out_of_range || negative_unsigned) {
    reader.fail(at, "expected an integer in [" + std::to_string(std::numeric_limits<I>::min()) + ", " +
                        std::to_string(std::numeric_limits<I>::max()) + "], got " + describe(at.node));
  }
  if (error != std::errc() || end != text.data() + text.size()) {
    reader.fail(at, "expected an integer, got " + describe(at.node));
  }
  out = value;
}

// Shortest text that parses back to the same double, so a dumped scenario reloads bit for bit
// without the noise of 17 digits ("0.1", not "0.10000000000000001"). General format keeps small
// decimals as people write them ("0.0005" rather than the one character shorter "5e-04").
std::string shortest(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::general);
  return std::string(buffer, result.ptr);
}

}  // namespace

// ------------------------------------------------------------------------------------ Cursor ----

Cursor Cursor::child(const YAML::Node& child_key, const YAML::Node& child_node,
                     std::string_view name) const {
  return {child_node, child_key, path.empty() ? std::string(name) : path + "." + std::string(name)};
}

Cursor Cursor::entry(std::size_t index) const {
  if (!node.IsSequence()) return *this;
  std::size_t i = 0;
  for (const YAML::Node& element : node) {
    if (i == index) return child(YAML::Node(), element, std::to_string(i));
    ++i;
  }
  return *this;
}

Cursor Cursor::at(std::string_view name) const {
  if (!node.IsMap()) return *this;
  for (const auto& pair : node) {
    if (pair.first.IsScalar() && pair.first.Scalar() == name) return child(pair.first, pair.second, name);
  }
  return *this;
}

// ------------------------------------------------------------------------------------ Reader ----

bool Reader::locate(const YAML::Node& node, std::string* file, int* line, int* column) const {
  // Latest first: a later override may replace part of an earlier one's value.
  for (auto it = origins_.rbegin(); it != origins_.rend(); ++it) {
    if (!contains(it->root, node)) continue;
    *file = it->file;
    if (it->marks) {
      const YAML::Mark mark = node.Mark();
      *line = mark.is_null() ? 0 : mark.line + 1;
      *column = mark.is_null() ? 0 : mark.column + 1;
    } else {
      *line = it->line;
      *column = it->column + std::max(0, node.Mark().column);
    }
    return true;
  }
  const YAML::Mark mark = node.Mark();
  if (mark.is_null()) return false;
  *file = file_;
  *line = mark.line + 1;
  *column = mark.column + 1;
  return true;
}

void Reader::fail(const Cursor& at, const std::string& message) const {
  failAt(at.node, at.path.empty() ? message : at.path + ": " + message, at.key);
}

void Reader::failAt(const YAML::Node& node, const std::string& message, const YAML::Node& key) const {
  std::string file = file_;
  int line = 0, column = 0;
  // A --set value has no line of its own to point at; an overlay file's value does, like the file's.
  const bool overridden = std::any_of(origins_.begin(), origins_.end(),
                                      [&node](const Origin& o) { return !o.marks && contains(o.root, node); });
  const bool empty_value = node.IsNull() && !overridden;
  if (!(empty_value && locate(key, &file, &line, &column))) locate(node, &file, &line, &column);
  throw ScenarioError(file, line, column, message);
}

std::string describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Sequence:
      if (node.size() == 0) return "an empty list";
      return "a list of " + std::to_string(node.size()) + (node.size() == 1 ? " entry" : " entries");
    case YAML::NodeType::Map:
      return "a map";
    case YAML::NodeType::Scalar: {
      constexpr std::size_t kLongest = 40;  // keep one line readable when someone pastes a paragraph
      std::string text = node.Scalar();
      if (text.size() > kLongest) text = text.substr(0, kLongest) + "...";
      return "'" + text + "'" + (node.Tag() == "!" ? " (quoted, so text)" : "");
    }
    default:
      return "nothing";
  }
}

// ------------------------------------------------------------------------------------ values ----

void readValue(const Reader& reader, const Cursor& at, double& out) {
  const std::string_view text = withoutPlus(plainScalar(reader, at, "a number"));
  double value = 0.0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size()) {
    reader.fail(at, "expected a number, got " + describe(at.node));
  }
  if (!std::isfinite(value)) reader.fail(at, "expected a finite number, got " + describe(at.node));
  out = value;
}

void readValue(const Reader& reader, const Cursor& at, int& out) { readInteger(reader, at, out); }
void readValue(const Reader& reader, const Cursor& at, std::uint32_t& out) { readInteger(reader, at, out); }
void readValue(const Reader& reader, const Cursor& at, std::uint64_t& out) { readInteger(reader, at, out); }

void readValue(const Reader& reader, const Cursor& at, bool& out) {
  // Only YAML 1.2's spellings: yes/no/on/off are YAML 1.1 and famously turn "NO" (Norway) into false.
  const std::string& text = plainScalar(reader, at, "true or false");
  if (text == "true" || text == "True" || text == "TRUE") {
    out = true;
  } else if (text == "false" || text == "False" || text == "FALSE") {
    out = false;
  } else {
    reader.fail(at, "expected true or false, got " + describe(at.node));
  }
}

void readValue(const Reader& reader, const Cursor& at, std::string& out) {
  if (!at.node.IsScalar()) reader.fail(at, "expected text, got " + describe(at.node));
  out = at.node.Scalar();
}

void readValue(const Reader& reader, const Cursor& at, Vec2& out) {
  if (!at.node.IsSequence() || at.node.size() != 2) {
    reader.fail(at, "expected a list of two numbers [x, y], got " + describe(at.node));
  }
  int i = 0;
  for (const YAML::Node& element : at.node) readValue(reader, Cursor{element, YAML::Node(), at.path}, out[i++]);
}

void writeValue(YAML::Emitter& out, double value) { out << shortest(value); }
void writeValue(YAML::Emitter& out, int value) { out << value; }
void writeValue(YAML::Emitter& out, std::uint32_t value) { out << value; }
void writeValue(YAML::Emitter& out, std::uint64_t value) { out << value; }
void writeValue(YAML::Emitter& out, bool value) { out << value; }
// Quoted, so that names such as "null", "true" or "7" read back as the same text.
void writeValue(YAML::Emitter& out, const std::string& value) { out << YAML::DoubleQuoted << value; }
void writeValue(YAML::Emitter& out, const Vec2& value) {
  out << YAML::Flow << YAML::BeginSeq << shortest(value.x()) << shortest(value.y()) << YAML::EndSeq;
}

std::string showValue(double value) { return shortest(value); }
std::string showValue(int value) { return std::to_string(value); }
std::string showValue(std::uint32_t value) { return std::to_string(value); }
std::string showValue(std::uint64_t value) { return std::to_string(value); }
std::string showValue(const std::string& value) { return "'" + value + "'"; }
std::string showValue(const Vec2& value) {
  // Appended piece by piece: `"[" + std::string(...)` makes GCC 12 warn falsely (-Wrestrict).
  std::string s = "[";
  s += shortest(value.x());
  s += ", ";
  s += shortest(value.y());
  s += ']';
  return s;
}

// ------------------------------------------------------------------------------------ checks ----

Check<double> positive() {
  return {"> 0", [](const double& v) { return v > 0.0 ? std::string() : "must be > 0, got " + showValue(v); }};
}

Check<double> nonNegative() {
  return {">= 0", [](const double& v) { return v >= 0.0 ? std::string() : "must be >= 0, got " + showValue(v); }};
}

Check<double> probability() {
  return {"(0, 1]", [](const double& v) {
            return v > 0.0 && v <= 1.0 ? std::string() : "must be in (0, 1], got " + showValue(v);
          }};
}

Check<int> evenAtLeast(int min) {
  return {"even, >= " + showValue(min), [min](const int& v) {
            return v >= min && v % 2 == 0 ? std::string()
                                          : "must be an even number >= " + showValue(min) + ", got " + showValue(v);
          }};
}

Check<std::string> nonEmpty() {
  return {"not empty", [](const std::string& v) { return v.empty() ? "must not be empty" : std::string(); }};
}

// ------------------------------------------------------------------------------- SectionBase ----

const FieldInfo* SectionBase::find(std::string_view key) const {
  for (const FieldInfo& info : infos_) {
    if (info.key == key) return &info;
  }
  return nullptr;
}

std::vector<std::string> SectionBase::keys() const {
  std::vector<std::string> names;
  for (const FieldInfo& info : infos_) names.push_back(info.key);
  return names;
}

std::vector<SectionBase::Entry> SectionBase::entries(const Reader& reader, const Cursor& at) const {
  std::vector<Entry> all;
  if (at.node.IsNull()) return all;
  if (!at.node.IsMap()) reader.fail(at, "expected a map, got " + describe(at.node));
  // yaml-cpp keeps every pair of a map, duplicates included, but lookups see only the first: walk
  // the pairs ourselves so that a repeated key is an error rather than a silently ignored line.
  // The first occurrence of each name is found by hash: a pasted map of 10^5 keys stays linear.
  std::unordered_map<std::string_view, std::size_t> first;  // views into the nodes' scalars, which `all` keeps alive
  for (const auto& pair : at.node) {
    const YAML::Node key = pair.first;
    if (!key.IsScalar()) reader.failAt(key, "expected a key name, got " + describe(key));
    const FieldInfo* info = find(key.Scalar());
    const auto [earlier, inserted] = first.emplace(key.Scalar(), all.size());
    const bool repeated = !inserted;
    all.push_back({key, pair.second, info ? static_cast<std::size_t>(info - infos_.data()) : kNoField,
                   repeated ? all[earlier->second].key : YAML::Node(), repeated});
  }
  return all;
}

void SectionBase::checkKey(const Reader& reader, const Entry& entry) const {
  const std::string& name = entry.key.Scalar();
  if (entry.field == kNoField) reader.failAt(entry.key, unknownKeyMessage(name, keys()));
  if (entry.repeated) {
    const YAML::Mark first = entry.first.Mark();
    reader.failAt(entry.key, "duplicate key '" + name + "'" +
                                 (first.is_null() ? "" : " (first given at line " + std::to_string(first.line + 1) + ")"));
  }
}

void SectionBase::checkRequired(const Reader& reader, const Cursor& at, const std::vector<Entry>& seen) const {
  for (std::size_t i = 0; i < infos_.size(); ++i) {
    if (!infos_[i].required) continue;
    const bool present = std::any_of(seen.begin(), seen.end(), [i](const Entry& e) { return e.field == i; });
    if (!present) reader.fail(at, "missing required key '" + infos_[i].key + "'");
  }
}

// ---------------------------------------------------------------------------------- key docs ----

namespace {

// A default as YAML reads: text quoted (so "" shows), numbers and choices as they are, [x, y] lists.
std::string defaultText(const YAML::Node& node, bool quote) {
  if (node.IsSequence()) {
    std::string out = "[";
    for (const YAML::Node& element : node) out += (out.size() > 1 ? ", " : "") + defaultText(element, quote);
    return out + "]";
  }
  if (node.IsMap()) return "{...}";
  if (!node.IsScalar()) return "";
  return quote ? "\"" + node.Scalar() + "\"" : node.Scalar();
}

std::string joined(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }

void describeWith(const SectionBase& section, const YAML::Node& defaults, const std::string& path,
                  std::vector<KeyDoc>& out) {
  std::vector<const FieldInfo*> subsections;
  for (const FieldInfo& f : section.fields()) {
    if (!f.listed) continue;
    const YAML::Node value = defaults.IsMap() ? defaults[f.key] : YAML::Node();
    if (f.shape == Shape::kSection) {
      subsections.push_back(&f);
      continue;
    }
    KeyDoc doc;
    doc.section = path;
    doc.key = f.key;
    doc.type = f.type;
    doc.required = f.required;
    const bool text = f.type == "text" || f.type == "[text]";
    doc.default_value = f.required ? "required" : defaultText(value, text);
    doc.unit = f.unit;
    doc.range = f.range;
    doc.meaning = f.meaning;
    out.push_back(std::move(doc));
    if (f.shape == Shape::kSectionList) subsections.push_back(&f);
  }
  // Sub-sections after the section's own keys, so each section's keys print together.
  for (const FieldInfo* f : subsections) {
    if (f->shape == Shape::kSection) {
      describeWith(*f->child, defaults.IsMap() ? defaults[f->key] : YAML::Node(), joined(path, f->key), out);
    } else {
      // A list's entries start from a default-constructed entry, as the loader reads them.
      describeKeys(*f->child, joined(joined(path, f->key), "N"), out);
    }
  }
}

}  // namespace

void describeKeys(const SectionBase& section, const std::string& path, std::vector<KeyDoc>& out) {
  describeWith(section, YAML::Load(section.defaultsYaml()), path, out);
}

ScenarioError fromYaml(const std::string& file, const YAML::Exception& e) {
  std::string message = e.msg;
  // yaml-cpp 0.7 gives its nesting guard the text "bad file", which sends people looking at the
  // file system instead of at the brackets.
  if (const auto* deep = dynamic_cast<const YAML::DeepRecursion*>(&e)) {
    message = "nested deeper than " + std::to_string(deep->depth() - 1) + " levels";
  }
  if (e.mark.is_null()) return ScenarioError(file, 0, 0, message);
  return ScenarioError(file, e.mark.line + 1, e.mark.column + 1, message);
}

}  // namespace rolab::scenarios::detail
