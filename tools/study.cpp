#include "tools/study.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <tuple>
#include <variant>

#include "core/chi2.h"
#include "core/rng.h"
#include "eval/json.h"
#include "scenarios/loader.h"
#include "scenarios/study.h"
#include "tools/commands.h"
#include "tools/pipeline.h"

namespace rolab::tools {

namespace fs = std::filesystem;

namespace study {

// ------------------------------------------------------------------------------ statistics ----

Shard parseShard(const std::string& text) {
  const auto slash = text.find('/');
  const auto number = [&](const std::string& s) {
    if (s.empty() || s.size() > 9 || !std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; }))
      throw std::invalid_argument("--shard expects K/N with whole numbers 1 <= K <= N, got '" + text + "'");
    return std::stoi(s);
  };
  if (slash == std::string::npos)
    throw std::invalid_argument("--shard expects K/N with whole numbers 1 <= K <= N, got '" + text + "'");
  Shard s{number(text.substr(0, slash)), number(text.substr(slash + 1))};
  if (s.count < 1 || s.index < 1 || s.index > s.count)
    throw std::invalid_argument("--shard expects K/N with whole numbers 1 <= K <= N, got '" + text + "'");
  return s;
}

bool inShard(long unit, const Shard& shard) { return unit % shard.count == shard.index - 1; }

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(values.begin(), values.end());
  const double h = p * static_cast<double>(values.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(h));
  if (lo + 1 >= values.size()) return values.back();
  return values[lo] + (h - static_cast<double>(lo)) * (values[lo + 1] - values[lo]);
}

Stats describe(const std::vector<double>& values) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (values.empty()) return {nan, nan, nan};
  double sum = 0.0;
  for (double v : values) sum += v;
  return {sum / static_cast<double>(values.size()), percentile(values, 0.5), percentile(values, 0.95)};
}

void AneesSeries::add(long step, double time_s, double nees_sum, long count) {
  auto it = std::lower_bound(steps_.begin(), steps_.end(), step,
                             [](const std::pair<long, Acc>& a, long s) { return a.first < s; });
  if (it == steps_.end() || it->first != step) it = steps_.insert(it, {step, Acc{time_s, 0.0, 0}});
  it->second.sum += nees_sum;
  it->second.count += count;
}

std::vector<AneesSeries::Point> AneesSeries::points() const {
  std::vector<Point> out;
  std::map<long, std::pair<double, double>> bounds;  // by N_k: the quantiles cost more than the rest
  for (const auto& [step, a] : steps_) {
    if (a.count <= 0) continue;
    auto b = bounds.find(a.count);
    if (b == bounds.end()) b = bounds.emplace(a.count, aneesBounds(static_cast<std::size_t>(a.count), dim_)).first;
    out.push_back({step, a.time_s, a.count, a.sum / static_cast<double>(a.count), b->second.first, b->second.second});
  }
  return out;
}

double AneesSeries::insideFraction(const std::vector<Point>& points) {
  if (points.empty()) return std::numeric_limits<double>::quiet_NaN();
  long inside = 0;
  for (const Point& p : points) inside += (p.anees >= p.lower && p.anees <= p.upper) ? 1 : 0;
  return static_cast<double>(inside) / static_cast<double>(points.size());
}

}  // namespace study

namespace {

using study::AneesSeries;
using study::Shard;

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

double nowSeconds() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + p.string());
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// -------------------------------------------------------------------------------- JSON in ----
// A small reader for the JSON rolab itself writes (metrics.json, study.json, entry.json).

struct JsonValue {
  using Object = std::vector<std::pair<std::string, JsonValue>>;
  using Array = std::vector<JsonValue>;
  std::variant<std::nullptr_t, bool, double, std::string, Object, Array> v = nullptr;

  const JsonValue* find(const std::string& key) const {
    if (const auto* o = std::get_if<Object>(&v)) {
      for (const auto& [k, val] : *o)
        if (k == key) return &val;
    }
    return nullptr;
  }
  double number(const std::string& key) const {
    const JsonValue* j = find(key);
    if (j != nullptr) {
      if (const auto* d = std::get_if<double>(&j->v)) return *d;
    }
    return std::numeric_limits<double>::quiet_NaN();
  }
  std::string text(const std::string& key) const {
    const JsonValue* j = find(key);
    if (j != nullptr) {
      if (const auto* s = std::get_if<std::string>(&j->v)) return *s;
    }
    return {};
  }
  const Array* array(const std::string& key) const {
    const JsonValue* j = find(key);
    return j == nullptr ? nullptr : std::get_if<Array>(&j->v);
  }
  const Object* object() const { return std::get_if<Object>(&v); }
};

