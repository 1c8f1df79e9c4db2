#include "scenarios/detail/overrides.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <functional>
#include <optional>
#include <unordered_map>
#include <utility>
#include <vector>

#include "core/suggest.h"
#include "scenarios/detail/document.h"

namespace rolab::scenarios::detail {
namespace {

constexpr const char* kSetFile = "--set";

/// Where one override was written: "--set:N" with columns inside "key=value", or the key of an
/// overlay file (whose value nodes carry their own positions in that file).
struct Source {
  std::string file;       ///< "--set", or the overlay file
  int line = 0;           ///< --set: the override's 1-based position; a file: the key's line
  int key_column = 1;     ///< 1-based column of the key's first character
  int value_column = 1;   ///< --set: 1-based column of the value in "key=value"
  bool marks = false;     ///< an overlay file: the value's nodes know their own line and column

  /// Throws at `column` (1-based, counted in the key).
  [[noreturn]] void fail(int column, const std::string& message) const {
    throw ScenarioError(file, line, key_column + column - 1, message);
  }
  /// Where errors inside the value are reported.
  Origin ofValue(const YAML::Node& value) const {
    Origin o{value, file, line, value_column};
    o.marks = marks;
    return o;
  }
  /// The position of a node of the value: {line, column}.
  std::pair<int, int> positionOf(const YAML::Node& node) const {
    const YAML::Mark mark = node.Mark();
    if (marks) return {mark.is_null() ? line : mark.line + 1, mark.is_null() ? key_column : mark.column + 1};
    return {line, value_column + std::max(0, mark.column)};
  }
};

struct Segment {
  std::string text;
  int column;  ///< 1-based, inside "key=value"
};

/// What the node a step reaches must be, so that a missing one can be created.
enum class Holds { kMap, kList, kLeaf };

struct Step {
  std::string name;                  ///< the segment as typed (key or index), for paths
  std::optional<std::size_t> index;  ///< set for a list index
  int column;
  Holds holds;
};

std::vector<Segment> splitKey(const std::string& key, const Source& source) {
  std::vector<Segment> segments;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = std::min(key.find('.', start), key.size());
    if (dot == start) source.fail(static_cast<int>(start) + 1, "empty key segment in '" + key + "'");
    segments.push_back({key.substr(start, dot - start), static_cast<int>(start) + 1});
    if (dot == key.size()) return segments;
    start = dot + 1;
  }
}

std::size_t parseIndex(const Segment& segment, const std::string& list_path, const Source& source) {
  std::size_t index = 0;
  const std::string& t = segment.text;
  const auto [end, error] = std::from_chars(t.data(), t.data() + t.size(), index);
  if (error != std::errc() || end != t.data() + t.size()) {
    source.fail(segment.column, "expected an entry index after '" + list_path + "', got '" + t + "'");
  }
  return index;
}

/// Checks the key against the tables alone (no tree), so that a typo is caught even when the
/// file has nothing at that place (e.g. no estimators yet).
std::vector<Step> resolve(const SectionBase& schema, const std::string& key,
                          const std::vector<Segment>& segments, const Source& source) {
  std::vector<Step> steps;
  const SectionBase* section = &schema;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const Segment& segment = segments[i];
    const std::string so_far = key.substr(0, static_cast<std::size_t>(segment.column) - 1);
    if (!section) {
      // Appended, not `"'" + std::string(...)`: that makes GCC 12 warn falsely (-Wrestrict).
      std::string message = "'";
      message += so_far.substr(0, so_far.size() - 1);
      message += "' has no sub-keys";
      source.fail(segment.column, message);
    }
    const FieldInfo* info = section->find(segment.text);
    if (!info) source.fail(segment.column, unknownKeyMessage(segment.text, section->keys()));
    const bool is_list = info->shape == Shape::kSectionList || info->shape == Shape::kLeafList;
    steps.push_back({segment.text, std::nullopt, segment.column,
                     is_list ? Holds::kList : info->shape == Shape::kSection ? Holds::kMap : Holds::kLeaf});
    section = info->shape == Shape::kSection ? info->child : nullptr;
    if (is_list && i + 1 < segments.size()) {
      const Segment& index = segments[++i];
      const bool of_maps = info->shape == Shape::kSectionList;
      steps.push_back({index.text, parseIndex(index, so_far + segment.text, source), index.column,
                       of_maps ? Holds::kMap : Holds::kLeaf});
      section = of_maps ? info->child : nullptr;
    }
  }
  return steps;
}

