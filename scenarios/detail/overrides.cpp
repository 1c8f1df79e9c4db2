#include "scenarios/detail/overrides.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <optional>
#include <vector>

#include "core/suggest.h"
#include "scenarios/detail/document.h"

namespace rolab::scenarios::detail {
namespace {

constexpr const char* kSetFile = "--set";

[[noreturn]] void failSet(int n, int column, const std::string& message) {
  throw ScenarioError(kSetFile, n, column, message);
}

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

std::vector<Segment> splitKey(const std::string& key, int n) {
  std::vector<Segment> segments;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = std::min(key.find('.', start), key.size());
    if (dot == start) failSet(n, static_cast<int>(start) + 1, "empty key segment in '" + key + "'");
    segments.push_back({key.substr(start, dot - start), static_cast<int>(start) + 1});
    if (dot == key.size()) return segments;
    start = dot + 1;
  }
}

std::size_t parseIndex(const Segment& segment, const std::string& list_path, int n) {
  std::size_t index = 0;
  const std::string& t = segment.text;
  const auto [end, error] = std::from_chars(t.data(), t.data() + t.size(), index);
  if (error != std::errc() || end != t.data() + t.size()) {
    failSet(n, segment.column, "expected an entry index after '" + list_path + "', got '" + t + "'");
  }
  return index;
}

/// Checks the key against the tables alone (no tree), so that a typo is caught even when the
/// file has nothing at that place (e.g. no estimators yet).
std::vector<Step> resolve(const SectionBase& schema, const std::string& key,
                          const std::vector<Segment>& segments, int n) {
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
      failSet(n, segment.column, message);
    }
    const FieldInfo* info = section->find(segment.text);
    if (!info) failSet(n, segment.column, unknownKeyMessage(segment.text, section->keys()));
    const bool is_list = info->shape == Shape::kSectionList || info->shape == Shape::kLeafList;
    steps.push_back({segment.text, std::nullopt, segment.column,
                     is_list ? Holds::kList : info->shape == Shape::kSection ? Holds::kMap : Holds::kLeaf});
    section = info->shape == Shape::kSection ? info->child : nullptr;
    if (is_list && i + 1 < segments.size()) {
      const Segment& index = segments[++i];
      const bool of_maps = info->shape == Shape::kSectionList;
      steps.push_back({index.text, parseIndex(index, so_far + segment.text, n), index.column,
                       of_maps ? Holds::kMap : Holds::kLeaf});
      section = of_maps ? info->child : nullptr;
    }
  }
  return steps;
}

YAML::Node parseValue(const std::string& text, int n, int column) {
  try {
    YAML::Node value = loadOneDocument(text);
    // An empty value loads as a handle without a node; give it one so that it has an identity
    // the reader can find again when it reports "expected a number, got nothing".
    return value.IsNull() ? YAML::Node(YAML::NodeType::Null) : value;
  } catch (const YAML::Exception& e) {
    failSet(n, column + std::max(0, e.mark.column), e.msg);
  }
}

class Applier {
 public:
  Applier(Reader& reader, int n) : reader_(reader), n_(n) {}

  void apply(YAML::Node root, const std::vector<Step>& steps, const YAML::Node& value, int value_column) {
    std::optional<Cursor> at(Cursor{root, YAML::Node(), ""});
    for (std::size_t i = 0; i < steps.size(); ++i) {
      const bool last = i + 1 == steps.size();
      const YAML::Node fresh =
          last ? value : YAML::Node(steps[i].holds == Holds::kList ? YAML::NodeType::Sequence : YAML::NodeType::Map);
      at.emplace(steps[i].index ? intoList(*at, steps[i], fresh, last) : intoMap(*at, steps[i], fresh, last));
    }
    // After the maps made to hold it: the reader searches the newest origin first, and the value
    // (not the map around it) is what an error inside the value is about.
    reader_.addOrigin({value, kSetFile, n_, value_column});
  }