class JsonParser {
 public:
  JsonParser(const std::string& text, std::string where) : s_(text), where_(std::move(where)) {}
  JsonValue parse() {
    JsonValue v = value(0);
    skip();
    if (i_ != s_.size()) fail("unexpected text after the JSON value");
    return v;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    int line = 1, col = 1;
    for (std::size_t k = 0; k < i_ && k < s_.size(); ++k) {
      if (s_[k] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    throw std::runtime_error(where_ + ":" + std::to_string(line) + ":" + std::to_string(col) + ": " + what);
  }
  void skip() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\n' || s_[i_] == '\t' || s_[i_] == '\r')) ++i_;
  }
  bool eat(const char* word) {
    const std::size_t n = std::strlen(word);
    if (s_.compare(i_, n, word) != 0) return false;
    i_ += n;
    return true;
  }
  std::string str() {
    ++i_;  // opening quote
    std::string out;
    while (i_ < s_.size() && s_[i_] != '"') {
      char c = s_[i_++];
      if (c == '\\') {
        if (i_ >= s_.size()) fail("unterminated string");
        const char e = s_[i_++];
        switch (e) {
          case 'n': out += '\n'; break;
          case 't': out += '\t'; break;
          case 'r': out += '\r'; break;
          case 'b': out += '\b'; break;
          case 'f': out += '\f'; break;
          case 'u': {
            if (i_ + 4 > s_.size()) fail("bad \\u escape");
            const unsigned code = static_cast<unsigned>(std::stoul(s_.substr(i_, 4), nullptr, 16));
            i_ += 4;
            if (code < 0x80) {
              out += static_cast<char>(code);
            } else if (code < 0x800) {
              out += static_cast<char>(0xC0 | (code >> 6));
              out += static_cast<char>(0x80 | (code & 0x3F));
            } else {
              out += static_cast<char>(0xE0 | (code >> 12));
              out += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
              out += static_cast<char>(0x80 | (code & 0x3F));
            }
            break;
          }
          default: out += e;
        }
      } else {
        out += c;
      }
    }
    if (i_ >= s_.size()) fail("unterminated string");
    ++i_;
    return out;
  }
  JsonValue value(int depth) {
    if (depth > 64) fail("nested too deeply");
    skip();
    if (i_ >= s_.size()) fail("unexpected end of the file");
    JsonValue out;
    const char c = s_[i_];
    if (c == '{') {
      ++i_;
      JsonValue::Object o;
      skip();
      if (i_ < s_.size() && s_[i_] == '}') {
        ++i_;
      } else {
        for (;;) {
          skip();
          if (i_ >= s_.size() || s_[i_] != '"') fail("expected a key in quotes");
          std::string key = str();
          skip();
          if (i_ >= s_.size() || s_[i_] != ':') fail("expected ':'");
          ++i_;
          o.emplace_back(std::move(key), value(depth + 1));
          skip();
          if (i_ < s_.size() && s_[i_] == ',') {
            ++i_;
            continue;
          }
          if (i_ < s_.size() && s_[i_] == '}') {
            ++i_;
            break;
          }
          fail("expected ',' or '}'");
        }
      }
      out.v = std::move(o);
    } else if (c == '[') {
      ++i_;
      JsonValue::Array a;
      skip();
      if (i_ < s_.size() && s_[i_] == ']') {
        ++i_;
      } else {
        for (;;) {
          a.push_back(value(depth + 1));
          skip();
          if (i_ < s_.size() && s_[i_] == ',') {
            ++i_;
            continue;
          }
          if (i_ < s_.size() && s_[i_] == ']') {
            ++i_;
            break;
          }
          fail("expected ',' or ']'");
        }
      }
      out.v = std::move(a);
    } else if (c == '"') {
      out.v = str();
    } else if (eat("true")) {
      out.v = true;
    } else if (eat("false")) {
      out.v = false;
    } else if (eat("null")) {
      out.v = nullptr;
    } else {
      const char* begin = s_.c_str() + i_;
      char* end = nullptr;
      const double d = std::strtod(begin, &end);
      if (end == begin) fail("expected a JSON value");
      i_ += static_cast<std::size_t>(end - begin);
      out.v = d;
    }
    return out;
  }

  const std::string& s_;
  std::string where_;
  std::size_t i_ = 0;
};

JsonValue readJson(const fs::path& p) { return JsonParser(slurp(p), p.string()).parse(); }

// ------------------------------------------------------------------------------- formatting ----

std::string shellQuote(const std::string& s) {
  const bool plain = !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || std::strchr("-_./=:,+%@", c) != nullptr;
  });
  if (plain) return s;
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string num(double v, const char* format = "%.6g") {
  if (!std::isfinite(v)) return "";
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

eval::Json jnum(double v) { return std::isfinite(v) ? eval::Json(v) : eval::Json(); }

std::string hex64(std::uint64_t v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

std::string padded(const char* prefix, long value, int width) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%s%0*ld", prefix, width, value);
  return buf;
}

// ----------------------------------------------------------------------------- the study ----

struct VariationInfo {
  std::string name;
  std::vector<std::string> overrides;
  std::vector<std::string> estimators;  ///< labels, in scenario order
  std::string scenario_hash;
};

/// What study.json holds; the summary is computed from this (read back from disk) alone, so that
/// a study and a merge of its shards start from the same bytes.
struct StudyInfo {
  std::string name, study_file, scenario, scenario_path;
  int runs = 0;
  std::uint64_t seed = 0;
  double divergence_threshold_m = 0.0, time_limit_s = 0.0, burn_in_s = 0.0;
  std::vector<VariationInfo> variations;
  Shard shard;

  long units() const { return static_cast<long>(variations.size()) * runs; }
};

eval::Json fingerprintJson(const StudyInfo& s) {
  eval::Json j = eval::Json::object();
  j["name"] = s.name;
  j["scenario"] = s.scenario;
  j["runs"] = s.runs;
  j["seed"] = std::to_string(s.seed);
  j["divergence_threshold_m"] = s.divergence_threshold_m;
  j["burn_in_s"] = s.burn_in_s;
  j["variations"] = eval::Json::array();
  for (const VariationInfo& v : s.variations) {
    eval::Json e = eval::Json::object();
    e["name"] = v.name;
    e["overrides"] = eval::Json::array();
    for (const auto& o : v.overrides) e["overrides"].push(o);
    e["estimators"] = eval::Json::array();
    for (const auto& l : v.estimators) e["estimators"].push(l);
    e["scenario_hash"] = v.scenario_hash;
    j["variations"].push(std::move(e));
  }
  return j;
}

std::string studyJson(const StudyInfo& s) {
  eval::Json j = eval::Json::object();
  j["format"] = "rolab-study-1";
  j["fingerprint"] = fingerprintJson(s);
  j["study_file"] = s.study_file;
  j["scenario_path"] = s.scenario_path;
  j["time_limit_s"] = s.time_limit_s;
  j["shard"] = std::to_string(s.shard.index) + "/" + std::to_string(s.shard.count);
  return j.dump() + "\n";
}

StudyInfo parseStudyJson(const fs::path& path) {
  const JsonValue j = readJson(path);
  if (j.text("format") != "rolab-study-1") throw std::runtime_error(path.string() + ": not a rolab study folder's study.json");
  const JsonValue* f = j.find("fingerprint");
  if (f == nullptr) throw std::runtime_error(path.string() + ": no fingerprint");
  StudyInfo s;
  s.name = f->text("name");
  s.scenario = f->text("scenario");
  s.runs = static_cast<int>(f->number("runs"));
  s.seed = std::stoull(f->text("seed"));
  s.divergence_threshold_m = f->number("divergence_threshold_m");
  s.burn_in_s = f->number("burn_in_s");
  s.study_file = j.text("study_file");
  s.scenario_path = j.text("scenario_path");
  s.time_limit_s = j.number("time_limit_s");
  s.shard = study::parseShard(j.text("shard"));
  if (const auto* vs = f->array("variations")) {
    for (const JsonValue& v : *vs) {
      VariationInfo info;
      info.name = v.text("name");
      info.scenario_hash = v.text("scenario_hash");
      if (const auto* o = v.array("overrides"))
        for (const JsonValue& x : *o) info.overrides.push_back(std::get<std::string>(x.v));
      if (const auto* e = v.array("estimators"))
        for (const JsonValue& x : *e) info.estimators.push_back(std::get<std::string>(x.v));
      s.variations.push_back(std::move(info));
    }
  }
  if (s.runs < 1 || s.variations.empty()) throw std::runtime_error(path.string() + ": no runs or no variations");
  return s;
}

StudyInfo resolveStudy(const scenarios::StudySpec& spec, const Shard& shard) {
  StudyInfo s;
  s.name = spec.name;
  s.study_file = spec.source_path;
  s.scenario = spec.scenario;
  s.scenario_path = fs::absolute(spec.scenario_path).lexically_normal().string();
  s.runs = spec.runs;
  s.seed = spec.seed;
  s.divergence_threshold_m = spec.divergence_threshold_m;
  s.time_limit_s = spec.time_limit_s;
  s.burn_in_s = spec.burn_in_s;
  s.shard = shard;
  for (const auto& v : spec.variations) {
    VariationInfo info;
    info.name = v.name;
    info.overrides = v.overrides;
    const Scenario scn = scenarios::loadScenarioFile(spec.scenario_path, v.overrides);
    for (const auto& e : scn.estimators) info.estimators.push_back(e.label.empty() ? e.name : e.label);
    // Shards on other machines must have run the same scenario: compare the resolved text.
    info.scenario_hash = hex64(hashName(scenarios::dumpScenario(scn)));
    s.variations.push_back(std::move(info));
  }
  return s;
}

fs::path unitDir(const fs::path& root, int variation, int run) {
  return root / "runs" / padded("v", variation, 3) / padded("r", run, 5);
}

std::string runCommandLine(const StudyInfo& s, int variation, std::uint64_t seed) {
  std::string cmd = "rolab run " + shellQuote(s.scenario_path) + " --seed " + std::to_string(seed);
  for (const auto& o : s.variations[static_cast<std::size_t>(variation)].overrides) cmd += " --set " + shellQuote(o);
  return cmd + " --no-video --no-plots";
}

// ------------------------------------------------------------------------- run records ----

struct RunRecord {
  int variation = 0, run = 0;
  std::uint64_t seed = 0;
  bool ok = false;
  std::string reason;
  fs::path folder;  ///< runs/vVVV/rRRRRR
};

std::optional<RunRecord> readRecord(const fs::path& folder) {
  if (!fs::is_regular_file(folder / "entry.json")) return std::nullopt;
  const JsonValue j = readJson(folder / "entry.json");
  RunRecord r;
  r.variation = static_cast<int>(j.number("variation"));
  r.run = static_cast<int>(j.number("run"));
  r.seed = std::stoull(j.text("seed"));
  r.ok = j.text("status") == "ok";
  r.reason = j.text("reason");
  r.folder = folder;
  return r;
}

/// Every finished unit under `root` (the staging folders of interrupted runs are not records).
std::vector<RunRecord> scanRecords(const fs::path& root) {
  std::vector<RunRecord> out;
  if (!fs::is_directory(root / "runs")) return out;
  for (const auto& v : fs::directory_iterator(root / "runs")) {
    if (!v.is_directory()) continue;
    for (const auto& r : fs::directory_iterator(v.path())) {
      const std::string name = r.path().filename().string();
      if (!r.is_directory() || name.find(".partial") != std::string::npos) continue;
      if (auto rec = readRecord(r.path())) out.push_back(std::move(*rec));
    }
  }
  std::sort(out.begin(), out.end(),
            [](const RunRecord& a, const RunRecord& b) { return std::tie(a.variation, a.run) < std::tie(b.variation, b.run); });
  return out;
}

/// Columns of a CSV by header name; rows as text fields.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  int column(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    return -1;
  }
};

