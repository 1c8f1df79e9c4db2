#include "tools/keys_cmd.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <set>
#include <sstream>

#include "core/suggest.h"
#include "scenarios/keys.h"
#include "tools/cli.h"

namespace rolab::tools {

namespace {

const char* kKeysHelp =
    "usage: rolab keys [SECTION]\n"
    "\n"
    "Lists every key of a scenario file and of a study file: type, default, unit, allowed range and\n"
    "meaning, from the loader's own tables. SECTION prints one part: a section or key path\n"
    "(sensors.uwb, estimators.slam, limits.max_steps; list indices may be left out), or scenario or\n"
    "study for a whole file. An unknown SECTION is an error (exit status 2) naming the closest one.\n";

const char* kIntro =
    "Keys of a scenario (rolab run SCENARIO, --config FILE, --set key=value) and of a study file\n"
    "(rolab study; under \"study\"). N is a list index (--set estimators.0.range.scale=0.9). An\n"
    "estimator key without \"estimators.N.\" sets every estimator (--set range.scale=0.9); those keys,\n"
    "less name and beacons_known, and limits.max_particle_beacons are rolab replay's (--set, --config,\n"
    "DATASET/rolab.yaml). A map value merges: --set 'sensors.uwb={rate_hz: 1}' keeps the other keys.\n";

struct Entry {
  std::string group;  // the heading: "scenario", "sensors.uwb", "study", "study.grid.N"
  std::string path;   // what SECTION is matched against: "sensors.uwb.rate_hz", "study.grid.N.key"
  scenarios::KeyDoc doc;
};

std::vector<Entry> allEntries() {
  std::vector<Entry> out;
  for (scenarios::KeyDoc& d : scenarios::scenarioKeys()) {
    const std::string group = d.section.empty() ? "scenario" : d.section;
    const std::string path = d.path();
    out.push_back({group, path, std::move(d)});
  }
  for (scenarios::KeyDoc& d : scenarios::studyKeys()) {
    // Appended, not `"study." + ...`: that makes GCC 12 warn falsely (-Wrestrict).
    std::string group = "study", path = "study.";
    if (!d.section.empty()) group += "." + d.section;
    path += d.path();
    out.push_back({group, path, std::move(d)});
  }
  return out;
}

// A path's segments without list indices ("N" or digits): "estimators.N.slam" -> {estimators, slam}.
std::vector<std::string> segments(const std::string& path) {
  std::vector<std::string> out;
  std::stringstream in(path);
  for (std::string s; std::getline(in, s, '.');) {
    const bool index = s == "N" || (!s.empty() && std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); }));
    if (!index) out.push_back(s);
  }
  return out;
}

bool matches(const std::string& section, const Entry& e) {
  if (section.empty()) return true;
  if (section == "scenario") return e.path.rfind("study.", 0) != 0;
  const std::vector<std::string> want = segments(section), have = segments(e.path);
  return !want.empty() && want.size() <= have.size() && std::equal(want.begin(), want.end(), have.begin());
}

// Every name SECTION may be: the files and each section's and key's path, indices left out.
std::vector<std::string> sectionNames(const std::vector<Entry>& all) {
  std::vector<std::string> names = {"scenario", "study"};
  std::set<std::string> seen(names.begin(), names.end());
  for (const Entry& e : all) {
    std::string prefix;
    for (const std::string& s : segments(e.path)) {
      prefix += (prefix.empty() ? "" : ".") + s;
      if (seen.insert(prefix).second) names.push_back(prefix);
    }
  }
  return names;
}

// Terminal columns of UTF-8 text (every character of ours is one column wide: π, √, ², χ).
std::size_t columns(const std::string& text) {
  return static_cast<std::size_t>(
      std::count_if(text.begin(), text.end(), [](char c) { return (static_cast<unsigned char>(c) & 0xC0) != 0x80; }));
}

std::string padded(const std::string& text, std::size_t width) {
  const std::size_t n = columns(text);
  return n >= width ? text : text + std::string(width - n, ' ');
}

// The cells of one line; a cell wider than its column pushes the rest of that line only.
struct Layout {
  std::size_t key = 0, type = 0, value = 0, unit = 0, range = 0;
};

// Widest cell of a column, but at most `cap`: a few long cells (a choice of five names) must not
// squeeze every meaning.
template <class Get>
std::size_t width(const std::vector<const Entry*>& rows, std::size_t cap, Get get) {
  std::size_t w = 0;
  for (const Entry* r : rows) w = std::max(w, std::min(cap, columns(get(r->doc))));
  return w;
}

// Splits `text` into the pieces a line may break between: after each `separator` ('|' of a
// choice's names; a space is dropped at a break, a '|' kept).
std::vector<std::string> pieces(const std::string& text, char separator) {
  std::vector<std::string> out;
  std::string piece;
  for (const char c : text) {
    if (c == separator) {
      if (separator != ' ') piece += c;
      if (!piece.empty()) out.push_back(piece);
      piece.clear();
      continue;
    }
    piece += c;
  }
  if (!piece.empty()) out.push_back(piece);
  return out;
}