 private:
  Cursor intoMap(const Cursor& at, const Step& step, const YAML::Node& fresh, bool last) {
    YAML::Node node = at.node;
    if (node.IsNull()) {
      // The loader reads an empty section as all defaults; make it a map that can take the key.
      const YAML::Node map(YAML::NodeType::Map);
      node = map;
      reader_.addOrigin({map, kSetFile, n_, step.column});
    }
    if (!node.IsMap()) reader_.fail(at, "expected a map, got " + describe(node));
    for (auto it = node.begin(); it != node.end(); ++it) {
      if (!it->first.IsScalar() || it->first.Scalar() != step.name) continue;
      YAML::Node child = it->second;
      if (last) child = fresh;  // rebinds the tree's node, so the file's value is replaced in place
      return at.child(it->first, child, step.name);
    }
    node.force_insert(step.name, fresh);
    if (!last) reader_.addOrigin({fresh, kSetFile, n_, step.column});
    return at.child(YAML::Node(), fresh, step.name);
  }

  Cursor intoList(const Cursor& at, const Step& step, const YAML::Node& fresh, bool last) {
    YAML::Node node = at.node;
    if (!node.IsSequence()) reader_.fail(at, "expected a list, got " + describe(node));
    const std::size_t size = node.size();
    if (*step.index > size) {
      failSet(n_, step.column, "index " + step.name + " is past the end of '" + at.path + "', which has " +
                                   std::to_string(size) + " entries (index " + std::to_string(size) + " appends one)");
    }
    if (*step.index == size) {
      node.push_back(fresh);
      if (!last) reader_.addOrigin({fresh, kSetFile, n_, step.column});
      return at.child(YAML::Node(), fresh, step.name);
    }
    std::size_t i = 0;
    for (auto it = node.begin(); it != node.end(); ++it, ++i) {
      if (i != *step.index) continue;
      YAML::Node child = *it;
      if (last) child = fresh;
      return at.child(YAML::Node(), child, step.name);
    }
    return Cursor(at);  // not reached: index < size
  }

  Reader& reader_;
  int n_;
};

std::size_t broadcastTargets(const YAML::Node& root, const std::string& list_key) {
  const Cursor list = Cursor{root, YAML::Node(), ""}.at(list_key);
  return list.path == list_key && list.node.IsSequence() ? list.node.size() : 0;
}

}  // namespace

void applyOverrides(YAML::Node root, const SectionBase& schema, const Broadcast* broadcast,
                    const Overrides& overrides, Reader& reader) {
  for (std::size_t k = 0; k < overrides.size(); ++k) {
    const int n = static_cast<int>(k) + 1;
    const std::string& text = overrides[k];
    const std::size_t equals = text.find('=');
    if (equals == std::string::npos) failSet(n, 1, "expected key=value, got '" + text + "'");
    if (equals == 0) failSet(n, 1, "missing key before '='");
    const std::string key = text.substr(0, equals);
    const std::string value_text = text.substr(equals + 1);
    const int value_column = static_cast<int>(equals) + 2;
    const std::vector<Segment> segments = splitKey(key, n);
    Applier applier(reader, n);

    const bool top_level = schema.find(segments[0].text) != nullptr;
    if (top_level || !broadcast) {
      applier.apply(root, resolve(schema, key, segments, n), parseValue(value_text, n, value_column), value_column);
      continue;
    }
    if (!broadcast->entry->find(segments[0].text)) {
      std::vector<std::string> candidates = schema.keys();
      for (const std::string& k2 : broadcast->entry->keys()) {
        if (std::find(candidates.begin(), candidates.end(), k2) == candidates.end()) candidates.push_back(k2);
      }
      failSet(n, segments[0].column, unknownKeyMessage(segments[0].text, candidates));
    }
    const std::vector<Step> tail = resolve(*broadcast->entry, key, segments, n);
    const std::size_t targets = broadcastTargets(root, broadcast->list_key);
    for (std::size_t i = 0; i < targets; ++i) {
      std::vector<Step> steps = {{broadcast->list_key, std::nullopt, 1, Holds::kList},
                                 {std::to_string(i), i, 1, Holds::kMap}};
      steps.insert(steps.end(), tail.begin(), tail.end());
      // A fresh parse per entry: one shared node would make a later "estimators.0...." override
      // change every entry at once.
      applier.apply(root, steps, parseValue(value_text, n, value_column), value_column);
    }
  }
}

}  // namespace rolab::scenarios::detail