Csv readCsv(const fs::path& p) {
  Csv csv;
  std::istringstream in(slurp(p));
  std::string line;
  const auto split = [](const std::string& l) {
    std::vector<std::string> f;
    std::size_t start = 0;
    for (;;) {
      const auto c = l.find(',', start);
      f.push_back(l.substr(start, c == std::string::npos ? std::string::npos : c - start));
      if (c == std::string::npos) break;
      start = c + 1;
    }
    return f;
  };
  if (std::getline(in, line)) csv.header = split(line);
  while (std::getline(in, line)) {
    if (!line.empty()) csv.rows.push_back(split(line));
  }
  return csv;
}

double field(const std::vector<std::string>& row, int col) {
  if (col < 0 || static_cast<std::size_t>(col) >= row.size() || row[static_cast<std::size_t>(col)].empty())
    return std::numeric_limits<double>::quiet_NaN();
  return std::strtod(row[static_cast<std::size_t>(col)].c_str(), nullptr);
}

// ------------------------------------------------------------------------------- summary ----

struct PerRun {
  int run;
  std::uint64_t seed;
  double path_error_m, final_error_m, max_error_m, beacon_error_m;
  bool diverged;
};

struct Group {
  std::string variation, estimator;
  std::vector<std::string> overrides;
  long planned = 0, finished = 0, failed = 0, diverged = 0;
  std::vector<PerRun> per_run;
  std::vector<const RunRecord*> failures;
  AneesSeries pose{3}, beacon{2};
  double nis_sum = 0.0;
  long ranges = 0;
};

/// Adds one finished run's outputs for `label` to the group; throws when they cannot be read.
void addRun(Group& g, const RunRecord& r, const std::string& label, double threshold) {
  const fs::path run = r.folder / "run";
  const Csv pose = readCsv(run / "estimates" / (label + "_pose_errors.csv"));
  const int c_step = pose.column("step"), c_time = pose.column("time_s"), c_err = pose.column("pos_error_m"),
            c_nees = pose.column("nees_pose");
  if (c_step < 0 || c_err < 0 || c_nees < 0) throw std::runtime_error((run / "estimates").string() + ": bad pose_errors.csv");
  PerRun pr{r.run, r.seed, 0.0, std::numeric_limits<double>::quiet_NaN(), 0.0,
            std::numeric_limits<double>::quiet_NaN(), false};
  double se = 0.0;
  for (const auto& row : pose.rows) {
    const long step = static_cast<long>(field(row, c_step));
    const double err = field(row, c_err), nees = field(row, c_nees);
    se += err * err;
    if (!std::isfinite(err) || err > threshold) pr.diverged = true;
    pr.max_error_m = std::isfinite(err) ? std::max(pr.max_error_m, err) : std::numeric_limits<double>::infinity();
    pr.final_error_m = err;
    if (std::isfinite(nees)) g.pose.add(step, field(row, c_time), nees, 1);
  }
  pr.path_error_m = pose.rows.empty() ? std::numeric_limits<double>::quiet_NaN()
                                      : std::sqrt(se / static_cast<double>(pose.rows.size()));
  const fs::path beacons = run / "estimates" / (label + "_beacon_errors.csv");
  if (fs::exists(beacons)) {
    const Csv b = readCsv(beacons);
    const int b_step = b.column("step"), b_time = b.column("time_s"), b_mapped = b.column("mapped"),
              b_rmse = b.column("rmse_m"), b_nees = b.column("nees_mean");
    for (const auto& row : b.rows) {
      const double mapped = field(row, b_mapped), nees = field(row, b_nees);
      // nees_mean averages the mapped beacons that have a covariance; in every estimator those
      // are all mapped beacons or none, so nees_mean·mapped is the NEES sum over `mapped` beacons.
      if (std::isfinite(nees) && mapped > 0)
        g.beacon.add(static_cast<long>(field(row, b_step)), field(row, b_time), nees * mapped, static_cast<long>(mapped));
    }
    if (!b.rows.empty() && field(b.rows.back(), b_mapped) > 0) pr.beacon_error_m = field(b.rows.back(), b_rmse);
  }
  const JsonValue metrics = readJson(run / "metrics.json");
  if (const JsonValue* est = metrics.find("estimators")) {
    if (const JsonValue* m = est->find(label)) {
      const double used = m->number("ranges_used"), nis = m->number("nis_mean");
      if (std::isfinite(used) && used > 0 && std::isfinite(nis)) {
        g.nis_sum += nis * used;
        g.ranges += static_cast<long>(used);
      }
    }
  }
  if (pr.diverged) ++g.diverged;
  ++g.finished;
  g.per_run.push_back(pr);
}