YAML::Node parseValue(const std::string& text, const Source& source) {
  try {
    YAML::Node value = loadOneDocument(text);
    // An empty value loads as a handle without a node; give it one so that it has an identity
    // the reader can find again when it reports "expected a number, got nothing".
    return value.IsNull() ? YAML::Node(YAML::NodeType::Null) : value;
  } catch (const YAML::Exception& e) {
    throw ScenarioError(source.file, source.line, source.value_column + std::max(0, e.mark.column), e.msg);
  }
}

class Applier {
 public:
  Applier(Reader& reader, const Source& source) : reader_(reader), source_(source) {}

  void apply(YAML::Node root, const std::vector<Step>& steps, YAML::Node value) {
    // An overlay file's empty value ("seed:") has its mark at the next token; report it at its key.
    // (A new handle, not an assignment: YAML::Node's operator= writes through to the file's node.)
    const bool empty_in_file = source_.marks && value.IsNull();
    const YAML::Node placed = empty_in_file ? YAML::Node(YAML::NodeType::Null) : value;
    std::optional<Cursor> at(Cursor{root, YAML::Node(), ""});
    for (std::size_t i = 0; i < steps.size(); ++i) {
      const bool last = i + 1 == steps.size();
      const YAML::Node fresh =
          last ? placed : YAML::Node(steps[i].holds == Holds::kList ? YAML::NodeType::Sequence : YAML::NodeType::Map);
      at.emplace(steps[i].index ? intoList(*at, steps[i], fresh, last) : intoMap(*at, steps[i], fresh, last));
    }
    // After the maps made to hold it: the reader searches the newest origin first, and the value
    // (not the map around it) is what an error inside the value is about.
    reader_.addOrigin(empty_in_file ? Origin{placed, source_.file, source_.line, source_.key_column}
                                    : source_.ofValue(placed));
    for (Origin& o : nulls_) reader_.addOrigin(std::move(o));
  }

 private:
  /// Puts `fresh` where `slot` is: a map into a map merges key by key (recursively), so an
  /// override names only the keys it changes; anything else replaces the slot's value.
  void place(YAML::Node slot, const YAML::Node& fresh) {
    if (slot.IsMap() && fresh.IsMap()) {
      merge(slot, fresh);
      return;
    }
    slot = fresh;  // rebinds the tree's node, so the old value is replaced in place
  }

  // One pass over each map, names looked up by hash: merging a pasted map of 10^5 keys stays linear.
  void merge(YAML::Node target, const YAML::Node& source) {
    std::unordered_map<std::string, YAML::Node> present, seen;
    for (auto it = target.begin(); it != target.end(); ++it) {
      if (it->first.IsScalar()) present.emplace(it->first.Scalar(), it->second);
    }
    for (auto it = source.begin(); it != source.end(); ++it) {
      const YAML::Node key = it->first;
      if (key.IsScalar()) {
        // Merged into a map that may have the key already, a repeat would silently win: refuse it.
        const auto [earlier, first] = seen.emplace(key.Scalar(), key);
        if (!first) {
          const auto [line, column] = source_.positionOf(key);
          throw ScenarioError(source_.file, line, column,
                              "duplicate key '" + key.Scalar() + "'" +
                                  (source_.marks ? " (first given at line " +
                                                       std::to_string(earlier->second.Mark().line + 1) + ")"
                                                 : std::string()));
        }
      }
      const YAML::Node value = it->second.IsNull() ? nullAt(key) : YAML::Node(it->second);
      const auto slot = key.IsScalar() ? present.find(key.Scalar()) : present.end();
      if (slot != present.end()) {
        place(slot->second, value);
      } else {
        target.force_insert(key, value);
      }
    }
  }

