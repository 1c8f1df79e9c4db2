#include "eval/study_summary.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "eval/consistency.h"

namespace rolab::eval {

namespace fs = std::filesystem;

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

namespace {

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

/// The elements of member `key` (none when it is missing or not an array).
const Json::Array& items(const Json& j, const std::string& key) {
  static const Json::Array kNone;
  const Json* a = j.find(key);
  return a != nullptr ? a->items() : kNone;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + p.string());
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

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

}  // namespace

namespace {

/// The study's identity and thresholds, first in the fingerprint and in summary.json's "study".
Json studyHead(const StudyInfo& s) {
  Json j = Json::object();
  j["name"] = s.name;
  j["scenario"] = s.scenario;
  j["runs"] = s.runs;
  j["seed"] = std::to_string(s.seed);
  j["divergence_threshold_m"] = s.divergence_threshold_m;
  j["burn_in_s"] = s.burn_in_s;
  return j;
}

}  // namespace

Json fingerprintJson(const StudyInfo& s) {
  Json j = studyHead(s);
  j["variations"] = Json::array();
  for (const VariationInfo& v : s.variations) {
    Json e = Json::object();
    e["name"] = v.name;
    e["overrides"] = Json::array();
    for (const auto& o : v.overrides) e["overrides"].push(o);
    e["estimators"] = Json::array();
    for (const auto& l : v.estimators) e["estimators"].push(l);
    e["scenario_hash"] = v.scenario_hash;
    j["variations"].push(std::move(e));
  }
  return j;
}

std::string studyJson(const StudyInfo& s) {
  Json j = Json::object();
  j["format"] = "rolab-study-1";
  j["fingerprint"] = fingerprintJson(s);
  j["study_file"] = s.study_file;
  j["scenario_path"] = s.scenario_path;
  j["time_limit_s"] = s.time_limit_s;
  j["shard"] = std::to_string(s.shard.index) + "/" + std::to_string(s.shard.count);
  return j.dump() + "\n";
}

StudyInfo parseStudyJson(const fs::path& path) {
  const Json j = Json::parseFile(path);
  if (j.text("format") != "rolab-study-1") throw std::runtime_error(path.string() + ": not a rolab study folder's study.json");
  const Json* f = j.find("fingerprint");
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
  s.shard = parseShard(j.text("shard"));
  for (const Json& v : items(*f, "variations")) {
    VariationInfo info;
    info.name = v.text("name");
    info.scenario_hash = v.text("scenario_hash");
    for (const Json& x : items(v, "overrides")) info.overrides.push_back(x.text());
    for (const Json& x : items(v, "estimators")) info.estimators.push_back(x.text());
    s.variations.push_back(std::move(info));
  }
  if (s.runs < 1 || s.variations.empty()) throw std::runtime_error(path.string() + ": no runs or no variations");
  return s;
}

std::optional<RunRecord> readRecord(const fs::path& folder) {
  if (!fs::is_regular_file(folder / "entry.json")) return std::nullopt;
  const Json j = Json::parseFile(folder / "entry.json");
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

namespace {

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
  // The NIS sum a consistent filter would give over those ranges (mean, variance), with each run's gate.
  double nis_expected_sum = 0.0, nis_expected_variance = 0.0;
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
  const Json metrics = Json::parseFile(run / "metrics.json");
  if (const Json* est = metrics.find("estimators")) {
    if (const Json* m = est->find(label)) {
      const double used = m->number("ranges_used"), nis = m->number("nis_mean");
      if (std::isfinite(used) && used > 0 && std::isfinite(nis)) {
        g.nis_sum += nis * used;
        g.ranges += static_cast<long>(used);
        double gate = std::numeric_limits<double>::infinity();
        if (const Json* d = m->find("details"))
          if (d->find("gate_chi2")) gate = d->number("gate_chi2");
        const auto [mean, variance] = nisMoments(gate);
        g.nis_expected_sum += mean * used;
        g.nis_expected_variance += variance * used;
      }
    }
  }
  if (pr.diverged) ++g.diverged;
  ++g.finished;
  g.per_run.push_back(pr);
}

Json statsJson(const Stats& s) {
  Json j = Json::object();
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

Json aneesJson(const AneesSummary& v, int dim) {
  if (v.points.empty() || !std::isfinite(v.mean)) return Json();
  Json j = Json::object();
  j["dim"] = dim;
  j["steps"] = static_cast<long>(v.points.size());
  j["mean"] = jnum(v.mean);
  j["lower"] = jnum(v.bounds.first);
  j["upper"] = jnum(v.bounds.second);
  j["inside_fraction"] = jnum(v.inside);
  return j;
}

SummaryFiles summaryFiles(const StudyInfo& s, const Summary& sum) {
  Json root = Json::object();
  {
    Json& st = root["study"] = studyHead(s);
    st["confidence"] = 0.95;
    if (s.shard.count > 1) st["shard"] = std::to_string(s.shard.index) + "/" + std::to_string(s.shard.count);
  }
  root["groups"] = Json::array();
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
  const auto mdStats = [&](const Stats& st) {
    return mdNum(st.mean) + " / " + mdNum(st.median) + " / " + mdNum(st.p95);
  };
  const auto mdAnees = [&](const AneesSummary& a) {
    if (a.points.empty() || !std::isfinite(a.mean)) return std::string("– | –");
    return mdNum(a.mean, "%.2f") + " [" + mdNum(a.bounds.first, "%.2f") + ", " + mdNum(a.bounds.second, "%.2f") +
           "] | " + mdNum(100.0 * a.inside, "%.0f") + " %";
  };

  for (const Group& g : sum.groups) {
    const Stats path = describe(column(g.per_run, &PerRun::path_error_m));
    const Stats fin = describe(column(g.per_run, &PerRun::final_error_m));
    const Stats bea = describe(column(g.per_run, &PerRun::beacon_error_m));
    const AneesSummary pose = summarizeAnees(g.pose, s.burn_in_s), beacon = summarizeAnees(g.beacon, s.burn_in_s);
    const double nis = g.ranges > 0 ? g.nis_sum / static_cast<double>(g.ranges) : std::numeric_limits<double>::quiet_NaN();
    const auto nb = nisBounds(g.ranges, g.nis_expected_sum, g.nis_expected_variance);
    const double nis_expected =
        g.ranges > 0 ? g.nis_expected_sum / static_cast<double>(g.ranges) : std::numeric_limits<double>::quiet_NaN();
    const double rate = g.finished > 0 ? static_cast<double>(g.diverged) / static_cast<double>(g.finished)
                                       : std::numeric_limits<double>::quiet_NaN();

    Json j = Json::object();
    j["variation"] = g.variation;
    j["overrides"] = Json::array();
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
    j["nis"] = Json::object();
    j["nis"]["mean"] = jnum(nis);
    j["nis"]["ranges"] = g.ranges;
    j["nis"]["expected"] = jnum(nis_expected);
    j["nis"]["lower"] = jnum(nb.first);
    j["nis"]["upper"] = jnum(nb.second);
    j["failed_runs"] = Json::array();
    for (const RunRecord* r : g.failures) {
      Json f = Json::object();
      f["run"] = r->run;
      f["seed"] = std::to_string(r->seed);
      f["reason"] = r->reason;
      j["failed_runs"].push(std::move(f));
    }
    j["per_run"] = Json::array();
    for (const PerRun& r : g.per_run) {
      Json p = Json::object();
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
  return {root.dump() + "\n", csv, steps, md};
}

}  // namespace

std::string runsCsv(const std::vector<RunRecord>& records, const StudyInfo& s) {
  std::string text = "variation,run,seed,status,reason,folder\n";
  for (const RunRecord& r : records) {
    text += csvField(s.variations[static_cast<std::size_t>(r.variation)].name) + "," + std::to_string(r.run) + "," +
            std::to_string(r.seed) + "," + (r.ok ? "ok" : "failed") + "," + csvField(r.reason) + "," +
            csvField(r.folder.string()) + "\n";
  }
  return text;
}

SummaryFiles summarizeStudy(const StudyInfo& s, const std::vector<RunRecord>& records) {
  return summaryFiles(s, summarize(s, records));
}

}  // namespace rolab::eval