eval::Json statsJson(const study::Stats& s) {
  eval::Json j = eval::Json::object();
  j["mean"] = jnum(s.mean);
  j["median"] = jnum(s.median);
  j["p95"] = jnum(s.p95);
  return j;
}

struct Summary {
  std::vector<Group> groups;
};

Summary summarize(const StudyInfo& s, const std::vector<RunRecord>& records) {
  Summary sum;
  for (std::size_t v = 0; v < s.variations.size(); ++v) {
    for (const auto& label : s.variations[v].estimators) {
      Group g;
      g.variation = s.variations[v].name;
      g.overrides = s.variations[v].overrides;
      g.estimator = label;
      sum.groups.push_back(std::move(g));
    }
  }
  std::size_t first = 0;
  for (std::size_t v = 0; v < s.variations.size(); ++v) {
    const std::size_t n = s.variations[v].estimators.size();
    for (const RunRecord& r : records) {
      if (r.variation != static_cast<int>(v)) continue;
      for (std::size_t e = 0; e < n; ++e) {
        Group& g = sum.groups[first + e];
        ++g.planned;
        if (r.ok) {
          addRun(g, r, g.estimator, s.divergence_threshold_m);
        } else {
          ++g.failed;
          g.failures.push_back(&r);
        }
      }
    }
    first += n;
  }
  return sum;
}

std::vector<double> column(const std::vector<PerRun>& runs, double PerRun::*member) {
  std::vector<double> out;
  for (const PerRun& r : runs)
    if (std::isfinite(r.*member)) out.push_back(r.*member);
  return out;
}