  // An empty value inside a merged map would be reported at the file's key it replaces, or at the
  // token after it; a node of its own is reported where its key is written in the override.
  YAML::Node nullAt(const YAML::Node& key) {
    YAML::Node fresh(YAML::NodeType::Null);
    const auto [line, column] = source_.positionOf(key);
    nulls_.push_back({fresh, source_.file, line, column});
    return fresh;
  }

  Cursor intoMap(const Cursor& at, const Step& step, const YAML::Node& fresh, bool last) {
    YAML::Node node = at.node;
    if (node.IsNull()) {
      // The loader reads an empty section as all defaults; make it a map that can take the key.
      const YAML::Node map(YAML::NodeType::Map);
      node = map;
      reader_.addOrigin(madeAt(map, step.column));
    }
    if (!node.IsMap()) reader_.fail(at, "expected a map, got " + describe(node));
    for (auto it = node.begin(); it != node.end(); ++it) {
      if (!it->first.IsScalar() || it->first.Scalar() != step.name) continue;
      YAML::Node child = it->second;
      if (last) place(child, fresh);
      return at.child(it->first, child, step.name);
    }
    node.force_insert(step.name, fresh);
    if (!last) reader_.addOrigin(madeAt(fresh, step.column));
    return at.child(YAML::Node(), fresh, step.name);
  }

  Cursor intoList(const Cursor& at, const Step& step, const YAML::Node& fresh, bool last) {
    YAML::Node node = at.node;
    if (!node.IsSequence()) reader_.fail(at, "expected a list, got " + describe(node));
    const std::size_t size = node.size();
    if (*step.index > size) {
      source_.fail(step.column, "index " + step.name + " is past the end of '" + at.path + "', which has " +
                                    std::to_string(size) + " entries (index " + std::to_string(size) + " appends one)");
    }
    if (*step.index == size) {
      node.push_back(fresh);
      if (!last) reader_.addOrigin(madeAt(fresh, step.column));
      return at.child(YAML::Node(), fresh, step.name);
    }
    std::size_t i = 0;
    for (auto it = node.begin(); it != node.end(); ++it, ++i) {
      if (i != *step.index) continue;
      YAML::Node child = *it;
      if (last) place(child, fresh);
      return at.child(YAML::Node(), child, step.name);
    }
    return Cursor(at);  // not reached: index < size
  }

  /// A map or list made to hold the value, reported at the key segment that made it.
  Origin madeAt(const YAML::Node& node, int column) const {
    return {node, source_.file, source_.line, source_.key_column + column - 1};
  }

  Reader& reader_;
  const Source& source_;
  std::vector<Origin> nulls_;
};

std::size_t broadcastTargets(const YAML::Node& root, const std::string& list_key) {
  const Cursor list = Cursor{root, YAML::Node(), ""}.at(list_key);
  return list.path == list_key && list.node.IsSequence() ? list.node.size() : 0;
}

/// Applies one override: `key` (dotted, as --set takes it) gets the value `value()` makes (a fresh
/// node per call: each broadcast target needs its own).
void applyOne(YAML::Node root, const SectionBase& schema, const Broadcast* broadcast, const std::string& key,
              const Source& source, const std::function<YAML::Node()>& value, Reader& reader) {
  const std::vector<Segment> segments = splitKey(key, source);
  Applier applier(reader, source);
  const bool top_level = schema.find(segments[0].text) != nullptr;
  if (top_level || !broadcast) {
    applier.apply(root, resolve(schema, key, segments, source), value());
    return;
  }
  if (!broadcast->entry->find(segments[0].text)) {
    std::vector<std::string> candidates = schema.keys();
    for (const std::string& k2 : broadcast->entry->keys()) {
      if (std::find(candidates.begin(), candidates.end(), k2) == candidates.end()) candidates.push_back(k2);
    }
    source.fail(segments[0].column, unknownKeyMessage(segments[0].text, candidates));
  }
  const std::vector<Step> tail = resolve(*broadcast->entry, key, segments, source);
  const std::size_t targets = broadcastTargets(root, broadcast->list_key);
  for (std::size_t i = 0; i < targets; ++i) {
    std::vector<Step> steps = {{broadcast->list_key, std::nullopt, 1, Holds::kList},
                               {std::to_string(i), i, 1, Holds::kMap}};
    steps.insert(steps.end(), tail.begin(), tail.end());
    // A fresh node per entry: one shared node would make a later "estimators.0...." override
    // change every entry at once.
    Applier(reader, source).apply(root, steps, value());
  }
}