// Appends `text` to a line that has `used` columns, continuing on new lines indented to `at` so
// that no line passes kKeysWidth (a piece longer than a whole line stays whole). A line already
// past `at` (a wide cell pushed it) breaks before the first piece that does not fit. Returns the
// columns of the last line.
std::size_t appendWrapped(std::string& out, std::size_t used, std::size_t at, const std::string& text, char separator) {
  const std::string joiner = separator == ' ' ? " " : "";
  bool first = true;
  for (const std::string& piece : pieces(text, separator)) {
    const std::string gap = first ? "" : joiner;
    if (used + columns(gap) + columns(piece) > static_cast<std::size_t>(kKeysWidth) && (!first || used > at)) {
      while (!out.empty() && out.back() == ' ') out.pop_back();
      out += '\n';
      out.append(at, ' ');
      used = at;
    } else {
      out += gap;
      used += columns(gap);
    }
    out += piece;
    used += columns(piece);
    first = false;
  }
  return used;
}

}  // namespace

std::string keysText(const std::string& section) {
  const std::vector<Entry> all = allEntries();
  std::vector<const Entry*> rows;
  for (const Entry& e : all) {
    if (matches(section, e)) rows.push_back(&e);
  }
  if (rows.empty()) {
    std::string message = "unknown section '" + section + "'";
    if (const auto near = closestMatch(section, sectionNames(all))) {
      message += "; did you mean '" + *near + "'?";
    } else {
      // The files and the top-level sections (names with keys under them).
      std::string tops;
      const std::vector<std::string> names = sectionNames(all);
      for (const std::string& name : names) {
        const bool top = name.find('.') == std::string::npos;
        const bool has_keys = name == "scenario" || name == "study" ||
                              std::any_of(names.begin(), names.end(), [&name](const std::string& n) {
                                return n.size() > name.size() && n.compare(0, name.size() + 1, name + ".") == 0;
                              });
        if (top && has_keys) tops += (tops.empty() ? "" : ", ") + name;
      }
      message += "; sections are " + tops + " and their sub-sections (rolab keys lists them)";
    }
    throw UsageError(message);
  }

  std::string out = section.empty() ? std::string(kIntro) + "\n" : "";
  out += "Columns, aligned within each section: KEY  TYPE  DEFAULT  UNIT  RANGE  MEANING\n";
  // Each section is aligned on its own: short keys (sensors.uwb) leave their meanings more room.
  for (std::size_t begin = 0; begin < rows.size();) {
    std::size_t end = begin;
    while (end < rows.size() && rows[end]->group == rows[begin]->group) ++end;
    const std::vector<const Entry*> group(rows.begin() + static_cast<std::ptrdiff_t>(begin),
                                          rows.begin() + static_cast<std::ptrdiff_t>(end));
    Layout w;
    w.key = 2 + width(group, 40, [](const scenarios::KeyDoc& d) { return d.key; });
    w.type = width(group, 8, [](const scenarios::KeyDoc& d) { return d.type; });
    w.value = width(group, 10, [](const scenarios::KeyDoc& d) { return d.default_value; });
    w.unit = width(group, 8, [](const scenarios::KeyDoc& d) { return d.unit; });
    w.range = width(group, 10, [](const scenarios::KeyDoc& d) { return d.range; });
    const std::size_t meaning_at = w.key + w.type + w.value + w.unit + w.range + 10;
    out += group.front()->group + "\n";
    for (const Entry* r : group) {
      const scenarios::KeyDoc& d = r->doc;
      // Each cell starts where its column does, or after the previous cell when that one was wider.
      std::string line = "  ";
      line = padded(line + d.key, w.key);
      std::size_t at = w.key;
      for (const auto& [cell, cell_width] :
           {std::pair{&d.type, w.type}, std::pair{&d.default_value, w.value}, std::pair{&d.unit, w.unit}}) {
        line += "  ";
        at += 2 + cell_width;
        line = padded(line + *cell, at);
      }
      line += "  ";
      // A range too long for the line (a choice of many names) breaks after a '|', under itself.
      const std::size_t range_at = columns(line);
      out += line;
      std::size_t used = appendWrapped(out, range_at, range_at, d.range, '|');
      if (used < meaning_at - 2) {
        out.append(meaning_at - 2 - used, ' ');
        used = meaning_at - 2;
      }
      out += "  ";
      appendWrapped(out, used + 2, meaning_at, d.meaning.empty() ? "-" : d.meaning, ' ');
      out += '\n';
    }
    begin = end;
  }
  return out;
}

int keysCommand(const std::vector<std::string>& argv) {
  try {
    const Args a("keys", argv, {{"--help"}, {}, {}});
    if (a.flag("--help")) {
      std::fputs(kKeysHelp, stdout);
      return 0;
    }
    if (a.positional().size() > 1) throw UsageError("expected at most one SECTION\n\n" + std::string(kKeysHelp));
    const std::string text = keysText(a.positional().empty() ? "" : a.positional()[0]);
    std::fputs(text.c_str(), stdout);
  } catch (const std::exception& e) {
    return reportFailure("keys", e, 2);
  }
  return 0;
}

}  // namespace rolab::tools