struct AneesView {
  std::vector<AneesSeries::Point> points;
  double mean = std::numeric_limits<double>::quiet_NaN(), inside = std::numeric_limits<double>::quiet_NaN();
  std::pair<double, double> bounds{std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
};

AneesView view(const AneesSeries& series, double burn_in_s) {
  AneesView v;
  v.points = series.points();
  // The burn-in leaves out the start, where the truth begins exactly at the filter's initial mean
  // and so is closer to it than the filter's initial covariance says.
  std::vector<AneesSeries::Point> checked;
  for (const auto& p : v.points)
    if (p.time_s >= burn_in_s - 1e-9) checked.push_back(p);
  if (checked.empty()) return v;
  double total = 0.0;
  long most = 0;
  for (const auto& p : checked) {
    total += p.anees;
    most = std::max(most, p.count);
  }
  v.mean = total / static_cast<double>(checked.size());
  v.inside = AneesSeries::insideFraction(checked);
  // The table's bounds are those of the largest N_k: for the pose, every finished run.
  v.bounds = aneesBounds(static_cast<std::size_t>(most), series.dim());
  return v;
}

std::pair<double, double> nisBounds(long ranges) {
  if (ranges <= 0) return {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  const double m = static_cast<double>(ranges);
  return {chi2Quantile(0.025, m) / m, chi2Quantile(0.975, m) / m};
}

eval::Json aneesJson(const AneesView& v, int dim) {
  if (v.points.empty() || !std::isfinite(v.mean)) return eval::Json();
  eval::Json j = eval::Json::object();
  j["dim"] = dim;
  j["steps"] = static_cast<long>(v.points.size());
  j["mean"] = jnum(v.mean);
  j["lower"] = jnum(v.bounds.first);
  j["upper"] = jnum(v.bounds.second);
  j["inside_fraction"] = jnum(v.inside);
  return j;
}

void writeSummary(const StudyInfo& s, const Summary& sum, const fs::path& out) {
  eval::Json root = eval::Json::object();
  {
    eval::Json& st = root["study"];
    st["name"] = s.name;
    st["scenario"] = s.scenario;
    st["runs"] = s.runs;
    st["seed"] = std::to_string(s.seed);
    st["divergence_threshold_m"] = s.divergence_threshold_m;
    st["burn_in_s"] = s.burn_in_s;
    st["confidence"] = 0.95;
    if (s.shard.count > 1) st["shard"] = std::to_string(s.shard.index) + "/" + std::to_string(s.shard.count);
  }
  root["groups"] = eval::Json::array();
  std::string csv =
      "variation,estimator,runs,finished,failed,diverged,divergence_rate,"
      "path_error_mean_m,path_error_median_m,path_error_p95_m,final_error_mean_m,final_error_median_m,"
      "final_error_p95_m,beacon_error_mean_m,beacon_error_median_m,beacon_error_p95_m,"
      "anees_pose_mean,anees_pose_lower,anees_pose_upper,anees_pose_inside,"
      "anees_beacon_mean,anees_beacon_lower,anees_beacon_upper,anees_beacon_inside,"
      "nis_mean,nis_lower,nis_upper,ranges\n";
  std::string steps =
      "variation,estimator,step,time_s,pose_runs,anees_pose,pose_lower,pose_upper,"
      "beacon_count,anees_beacon,beacon_lower,beacon_upper\n";
  std::string md = "Study `" + s.name + "`: " + std::to_string(s.runs) + " runs per variation, seed " +
                   std::to_string(s.seed) + ", scenario `" + s.scenario + "`, divergence above " + num(s.divergence_threshold_m, "%g") +
                   " m; ANEES bounds two-sided 95 %" +
                   (s.burn_in_s > 0.0 ? ", steps from " + num(s.burn_in_s, "%g") + " s on" : std::string()) + ".\n\n"
                   "| variation | estimator | runs ok / failed | diverged | path error mean / median / p95 [m] | "
                   "beacon error mean / median / p95 [m] | pose ANEES [bounds] | steps inside | "
                   "beacon ANEES [bounds] | steps inside | NIS [bounds] |\n"
                   "|---|---|---|---|---|---|---|---|---|---|---|\n";
  const auto mdNum = [](double v, const char* f = "%.3f") {
    const std::string t = num(v, f);
    return t.empty() ? std::string("–") : t;
  };
  const auto mdStats = [&](const study::Stats& st) {
    return mdNum(st.mean) + " / " + mdNum(st.median) + " / " + mdNum(st.p95);
  };
  const auto mdAnees = [&](const AneesView& a) {
    if (a.points.empty() || !std::isfinite(a.mean)) return std::string("– | –");
    return mdNum(a.mean, "%.2f") + " [" + mdNum(a.bounds.first, "%.2f") + ", " + mdNum(a.bounds.second, "%.2f") +
           "] | " + mdNum(100.0 * a.inside, "%.0f") + " %";
  };

  for (const Group& g : sum.groups) {
    const study::Stats path = study::describe(column(g.per_run, &PerRun::path_error_m));
    const study::Stats fin = study::describe(column(g.per_run, &PerRun::final_error_m));
    const study::Stats bea = study::describe(column(g.per_run, &PerRun::beacon_error_m));
    const AneesView pose = view(g.pose, s.burn_in_s), beacon = view(g.beacon, s.burn_in_s);
    const double nis = g.ranges > 0 ? g.nis_sum / static_cast<double>(g.ranges) : std::numeric_limits<double>::quiet_NaN();
    const auto nb = nisBounds(g.ranges);
    const double rate = g.finished > 0 ? static_cast<double>(g.diverged) / static_cast<double>(g.finished)
                                       : std::numeric_limits<double>::quiet_NaN();

    eval::Json j = eval::Json::object();
    j["variation"] = g.variation;
    j["overrides"] = eval::Json::array();
    for (const auto& o : g.overrides) j["overrides"].push(o);
    j["estimator"] = g.estimator;
    j["runs"] = g.planned;
    j["finished"] = g.finished;
    j["failed"] = g.failed;
    j["diverged"] = g.diverged;
    j["divergence_rate"] = jnum(rate);
    j["path_error_m"] = statsJson(path);
    j["final_error_m"] = statsJson(fin);
    j["beacon_error_m"] = statsJson(bea);
    j["anees_pose"] = aneesJson(pose, 3);
    j["anees_beacon"] = aneesJson(beacon, 2);
    j["nis"] = eval::Json::object();
    j["nis"]["mean"] = jnum(nis);
    j["nis"]["ranges"] = g.ranges;
    j["nis"]["lower"] = jnum(nb.first);
    j["nis"]["upper"] = jnum(nb.second);
    j["failed_runs"] = eval::Json::array();
    for (const RunRecord* r : g.failures) {
      eval::Json f = eval::Json::object();
      f["run"] = r->run;
      f["seed"] = std::to_string(r->seed);
      f["reason"] = r->reason;
      j["failed_runs"].push(std::move(f));
    }
    j["per_run"] = eval::Json::array();
    for (const PerRun& r : g.per_run) {
      eval::Json p = eval::Json::object();
      p["run"] = r.run;
      p["seed"] = std::to_string(r.seed);
      p["path_error_m"] = jnum(r.path_error_m);
      p["final_error_m"] = jnum(r.final_error_m);
      p["max_error_m"] = jnum(r.max_error_m);
      p["beacon_error_m"] = jnum(r.beacon_error_m);
      p["diverged"] = r.diverged;
      j["per_run"].push(std::move(p));
    }
    root["groups"].push(std::move(j));

    const std::string key = csvField(g.variation) + "," + csvField(g.estimator);
    csv += key + "," + std::to_string(g.planned) + "," + std::to_string(g.finished) + "," + std::to_string(g.failed) +
           "," + std::to_string(g.diverged) + "," + num(rate) + "," + num(path.mean) + "," + num(path.median) + "," +
           num(path.p95) + "," + num(fin.mean) + "," + num(fin.median) + "," + num(fin.p95) + "," + num(bea.mean) +
           "," + num(bea.median) + "," + num(bea.p95) + "," + num(pose.mean) + "," + num(pose.bounds.first) + "," +
           num(pose.bounds.second) + "," + num(pose.inside) + "," + num(beacon.mean) + "," +
           num(beacon.bounds.first) + "," + num(beacon.bounds.second) + "," + num(beacon.inside) + "," + num(nis) +
           "," + num(nb.first) + "," + num(nb.second) + "," + std::to_string(g.ranges) + "\n";

    // Per-step rows: the pose and beacon series share steps where both exist.
    std::map<long, std::pair<const AneesSeries::Point*, const AneesSeries::Point*>> by_step;
    for (const auto& p : pose.points) by_step[p.step].first = &p;
    for (const auto& p : beacon.points) by_step[p.step].second = &p;
    for (const auto& [step, pb] : by_step) {
      const auto* p = pb.first;
      const auto* b = pb.second;
      steps += key + "," + std::to_string(step) + "," + num(p ? p->time_s : b->time_s, "%.6f") + "," +
               (p ? std::to_string(p->count) : "") + "," + (p ? num(p->anees) : "") + "," + (p ? num(p->lower) : "") +
               "," + (p ? num(p->upper) : "") + "," + (b ? std::to_string(b->count) : "") + "," +
               (b ? num(b->anees) : "") + "," + (b ? num(b->lower) : "") + "," + (b ? num(b->upper) : "") + "\n";
    }

    md += "| " + g.variation + " | " + g.estimator + " | " + std::to_string(g.finished) + " / " +
          std::to_string(g.failed) + " | " + (std::isfinite(rate) ? mdNum(100.0 * rate, "%.0f") + " %" : "–") + " | " + mdStats(path) + " | " +
          mdStats(bea) + " | " + mdAnees(pose) + " | " + mdAnees(beacon) + " | " + mdNum(nis, "%.2f") + " [" +
          mdNum(nb.first, "%.2f") + ", " + mdNum(nb.second, "%.2f") + "] |\n";
  }
  // Failures belong to a run, not to an estimator: listed once per variation.
  std::string failures;
  std::set<std::string> listed;
  for (const Group& g : sum.groups) {
    if (!listed.insert(g.variation).second) continue;
    for (const RunRecord* r : g.failures)
      failures += "- " + g.variation + ", run " + std::to_string(r->run) + " (seed " + std::to_string(r->seed) +
                  "): " + r->reason + "\n";
  }
  if (!failures.empty()) md += "\nFailed runs:\n\n" + failures;
  writeFileAtomic(out / "summary.json", root.dump() + "\n");
  writeFileAtomic(out / "summary.csv", csv);
  writeFileAtomic(out / "anees.csv", steps);
  writeFileAtomic(out / "summary.md", md);
}

void writeRunsCsv(const std::vector<RunRecord>& records, const StudyInfo& s, const fs::path& out) {
  std::string text = "variation,run,seed,status,reason,folder\n";
  for (const RunRecord& r : records) {
    text += csvField(s.variations[static_cast<std::size_t>(r.variation)].name) + "," + std::to_string(r.run) + "," +
            std::to_string(r.seed) + "," + (r.ok ? "ok" : "failed") + "," + csvField(r.reason) + "," +
            csvField(r.folder.string()) + "\n";
  }
  writeFileAtomic(out / "runs.csv", text);
}

// --------------------------------------------------------------------------------- plots ----

std::string selfExe() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("/proc/self/exe") : p.string();
}

/// Runs `argv` (found on PATH) with this process's stdout and stderr and waits; returns the wait
/// status, or -1 when it could not fork.
int runAndWait(const std::vector<std::string>& argv) {
  std::vector<char*> cargv;
  for (const auto& a : argv) cargv.push_back(const_cast<char*>(a.c_str()));
  cargv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    execvp(cargv[0], cargv.data());
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return status;
}

void makePlots(const fs::path& dir, bool enabled) {
  if (!enabled) return;
  std::vector<fs::path> candidates;
  if (const char* env = std::getenv("ROLAB_PLOT_SCRIPT")) candidates.emplace_back(env);
  candidates.push_back(fs::path(selfExe()).parent_path() / "plot_study.py");
#ifdef ROLAB_TOOLS_DIR
  candidates.push_back(fs::path(ROLAB_TOOLS_DIR) / "plot_study.py");
#endif
  fs::path script;
  for (const auto& c : candidates) {
    if (fs::is_regular_file(c)) {
      script = c;
      break;
    }
  }
  if (script.empty()) {
    std::fprintf(stderr, "rolab study: plots skipped: tools/plot_study.py not found (set ROLAB_PLOT_SCRIPT)\n");
    return;
  }
  // Debian's /usr/bin/python3 has python3-matplotlib; another python3 first on PATH may not.
  const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  const int st = runAndWait({python, script.string(), dir.string()});
  if (st == -1 || !WIFEXITED(st) || WEXITSTATUS(st) == 127) {
    std::fprintf(stderr, "rolab study: plots skipped: could not run %s (install python3 and python3-matplotlib)\n",
                 python.c_str());
  } else if (WEXITSTATUS(st) == 3) {
    std::fprintf(stderr, "rolab study: plots skipped: %s has no matplotlib (apt-get install python3-matplotlib)\n",
                 python.c_str());
  } else if (WEXITSTATUS(st) != 0) {
    std::fprintf(stderr, "rolab study: plot_study.py failed (exit status %d); the summary files are complete\n",
                 WEXITSTATUS(st));
  }
}

// ----------------------------------------------------------------------- the worker pool ----

volatile sig_atomic_t g_interrupted = 0;
int g_lock_fd = -1;  // the study folder's lock; children must not keep it
void onSignal(int) { g_interrupted = 1; }

struct Job {
  long unit;
  int variation, run;
  std::uint64_t seed;
  fs::path staging, final_dir;
  double start_s;
  bool timed_out = false;
};

std::string lastLine(const fs::path& p) {
  std::ifstream in(p);
  std::string line, last;
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;
  }
  constexpr std::size_t kLongest = 300;
  if (last.size() > kLongest) last = last.substr(0, kLongest) + "...";
  return last;
}

