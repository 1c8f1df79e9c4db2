#include "scenarios/study.h"

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/rng.h"
#include "scenarios/detail/binder.h"
#include "scenarios/detail/document.h"
#include "scenarios/keys.h"
#include "scenarios/loader.h"

namespace rolab::scenarios {
namespace {

using detail::Cursor;
using detail::early;
using detail::Fields;
using detail::Reader;
using detail::required;
using detail::Section;

constexpr int kStudyVersion = 1;

struct VariationEntry {
  std::string name;
  std::vector<std::string> set;
};
struct GridAxis {
  std::string key;
  std::vector<std::string> values;
};
struct StudyFile {
  StudySpec spec;
  std::vector<std::string> set;
  std::vector<VariationEntry> variations;
  std::vector<GridAxis> grid;
};

detail::Check<int> supportedVersion() {
  return {std::to_string(kStudyVersion), [](const int& v) {
            return v == kStudyVersion ? std::string()
                                      : "unsupported study version " + std::to_string(v) +
                                            "; this rolab reads version " + std::to_string(kStudyVersion);
          }};
}

const Section<VariationEntry>& variationSection() {
  using F = Fields<VariationEntry>;
  static const Section<VariationEntry> section({
      required(F::value("name", &VariationEntry::name, detail::nonEmpty()).doc("", "the variation's name in the summary")),
      F::values("set", &VariationEntry::set).doc("", "its --set overrides, after the study's set"),
  });
  return section;
}

const Section<GridAxis>& gridSection() {
  using F = Fields<GridAxis>;
  static const Section<GridAxis> section({
      required(F::value("key", &GridAxis::key, detail::nonEmpty()).doc("", "a --set key")),
      required(F::values("values", &GridAxis::values, detail::notEmptyList<std::string>("value"))
                   .doc("", "its values; every combination of the axes runs")),
  });
  return section;
}

const Section<StudyFile>& studySection() {
  using F = Fields<StudyFile>;
  static const Section<StudyFile> section({
      early(required(F::value("version", [](auto& s) -> auto& { return s.spec.version; }, supportedVersion())
                         .doc("", "study file format"))),
      F::value("name", [](auto& s) -> auto& { return s.spec.name; }, detail::nonEmpty())
          .doc("", "\"\": the file stem"),
      required(F::value("scenario", [](auto& s) -> auto& { return s.spec.scenario; }, detail::nonEmpty())
                   .doc("", "scenario file, relative to this file")),
      required(F::value("runs", [](auto& s) -> auto& { return s.spec.runs; }, detail::atLeast(1))
                   .doc("", "Monte-Carlo runs per variation")),
      required(F::value("seed", [](auto& s) -> auto& { return s.spec.seed; })
                   .doc("", "run i gets one seed in every variation")),
      required(F::value("divergence_threshold_m", [](auto& s) -> auto& { return s.spec.divergence_threshold_m; },
                        detail::positive())
                   .doc("m", "diverged: position error above this")),
      F::value("time_limit_s", [](auto& s) -> auto& { return s.spec.time_limit_s; }, detail::positive())
          .doc("s", "wall-clock limit per run"),
      F::value("burn_in_s", [](auto& s) -> auto& { return s.spec.burn_in_s; }, detail::nonNegative())
          .doc("s", "left out of the ANEES before this"),
      F::values("set", &StudyFile::set).doc("", "--set overrides for every run"),
      F::list("variations", &StudyFile::variations, variationSection(),
              detail::uniqueBy<VariationEntry>("name", "variation name",
                                               [](const VariationEntry& v) { return v.name; }))
          .doc("", "named --set lists; none: one, base"),
      F::list("grid", &StudyFile::grid, gridSection(),
              detail::uniqueBy<GridAxis>("key", "grid key", [](const GridAxis& g) { return g.key; }))
          .doc("", "--set value axes, times the variations"),
  });
  return section;
}


/// Where one override of a variation was written, to turn "--set:N:COL" into a study position.
struct OverrideSource {
  YAML::Node text;   ///< the "key=value" scalar, or null for a grid value
  YAML::Node key;    ///< grid: the axis key node
  YAML::Node value;  ///< grid: the value node
  std::size_t key_length = 0;
};

struct Expanded {
  StudyVariation variation;
  std::vector<OverrideSource> sources;
};

int startColumn(const YAML::Node& scalar) {
  // A quoted scalar's mark is at its quote; the override text starts one column later.
  return scalar.Mark().column + 1 + (scalar.Tag() == "!" ? 1 : 0);
}

// The file position of column `col` (1-based) of override `source`.
std::pair<int, int> positionOf(const OverrideSource& source, int col) {
  const int offset = std::max(0, col - 1);
  if (source.text) return {source.text.Mark().line + 1, startColumn(source.text) + offset};
  if (static_cast<std::size_t>(offset) < source.key_length + 1)
    return {source.key.Mark().line + 1, startColumn(source.key) + std::min<int>(offset, static_cast<int>(source.key_length))};
  return {source.value.Mark().line + 1, startColumn(source.value) + offset - static_cast<int>(source.key_length) - 1};
}

std::vector<OverrideSource> listSources(const Cursor& list) {
  std::vector<OverrideSource> out;
  if (!list.node.IsSequence()) return out;
  for (const YAML::Node& element : list.node) out.push_back({element, YAML::Node(), YAML::Node(), 0});
  return out;
}

std::vector<Expanded> expand(const StudyFile& file, const Cursor& root) {
  const std::vector<OverrideSource> common = listSources(root.at("set"));
  std::vector<Expanded> base;
  if (file.variations.empty()) {
    Expanded e;
    e.variation.name = "base";
    e.variation.overrides = file.set;
    e.sources = common;
    base.push_back(std::move(e));
  }
  const Cursor variations = root.at("variations");
  for (std::size_t i = 0; i < file.variations.size(); ++i) {
    Expanded e;
    e.variation.name = file.variations[i].name;
    e.variation.overrides = file.set;
    e.sources = common;
    for (const std::string& s : file.variations[i].set) e.variation.overrides.push_back(s);
    for (const OverrideSource& s : listSources(variations.entry(i).at("set"))) e.sources.push_back(s);
    base.push_back(std::move(e));
  }
  const Cursor grid = root.at("grid");
  std::vector<Expanded> out = std::move(base);
  for (std::size_t a = 0; a < file.grid.size(); ++a) {
    const GridAxis& axis = file.grid[a];
    const Cursor axis_at = grid.entry(a);
    const Cursor values = axis_at.at("values");
    std::vector<Expanded> next;
    for (const Expanded& partial : out) {
      for (std::size_t v = 0; v < axis.values.size(); ++v) {
        Expanded e = partial;
        const std::string point = axis.key + "=" + axis.values[v];
        const bool first_axis = a == 0;
        if (first_axis && file.variations.empty()) {
          e.variation.name = point;
        } else {
          e.variation.name += "," + point;
        }
        e.variation.overrides.push_back(point);
        e.sources.push_back({YAML::Node(), axis_at.at("key").node, values.entry(v).node, axis.key.size()});
        next.push_back(std::move(e));
      }
    }
    out = std::move(next);
  }
  return out;
}

// Loads the scenario once per variation so that a bad override stops the study before any run.
void validateVariations(const std::vector<Expanded>& all, const StudySpec& spec) {
  for (const Expanded& e : all) {
    try {
      loadScenarioFile(spec.scenario_path, e.variation.overrides);
    } catch (const ScenarioError& error) {
      const std::size_t n = static_cast<std::size_t>(error.line());
      if (error.file() == "--set" && n >= 1 && n <= e.sources.size()) {
        const auto [line, column] = positionOf(e.sources[n - 1], error.column());
        throw ScenarioError(spec.source_path, line, column,
                            error.message() + " (variation '" + e.variation.name + "', scenario " + spec.scenario + ")");
      }
      throw ScenarioError(error.file(), error.line(), error.column(),
                          error.message() + " (with the overrides of variation '" + e.variation.name + "' of " +
                              spec.source_path + ")");
    }
  }
}

}  // namespace

std::vector<KeyDoc> studyKeys() {
  std::vector<KeyDoc> keys;
  detail::describeKeys(studySection(), "", keys);
  return keys;
}

std::uint64_t runSeed(std::uint64_t study_seed, int run_index) {
  return RngStreams(study_seed).seedFor("study.run", static_cast<std::uint64_t>(run_index));
}

StudySpec loadStudyFile(const std::string& path) {
  std::error_code ignored;
  std::ifstream in(path, std::ios::binary);
  if (!in || std::filesystem::is_directory(path, ignored)) {
    const std::string reason = std::filesystem::is_directory(path, ignored) ? "is a directory" : std::strerror(errno);
    throw ScenarioError(path, 0, 0, "cannot read the study file (" + reason + ")");
  }
  std::ostringstream text;
  text << in.rdbuf();
  return loadStudyString(text.str(), path);
}

StudySpec loadStudyString(const std::string& yaml, const std::string& file_for_errors) {
  StudyFile file;
  std::vector<Expanded> expanded;
  try {
    YAML::Node root;
    root.reset(detail::loadOneDocument(yaml));
    if (root.IsNull()) {
      throw ScenarioError(file_for_errors, 1, 1,
                          "the study is empty; it needs at least version, scenario, runs, seed and "
                          "divergence_threshold_m");
    }
    Reader reader(file_for_errors);
    const Cursor at{root, YAML::Node(), ""};
    studySection().read(reader, at, file);
    file.spec.source_path = file_for_errors;
    if (file.spec.name.empty()) {
      const std::string stem = std::filesystem::path(file_for_errors).stem().string();
      file.spec.name = stem.empty() ? "study" : stem;
    }
    const std::filesystem::path scenario(file.spec.scenario);
    file.spec.scenario_path = (scenario.is_absolute() ? scenario
                                                      : std::filesystem::path(file_for_errors).parent_path() / scenario)
                                  .lexically_normal()
                                  .string();
    expanded = expand(file, at);
    // Grid names may collide with a variation's name ("a,k=1" written by hand): keep names unique.
    for (std::size_t i = 1; i < expanded.size(); ++i) {
      for (std::size_t j = 0; j < i; ++j) {
        if (expanded[i].variation.name == expanded[j].variation.name)
          reader.fail(at.at("variations"), "two variations are both named '" + expanded[i].variation.name + "'");
      }
    }
    std::error_code missing;
    if (!std::filesystem::is_regular_file(file.spec.scenario_path, missing)) {
      reader.fail(at.at("scenario"), "no scenario file '" + file.spec.scenario_path +
                                         "' (the path is relative to the study file's folder)");
    }
  } catch (const YAML::Exception& e) {
    throw detail::fromYaml(file_for_errors, e);
  }
  validateVariations(expanded, file.spec);
  for (Expanded& e : expanded) file.spec.variations.push_back(std::move(e.variation));
  return file.spec;
}

}  // namespace rolab::scenarios