// A quoted key's mark is at its quote; its text starts one column later.
int textColumn(const YAML::Node& scalar) { return scalar.Mark().column + 1 + (scalar.Tag() == "!" ? 1 : 0); }

}  // namespace

void applyOverrides(YAML::Node root, const SectionBase& schema, const Broadcast* broadcast,
                    const Overrides& overrides, Reader& reader) {
  for (std::size_t k = 0; k < overrides.size(); ++k) {
    Source source;
    source.file = kSetFile;
    source.line = static_cast<int>(k) + 1;
    const std::string& text = overrides[k];
    const std::size_t equals = text.find('=');
    if (equals == std::string::npos) source.fail(1, "expected key=value, got '" + text + "'");
    if (equals == 0) source.fail(1, "missing key before '='");
    const std::string value_text = text.substr(equals + 1);
    source.value_column = static_cast<int>(equals) + 2;
    applyOne(root, schema, broadcast, text.substr(0, equals), source,
             [&] { return parseValue(value_text, source); }, reader);
  }
}

void applyOverlay(YAML::Node root, const SectionBase& schema, const Broadcast* broadcast, const std::string& file,
                  const std::string& text, Reader& reader) {
  const auto parse = [&] {
    try {
      return loadOneDocument(text);
    } catch (const YAML::Exception& e) {
      throw fromYaml(file, e);
    }
  };
  const YAML::Node document = parse();
  if (!document || document.IsNull()) return;  // an empty file (or one of comments) changes nothing
  if (!document.IsMap()) {
    const YAML::Mark mark = document.Mark();
    throw ScenarioError(file, mark.line + 1, mark.column + 1,
                        "expected a map of the keys --set takes (e.g. range.scale: 0.934, or sensors: {uwb: "
                        "{rate_hz: 2}}), got " + describe(document));
  }
  std::vector<YAML::Node> keys, values;
  for (auto it = document.begin(); it != document.end(); ++it) {
    keys.push_back(it->first);
    values.push_back(it->second);
  }
  for (std::size_t k = 0; k < keys.size(); ++k) {
    const YAML::Node& key = keys[k];
    const YAML::Mark mark = key.Mark();
    if (!key.IsScalar()) {
      throw ScenarioError(file, mark.line + 1, mark.column + 1, "expected a key name, got " + describe(key));
    }
    for (std::size_t j = 0; j < k; ++j) {
      if (keys[j].Scalar() != key.Scalar()) continue;
      throw ScenarioError(file, mark.line + 1, mark.column + 1,
                          "duplicate key '" + key.Scalar() + "' (first given at line " +
                              std::to_string(keys[j].Mark().line + 1) + ")");
    }
    Source source;
    source.file = file;
    source.line = mark.line + 1;
    source.key_column = textColumn(key);
    source.marks = true;
    // The first parse's value, then a fresh parse per further broadcast target (a clone would
    // lose the positions).
    bool first = true;
    applyOne(root, schema, broadcast, key.Scalar(), source, [&] {
      if (first) {
        first = false;
        return values[k];
      }
      const YAML::Node again = parse();
      std::size_t i = 0;
      for (auto it = again.begin(); it != again.end(); ++it, ++i) {
        if (i == k) return YAML::Node(it->second);
      }
      return YAML::Node();  // not reached: the same text has the same keys
    }, reader);
  }
}

}  // namespace rolab::scenarios::detail