/// Starts one run as a child process: a fork of this binary that runs exactly `rolab run` with
/// the recorded arguments (runCommand), so a crash or a hang ends that process only. Forking
/// without exec saves loading the binary's libraries again, which costs more CPU (~0.2 s) than a
/// short run itself. The study is single-threaded, so the child starts from a consistent state.
/// The child gets its own process group (a terminal's Ctrl-C reaches the study, which decides)
/// and dies with the study (PR_SET_PDEATHSIG).
pid_t startRun(const StudyInfo& s, Job& job) {
  fs::create_directories(job.staging);
  // --no-plots: the study plots its summary; per-run plots would cost seconds of Python per run.
  std::vector<std::string> args = {s.scenario_path, "--quiet", "--no-video", "--no-plots", "--seed", std::to_string(job.seed)};
  for (const auto& o : s.variations[static_cast<std::size_t>(job.variation)].overrides) {
    args.push_back("--set");
    args.push_back(o);
  }
  args.push_back("--out");
  args.push_back((job.staging / "run").string());
  const std::string out_path = (job.staging / "stdout.txt").string(), err_path = (job.staging / "stderr.txt").string();
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    signal(SIGINT, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    signal(SIGHUP, SIG_DFL);
    setpgid(0, 0);
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(126);
    if (g_lock_fd >= 0) close(g_lock_fd);
    const int in = open("/dev/null", O_RDONLY);
    const int out = open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (in < 0 || out < 0 || err < 0) _exit(126);
    dup2(in, 0);
    dup2(out, 1);
    dup2(err, 2);
    const int rc = runCommand(args);
    std::fflush(stdout);
    std::fflush(stderr);
    _exit(rc);
  }
  setpgid(pid, pid);
  job.start_s = nowSeconds();
  return pid;
}

std::string describeStatus(int status, const Job& job, double limit_s) {
  if (job.timed_out) return "time limit of " + num(limit_s, "%g") + " s exceeded (killed)";
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    return "killed by signal " + std::to_string(sig) + " (" + strsignal(sig) + ")";
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) != 0) {
    std::string r = "exit status " + std::to_string(WEXITSTATUS(status));
    const std::string last = lastLine(job.staging / "stderr.txt");
    if (!last.empty()) r += ": " + last;
    return r;
  }
  return {};
}

void finishRun(const Job& job, int status, const StudyInfo& s) {
  std::string reason = describeStatus(status, job, s.time_limit_s);
  if (reason.empty() && !fs::is_regular_file(job.staging / "run" / "metrics.json")) reason = "no run folder written";
  std::error_code ec;
  fs::remove(job.staging / "stdout.txt", ec);
  if (!reason.empty()) fs::remove_all(job.staging / "run.partial", ec);
  eval::Json e = eval::Json::object();
  e["variation"] = job.variation;
  e["variation_name"] = s.variations[static_cast<std::size_t>(job.variation)].name;
  e["run"] = job.run;
  e["seed"] = std::to_string(job.seed);
  e["status"] = reason.empty() ? "ok" : "failed";
  e["reason"] = reason;
  e["command"] = runCommandLine(s, job.variation, job.seed);
  e["wall_s"] = nowSeconds() - job.start_s;
  writeFileAtomic(job.staging / "entry.json", e.dump() + "\n");
  fs::create_directories(job.final_dir.parent_path());
  fs::rename(job.staging, job.final_dir);
}

struct PoolResult {
  long executed = 0, failed = 0;
  bool interrupted = false;
};

PoolResult runPool(const StudyInfo& s, std::vector<Job> pending, int jobs, bool quiet) {
  PoolResult result;
  std::map<pid_t, Job> running;
  Progress progress("study", static_cast<long>(pending.size()), !quiet);
  std::reverse(pending.begin(), pending.end());  // pop from the back, in unit order
  while (!pending.empty() || !running.empty()) {
    if (g_interrupted) {
      for (auto& [pid, job] : running) kill(-pid, SIGKILL);
      for (auto& [pid, job] : running) {
        int st;
        while (waitpid(pid, &st, 0) < 0 && errno == EINTR) {
        }
        std::error_code ec;
        fs::remove_all(job.staging, ec);
      }
      result.interrupted = true;
      break;
    }
    while (static_cast<int>(running.size()) < jobs && !pending.empty()) {
      Job job = std::move(pending.back());
      pending.pop_back();
      const pid_t pid = startRun(s, job);
      running.emplace(pid, std::move(job));
    }
    int status = 0;
    const pid_t done = waitpid(-1, &status, WNOHANG);
    if (done > 0) {
      auto it = running.find(done);
      if (it == running.end()) continue;
      finishRun(it->second, status, s);
      const auto rec = readRecord(it->second.final_dir);
      ++result.executed;
      if (rec && !rec->ok) {
        ++result.failed;
        if (!quiet)
          std::fprintf(stderr, "%srolab study: %s run %d failed: %s\n", isatty(STDERR_FILENO) == 1 ? "\r\033[K" : "",
                       s.variations[static_cast<std::size_t>(rec->variation)].name.c_str(), rec->run, rec->reason.c_str());
      }
      running.erase(it);
      progress.update(result.executed);
      continue;
    }
    const double now = nowSeconds();
    for (auto& [pid, job] : running) {
      if (!job.timed_out && now - job.start_s > s.time_limit_s) {
        job.timed_out = true;
        kill(-pid, SIGKILL);
        kill(pid, SIGKILL);
      }
    }
    progress.update(result.executed);
    const timespec pause{0, 20'000'000};
    nanosleep(&pause, nullptr);
  }
  if (!result.interrupted) progress.finish();
  return result;
}

// ------------------------------------------------------------------------- command line ----

struct Options {
  std::vector<std::string> positional;
  std::map<std::string, std::string> values;
  std::set<std::string> flags;
};

Options parseArgs(const std::vector<std::string>& args, const std::set<std::string>& flags,
                  const std::set<std::string>& valued) {
  Options o;
  for (std::size_t i = 0; i < args.size(); ++i) {
    std::string a = args[i], value;
    if (a.rfind("--", 0) != 0) {
      o.positional.push_back(a);
      continue;
    }
    const auto eq = a.find('=');
    const bool inline_value = eq != std::string::npos;
    if (inline_value) {
      value = a.substr(eq + 1);
      a = a.substr(0, eq);
    }
    if (flags.count(a) != 0) {
      if (inline_value) throw UsageError(a + " takes no value");
      o.flags.insert(a);
    } else if (valued.count(a) != 0) {
      if (!inline_value) {
        if (i + 1 >= args.size()) throw UsageError(a + " needs a value");
        value = args[++i];
      }
      if (o.values.count(a) != 0) throw UsageError(a + " given more than once");
      o.values[a] = value;
    } else {
      std::string known;
      for (const auto& f : flags) known += " " + f;
      for (const auto& v : valued) known += " " + v;
      throw UsageError("unknown option '" + a + "'; options are" + known);
    }
  }
  return o;
}

int parseJobs(const std::string& text) {
  char* end = nullptr;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || v < 1 || v > 4096) throw UsageError("--jobs expects a whole number >= 1, got '" + text + "'");
  return static_cast<int>(v);
}

const char* kStudyHelp =
    "usage: rolab study STUDY.yaml --out DIR [--jobs N] [--shard K/N] [--no-plots] [--quiet]\n"
    "\n"
    "Runs a Monte-Carlo study: every variation of the study file's scenario, `runs` times, each run a\n"
    "`rolab run` child process with the seed derived from the study seed and the run index (the same\n"
    "seeds for every variation). Finished runs land in DIR/runs/ atomically; started again with the\n"
    "same arguments, a study skips what is done. A run that crashes, fails or exceeds time_limit_s is\n"
    "recorded as failed with its reason and the study goes on. Writes DIR/summary.json, summary.csv,\n"
    "summary.md, anees.csv, runs.csv and plots/ (with /usr/bin/python3 and matplotlib).\n"
    "\n"
    "  --out DIR      the study folder (created, or resumed when it holds this study)\n"
    "  --jobs N       runs at the same time (default: one per core)\n"
    "  --shard K/N    only the K-th of N slices of the runs; combine the folders with rolab merge\n"
    "  --no-plots     do not call tools/plot_study.py\n"
    "  --quiet        no progress on stderr\n"
    "\n"
    "Study file keys: see scenarios/study.h (version, name, scenario, runs, seed, divergence_threshold_m,\n"
    "time_limit_s, set, variations, grid).\n";

const char* kMergeHelp =
    "usage: rolab merge DIR... --out DIR [--no-plots]\n"
    "\n"
    "Combines the folders of the shards of one study (rolab study --shard K/N) into the summary an\n"
    "unsharded study gives (byte-identical summary.json, summary.csv, summary.md, anees.csv). Every run\n"
    "of the study must be in exactly one of the folders, and all must come from the same study file\n"
    "and scenario.\n";

// Takes the folder lock: two studies writing one folder would race on its runs.
int lockFolder(const fs::path& dir) {
  const int fd = open((dir / ".lock").c_str(), O_RDWR | O_CREAT, 0644);
  if (fd < 0) throw std::runtime_error("cannot create " + (dir / ".lock").string() + ": " + std::strerror(errno));
  if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
    close(fd);
    throw std::runtime_error("another rolab study is using " + dir.string());
  }
  return fd;
}

void removeStaging(const fs::path& root) {
  if (!fs::is_directory(root / "runs")) return;
  for (const auto& v : fs::directory_iterator(root / "runs")) {
    if (!v.is_directory()) continue;
    std::vector<fs::path> stale;
    for (const auto& r : fs::directory_iterator(v.path()))
      if (r.path().filename().string().find(".partial") != std::string::npos) stale.push_back(r.path());
    for (const auto& p : stale) fs::remove_all(p);
  }
}

}  // namespace

int studyCommand(const std::vector<std::string>& argv) {
  StudyInfo info;
  fs::path root;
  int jobs = 1;
  bool quiet = false, plots = true;
  try {
    const Options o = parseArgs(argv, {"--help", "--quiet", "--no-plots"}, {"--out", "--jobs", "--shard"});
    if (o.flags.count("--help") != 0) {
      std::fputs(kStudyHelp, stdout);
      return 0;
    }
    if (o.positional.size() != 1) throw UsageError("expected one study file\n\n" + std::string(kStudyHelp));
    if (o.values.count("--out") == 0) throw UsageError("--out DIR is required");
    root = o.values.at("--out");
    const unsigned cores = std::thread::hardware_concurrency();
    jobs = o.values.count("--jobs") != 0 ? parseJobs(o.values.at("--jobs")) : static_cast<int>(std::max(1u, cores));
    Shard shard;
    if (o.values.count("--shard") != 0) {
      try {
        shard = study::parseShard(o.values.at("--shard"));
      } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());
      }
    }
    quiet = o.flags.count("--quiet") != 0;
    plots = o.flags.count("--no-plots") == 0;
    info = resolveStudy(scenarios::loadStudyFile(o.positional[0]), shard);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rolab study: %s\n", e.what());
    return 2;
  }

  try {
    fs::create_directories(root);
    const int lock = lockFolder(root);
    g_lock_fd = lock;
    const std::string spec = studyJson(info);
    if (fs::exists(root / "study.json")) {
      const StudyInfo before = parseStudyJson(root / "study.json");
      if (fingerprintJson(before).dump() != fingerprintJson(info).dump() || before.shard.index != info.shard.index ||
          before.shard.count != info.shard.count) {
        std::fprintf(stderr,
                     "rolab study: %s holds a different study (or shard); choose another --out or remove it\n",
                     root.string().c_str());
        close(lock);
        return 2;
      }
    } else {
      for (const auto& entry : fs::directory_iterator(root)) {
        if (entry.path().filename() != ".lock") {
          std::fprintf(stderr, "rolab study: %s is not empty and holds no study.json; choose another --out\n",
                       root.string().c_str());
          close(lock);
          return 2;
        }
      }
    }
    writeFileAtomic(root / "study.json", spec);
    // The summary is computed from study.json as read back, exactly as rolab merge does.
    info = parseStudyJson(root / "study.json");
    removeStaging(root);

    std::vector<Job> pending;
    long in_shard = 0;
    for (int v = 0; v < static_cast<int>(info.variations.size()); ++v) {
      for (int i = 0; i < info.runs; ++i) {
        const long unit = static_cast<long>(v) * info.runs + i;
        if (!study::inShard(unit, info.shard)) continue;
        ++in_shard;
        const fs::path final_dir = unitDir(root, v, i);
        if (fs::is_regular_file(final_dir / "entry.json")) continue;
        Job job;
        job.unit = unit;
        job.variation = v;
        job.run = i;
        job.seed = scenarios::runSeed(info.seed, i);
        job.final_dir = final_dir;
        job.staging = final_dir.string() + ".partial-" + std::to_string(getpid());
        pending.push_back(std::move(job));
      }
    }
    if (!quiet) {
      std::fprintf(stderr, "rolab study: %s: %ld runs%s, %ld to do, %d worker%s\n", info.name.c_str(), in_shard,
                   info.shard.count > 1 ? (" in shard " + std::to_string(info.shard.index) + "/" +
                                           std::to_string(info.shard.count)).c_str()
                                        : "",
                   static_cast<long>(pending.size()), jobs, jobs == 1 ? "" : "s");
    }
    struct sigaction sa {};
    sa.sa_handler = onSignal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    sigaction(SIGHUP, &sa, nullptr);
    const double t0 = nowSeconds();
    const PoolResult pool = runPool(info, std::move(pending), jobs, quiet);
    const double elapsed = nowSeconds() - t0;
    if (pool.interrupted) {
      std::fprintf(stderr, "rolab study: interrupted after %ld runs; run the same command again to resume\n",
                   pool.executed);
      close(lock);
      return 130;
    }
    if (!quiet && pool.executed > 0) {
      std::fprintf(stderr, "rolab study: %ld runs in %.1f s (%.1f runs/min with %d worker%s), %ld failed\n",
                   pool.executed, elapsed, 60.0 * static_cast<double>(pool.executed) / elapsed, jobs,
                   jobs == 1 ? "" : "s", pool.failed);
    }
    const std::vector<RunRecord> records = scanRecords(root);
    writeSummary(info, summarize(info, records), root);
    writeRunsCsv(records, info, root);
    makePlots(root, plots);
    close(lock);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rolab study: %s\n", e.what());
    return 1;
  }
  std::printf("%s\n", root.string().c_str());
  return 0;
}

int mergeCommand(const std::vector<std::string>& argv) {
  fs::path out;
  std::vector<fs::path> dirs;
  bool plots = true;
  try {
    const Options o = parseArgs(argv, {"--help", "--no-plots"}, {"--out"});
    if (o.flags.count("--help") != 0) {
      std::fputs(kMergeHelp, stdout);
      return 0;
    }
    if (o.positional.empty()) throw UsageError("expected at least one study folder\n\n" + std::string(kMergeHelp));
    if (o.values.count("--out") == 0) throw UsageError("--out DIR is required");
    out = o.values.at("--out");
    if (fs::exists(out)) throw UsageError("output folder '" + out.string() + "' already exists; choose another --out");
    for (const auto& p : o.positional) dirs.emplace_back(p);
    plots = o.flags.count("--no-plots") == 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rolab merge: %s\n", e.what());
    return 2;
  }
  try {
    std::optional<StudyInfo> info;
    std::string fingerprint;
    std::map<std::pair<int, int>, RunRecord> units;
    std::map<std::pair<int, int>, fs::path> origin;
    for (const fs::path& d : dirs) {
      if (!fs::is_regular_file(d / "study.json")) throw UsageError(d.string() + " is not a study folder (no study.json)");
      const StudyInfo s = parseStudyJson(d / "study.json");
      const std::string f = fingerprintJson(s).dump();
      if (!info) {
        info = s;
        fingerprint = f;
      } else if (f != fingerprint) {
        throw UsageError(d.string() + " holds a different study than " + dirs.front().string() +
                         " (study file, scenario, seeds or variations differ)");
      }
      for (RunRecord& r : scanRecords(d)) {
        const std::pair<int, int> key{r.variation, r.run};
        if (units.count(key) != 0) {
          throw UsageError("run " + std::to_string(r.run) + " of variation '" +
                           s.variations[static_cast<std::size_t>(r.variation)].name + "' is in both " +
                           origin[key].string() + " and " + d.string());
        }
        origin[key] = d;
        units.emplace(key, std::move(r));
      }
    }
    long missing = 0;
    std::string example;
    for (int v = 0; v < static_cast<int>(info->variations.size()); ++v) {
      for (int i = 0; i < info->runs; ++i) {
        if (units.count({v, i}) != 0) continue;
        if (missing++ == 0) example = "run " + std::to_string(i) + " of variation '" + info->variations[static_cast<std::size_t>(v)].name + "'";
      }
    }
    if (missing > 0) {
      throw UsageError(std::to_string(missing) + " of " + std::to_string(info->units()) +
                       " runs are in none of the folders (first: " + example +
                       "); run the missing shards (or finish interrupted ones) first");
    }
    std::vector<RunRecord> records;
    for (auto& [key, r] : units) records.push_back(std::move(r));
    info->shard = Shard{};
    // Built beside the target and renamed, like a run folder: a folder that exists is whole.
    const fs::path staging = out.string() + ".partial";
    fs::remove_all(staging);
    fs::create_directories(staging);
    writeFileAtomic(staging / "study.json", studyJson(*info));
    {
      std::string list;
      for (const auto& d : dirs) list += fs::absolute(d).lexically_normal().string() + "\n";
      writeFileAtomic(staging / "merged_from.txt", list);
    }
    const StudyInfo merged = parseStudyJson(staging / "study.json");
    writeSummary(merged, summarize(merged, records), staging);
    writeRunsCsv(records, merged, staging);
    fs::rename(staging, out);
    makePlots(out, plots);
  } catch (const UsageError& e) {
    std::fprintf(stderr, "rolab merge: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rolab merge: %s\n", e.what());
    return 1;
  }
  std::printf("%s\n", out.string().c_str());
  return 0;
}

}  // namespace rolab::tools
