// Monte-Carlo studies (rolab study / rolab merge) and the per-frame pose errors they read: the
// statistics on their own, then the real binary on the shipped example study.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "eval/json.h"
#include "scenarios/loader.h"
#include "scenarios/study.h"
#include "tests/support/cli.h"

namespace fs = std::filesystem;

namespace {

const std::string kRolab = std::string(ROLAB_BINARY_DIR) + "/bin/rolab";
const std::string kStudies = std::string(ROLAB_SOURCE_DIR) + "/scenarios/studies";
const std::string kExample = kStudies + "/ekf_loc_consistency.yaml";
const std::string kBenign = kStudies + "/benign_loc.yaml";

using rolab::test::ScratchDir;
using Result = rolab::test::CommandResult;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Result rolab(const std::string& args) { return rolab::test::runCommand(kRolab + " " + args); }

/// summary.csv as variation -> column -> text.
std::map<std::string, std::map<std::string, std::string>> summaryCsv(const fs::path& dir) {
  std::istringstream in(slurp(dir / "summary.csv"));
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  std::stringstream hs(line);
  for (std::string c; std::getline(hs, c, ',');) header.push_back(c);
  std::map<std::string, std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) f.push_back(c);
    f.resize(header.size());
    for (std::size_t i = 0; i < header.size(); ++i) rows[f[0]][header[i]] = f[i];
  }
  return rows;
}

/// A study file in `dir` on the benign scenario (absolute path), with extra YAML lines.
fs::path writeStudy(const fs::path& dir, const std::string& name, int runs, const std::string& extra) {
  const fs::path p = dir / (name + ".yaml");
  std::ofstream(p) << "version: 1\nname: " << name << "\nscenario: " << kBenign << "\nruns: " << runs
                   << "\nseed: 11\ndivergence_threshold_m: 1.0\nburn_in_s: 5\n"
                   << extra;
  return p;
}

const char* kTwoVariations =
    "variations:\n"
    "  - {name: nominal, set: []}\n"
    "  - {name: noisy, set: [sensors.uwb.sigma_m=0.2, range.sigma_m=0.2]}\n";

void expectSameSummaries(const fs::path& a, const fs::path& b) {
  for (const char* f : {"summary.json", "summary.csv", "summary.md", "anees.csv"}) {
    ASSERT_TRUE(fs::exists(a / f)) << a / f;
    ASSERT_TRUE(fs::exists(b / f)) << b / f;
    EXPECT_EQ(slurp(a / f), slurp(b / f)) << f;
  }
}

// ------------------------------------------------------------------------------ statistics ----

TEST(StudyStats, RunSeedsDependOnTheRunNotTheVariation) {
  using rolab::scenarios::runSeed;
  EXPECT_EQ(runSeed(11, 3), runSeed(11, 3));
  EXPECT_NE(runSeed(11, 3), runSeed(11, 4));
  EXPECT_NE(runSeed(11, 3), runSeed(12, 3));
}

// ------------------------------------------------------------------------------ study files ----

TEST(StudyFile, BadOverrideIsReportedWhereTheStudyFileWritesIt) {
  ScratchDir tmp;
  // Line 10 holds the override; 'sigma' is not a key of sensors.uwb.
  const fs::path p = writeStudy(tmp.path(), "bad", 2,
                                "variations:\n"
                                "  - name: typo\n"
                                "    set: [sensors.uwb.sigma=0.2]\n");
  try {
    rolab::scenarios::loadStudyFile(p.string());
    FAIL() << "expected an error";
  } catch (const rolab::scenarios::ScenarioError& e) {
    EXPECT_EQ(e.file(), p.string());
    EXPECT_EQ(e.line(), 10);
    EXPECT_GE(e.column(), 11);  // inside "sensors.uwb.sigma=0.2", which starts at column 11
    EXPECT_NE(std::string(e.what()).find("did you mean 'sigma_m'"), std::string::npos) << e.what();
  }
}

TEST(StudyFile, UnknownKeyAndMissingKeysAreRejected) {
  ScratchDir tmp;
  const fs::path p = writeStudy(tmp.path(), "typo", 2, "runz: 3\n");
  try {
    rolab::scenarios::loadStudyFile(p.string());
    FAIL() << "expected an error";
  } catch (const rolab::scenarios::ScenarioError& e) {
    EXPECT_EQ(e.line(), 8);
    EXPECT_NE(std::string(e.what()).find("did you mean 'runs'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(rolab::scenarios::loadStudyString("version: 1\nscenario: x.yaml\n", "s.yaml"), rolab::scenarios::ScenarioError);
  const fs::path zero = writeStudy(tmp.path(), "zero", 0, "");
  EXPECT_THROW(rolab::scenarios::loadStudyFile(zero.string()), rolab::scenarios::ScenarioError);
}

TEST(StudyFile, GridExpandsToEveryCombination) {
  ScratchDir tmp;
  const fs::path p = writeStudy(tmp.path(), "grid", 2,
                                std::string(kTwoVariations) +
                                    "grid:\n  - {key: sensors.uwb.rate_hz, values: [5, 10]}\n"
                                    "  - {key: range.gate.probability, values: [0.99, 0.999, 1]}\n");
  // range.gate.probability is not a key (gate is a sibling of range): rejected before any run.
  EXPECT_THROW(rolab::scenarios::loadStudyFile(p.string()), rolab::scenarios::ScenarioError);
  const fs::path ok = writeStudy(tmp.path(), "grid2", 2,
                                 std::string(kTwoVariations) +
                                     "grid:\n  - {key: sensors.uwb.rate_hz, values: [5, 10]}\n"
                                     "  - {key: gate.probability, values: [0.99, 0.999, 1]}\n");
  const auto spec = rolab::scenarios::loadStudyFile(ok.string());
  ASSERT_EQ(spec.variations.size(), 2u * 2u * 3u);
  EXPECT_EQ(spec.variations[1].name, "nominal,sensors.uwb.rate_hz=5,gate.probability=0.999");
  EXPECT_EQ(spec.variations[1].overrides.back(), "gate.probability=0.999");
}

// ---------------------------------------------------------------------------- pose errors ----

TEST(PoseErrors, RowsAreEstimateMinusTruthWithNees) {
  ScratchDir tmp;
  const fs::path out = tmp.path() / "run";
  ASSERT_EQ(rolab("run " + kBenign + " --quiet --no-video --out " + out.string()).status, 0);
  std::istringstream csv(slurp(out / "estimates/ekf-loc_pose_errors.csv"));
  std::istringstream est(slurp(out / "estimates/ekf-loc.tum")), truth(slurp(out / "truth.tum"));
  std::string line, e_line, t_line;
  std::getline(csv, line);
  EXPECT_EQ(line, "step,time_s,err_x_m,err_y_m,err_theta_rad,pos_error_m,nees_pose,ms_step");
  for (int skip = 0; skip < 2; ++skip) {  // the TUM comment and the initial pose (step 0)
    std::getline(est, e_line);
    std::getline(truth, t_line);
  }
  long rows = 0;
  while (std::getline(csv, line) && std::getline(est, e_line) && std::getline(truth, t_line)) {
    ++rows;
    long step;
    double t, ex, ey, eth, pos, nees;
    ASSERT_EQ(std::sscanf(line.c_str(), "%ld,%lf,%lf,%lf,%lf,%lf,%lf", &step, &t, &ex, &ey, &eth, &pos, &nees), 7) << line;
    double te, xe, ye, tt, xt, yt;
    std::sscanf(e_line.c_str(), "%lf %lf %lf", &te, &xe, &ye);
    std::sscanf(t_line.c_str(), "%lf %lf %lf", &tt, &xt, &yt);
    EXPECT_EQ(step, rows);
    EXPECT_NEAR(t, te, 1e-6);
    // The TUM files round to 1e-9 m, the CSV to 9 significant digits.
    EXPECT_NEAR(ex, xe - xt, 1e-8 + 1e-8 * std::abs(ex));
    EXPECT_NEAR(ey, ye - yt, 1e-8 + 1e-8 * std::abs(ey));
    EXPECT_NEAR(pos, std::hypot(ex, ey), 1e-8);
    EXPECT_GE(nees, 0.0);
  }
  EXPECT_EQ(rows, 200);  // 20 s at dt 0.1 s
}

// --------------------------------------------------------------------------- the example ----

// The consistency suite's checks (tools/consistency.sh, README): the default scenario as it ships
// is consistent (ANEES inside its bounds, >= 90 % of the steps), and EKF-SLAM with and without
// beacon-to-beacon ranges is consistent in its poses and its beacons when its noise is matched
// and above both bounds with every σ / 3. The beacons' ANEES was 4.6 / 4.4 against [1.73, 2.29]
// before the grid's fine moments and slam.init_path_correlation.
TEST(Study, TheDefaultScenarioAndEkfSlamAreConsistent) {
  ScratchDir tmp;
  const Result d = rolab("study " + kStudies + "/default_loc.yaml --out " + (tmp.path() / "d").string() +
                         " --jobs 2 --no-plots --quiet");
  ASSERT_EQ(d.status, 0) << d.err;
  auto def = summaryCsv(tmp.path() / "d");
  // "filter": the online estimate, >= 90 % of its steps inside; "nominal", the default (smoothed)
  // trajectory: its ANEES inside the bounds (87 % of the steps inside, README).
  for (const char* v : {"nominal", "filter"}) {
    SCOPED_TRACE(v);
    ASSERT_EQ(def.count(v), 1u);
    EXPECT_EQ(def[v]["finished"], "50");
    EXPECT_GT(std::stod(def[v]["anees_pose_mean"]), std::stod(def[v]["anees_pose_lower"]));
    EXPECT_LT(std::stod(def[v]["anees_pose_mean"]), std::stod(def[v]["anees_pose_upper"]));
  }
  EXPECT_GE(std::stod(def["filter"]["anees_pose_inside"]), 0.90);
  // The smoothed path is the better one: its mean error below the filter's.
  EXPECT_LT(std::stod(def["nominal"]["path_error_mean_m"]), std::stod(def["filter"]["path_error_mean_m"]));

  for (const std::string study : {"ekf_slam", "ekf_slam_b2b"}) {
    SCOPED_TRACE(study);
    const fs::path out = tmp.path() / study;
    const Result s = rolab("study " + kStudies + "/consistency/" + study + ".yaml --out " + out.string() +
                           " --jobs 2 --no-plots --quiet");
    ASSERT_EQ(s.status, 0) << s.err;
    auto slam = summaryCsv(out);
    ASSERT_EQ(slam.count("nominal"), 1u);
    ASSERT_EQ(slam.count("overconfident"), 1u);
    auto& n = slam["nominal"];
    EXPECT_GT(std::stod(n["anees_pose_mean"]), std::stod(n["anees_pose_lower"]));
    EXPECT_LT(std::stod(n["anees_pose_mean"]), std::stod(n["anees_pose_upper"]));
    EXPECT_GT(std::stod(n["anees_beacon_mean"]), std::stod(n["anees_beacon_lower"]));
    EXPECT_LT(std::stod(n["anees_beacon_mean"]), std::stod(n["anees_beacon_upper"]));
    auto& o = slam["overconfident"];
    EXPECT_GT(std::stod(o["anees_pose_mean"]), std::stod(o["anees_pose_upper"]));
    EXPECT_GT(std::stod(o["anees_beacon_mean"]), std::stod(o["anees_beacon_upper"]));
  }
}

// The particle filter (Monte-Carlo rings) on the noise-matched benign_loc scenario: pose and
// beacon ANEES inside their 95 % bounds with the simulator's noise (rbpf.frame_uncertainty on:
// without it the pose ANEES was 5.55 against [2.02, 4.16] and the beacons' 2.89 against
// [1.59, 2.46]), and both above the bounds with every σ / 3.
TEST(Study, TheParticleFilterIsConsistentWhereItsNoiseIsMatched) {
  ScratchDir tmp;
  const Result s = rolab("study " + kStudies + "/consistency/rbpf_mc.yaml --out " + (tmp.path() / "s").string() +
                         " --jobs 2 --no-plots --quiet");
  ASSERT_EQ(s.status, 0) << s.err;
  auto rows = summaryCsv(tmp.path() / "s");
  ASSERT_EQ(rows.count("nominal"), 1u);
  ASSERT_EQ(rows.count("overconfident"), 1u);
  auto& n = rows["nominal"];
  EXPECT_GT(std::stod(n["anees_pose_mean"]), std::stod(n["anees_pose_lower"]));
  EXPECT_LT(std::stod(n["anees_pose_mean"]), std::stod(n["anees_pose_upper"]));
  EXPECT_GT(std::stod(n["anees_beacon_mean"]), std::stod(n["anees_beacon_lower"]));
  EXPECT_LT(std::stod(n["anees_beacon_mean"]), std::stod(n["anees_beacon_upper"]));
  auto& o = rows["overconfident"];
  EXPECT_GT(std::stod(o["anees_pose_mean"]), std::stod(o["anees_pose_upper"]));
  EXPECT_GT(std::stod(o["anees_beacon_mean"]), std::stod(o["anees_beacon_upper"]));
}

// The batch smoother on the noise-matched benign_loc (scenarios/studies/smoother_consistency.yaml):
// pose ANEES inside its bounds with known and with unknown beacons, and the final map's ANEES
// (the mean of every run's metrics.json beacon_nees_mean, 20 runs × 4 beacons, the same count the
// last step's bounds are for) inside its bounds; every σ / 3 with the fits off fails both. The
// map's ANEES was 1.30 (below 1.59) with the range scale and offset states on (the study file says why).
TEST(Study, TheSmootherIsConsistentWhereItsNoiseIsMatched) {
  ScratchDir tmp;
  const fs::path out = tmp.path() / "s";
  const Result s = rolab("study " + kStudies + "/smoother_consistency.yaml --out " + out.string() +
                         " --jobs 2 --no-plots --quiet");
  ASSERT_EQ(s.status, 0) << s.err;
  auto rows = summaryCsv(out);
  ASSERT_EQ(rows.size(), 3u);
  const auto mapAnees = [&](const std::string& variation_dir) {
    double sum = 0.0;
    int n = 0;
    for (const auto& entry : fs::directory_iterator(out / "runs" / variation_dir)) {
      const rolab::eval::Json m = rolab::eval::Json::parseFile(entry.path() / "run/metrics.json");
      sum += m.find("estimators")->find("smoother")->number("beacon_nees_mean");
      ++n;
    }
    EXPECT_EQ(n, 20);
    return sum / n;
  };
  for (const std::string v : {"known-beacons", "slam"}) {
    SCOPED_TRACE(v);
    EXPECT_GT(std::stod(rows[v]["anees_pose_mean"]), std::stod(rows[v]["anees_pose_lower"]));
    EXPECT_LT(std::stod(rows[v]["anees_pose_mean"]), std::stod(rows[v]["anees_pose_upper"]));
  }
  const double map = mapAnees("v001"), lower = std::stod(rows["slam"]["anees_beacon_lower"]),
               upper = std::stod(rows["slam"]["anees_beacon_upper"]);
  EXPECT_GT(map, lower);
  EXPECT_LT(map, upper);
  EXPECT_GT(std::stod(rows["overconfident"]["anees_pose_mean"]), std::stod(rows["overconfident"]["anees_pose_upper"]));
  EXPECT_GT(mapAnees("v002"), upper);
}

TEST(Study, ConsistentFilterPassesAndOverconfidentFilterFails) {
  ScratchDir tmp;
  const fs::path out = tmp.path() / "study";
  const Result r = rolab("study " + kExample + " --out " + out.string() + " --jobs 2 --no-plots --quiet");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out, out.string() + "\n");
  auto rows = summaryCsv(out);
  ASSERT_EQ(rows.count("nominal"), 1u);
  ASSERT_EQ(rows.count("overconfident"), 1u);
  EXPECT_EQ(rows["nominal"]["finished"], "50");
  EXPECT_EQ(rows["nominal"]["failed"], "0");
  EXPECT_NEAR(std::stod(rows["nominal"]["anees_pose_lower"]), 2.360, 5e-4);
  // A consistent filter keeps the ANEES inside its 95 % bounds at ~95 % of the steps; the
  // acceptance line of the issue is 90 %.
  EXPECT_GE(std::stod(rows["nominal"]["anees_pose_inside"]), 0.90);
  // σ/3 everywhere: covariances 9× too small, ANEES ~9× too large, outside nearly always.
  EXPECT_LT(std::stod(rows["overconfident"]["anees_pose_inside"]), 0.90);
  EXPECT_GT(std::stod(rows["overconfident"]["anees_pose_mean"]), std::stod(rows["overconfident"]["anees_pose_upper"]));
  // The filter's ranges agree with its own σ only in the nominal case: NIS per range ~1 vs ~9.
  EXPECT_LT(std::stod(rows["nominal"]["nis_mean"]), 1.2);
  EXPECT_GT(std::stod(rows["overconfident"]["nis_mean"]), 2.0);

  // Any run reproduces alone with the recorded command and seed.
  const std::string entry = slurp(out / "runs/v001/r00007/entry.json");
  const auto c = entry.find("\"command\": \"rolab run ");
  ASSERT_NE(c, std::string::npos) << entry;
  const auto start = c + std::string("\"command\": \"rolab").size();
  const std::string args = entry.substr(start, entry.find('"', start) - start);
  const fs::path alone = tmp.path() / "alone";
  ASSERT_EQ(rolab(args + " --quiet --out " + alone.string()).status, 0) << args;
  EXPECT_EQ(slurp(alone / "estimates/ekf-loc.tum"), slurp(out / "runs/v001/r00007/run/estimates/ekf-loc.tum"));
  EXPECT_EQ(slurp(alone / "dataset/TD.txt"), slurp(out / "runs/v001/r00007/run/dataset/TD.txt"));
  // Common random numbers: run 7 of both variations saw the same simulated ranges.
  EXPECT_EQ(slurp(out / "runs/v000/r00007/run/dataset/TD.txt"), slurp(out / "runs/v001/r00007/run/dataset/TD.txt"));
}

TEST(Study, ShardsMergeIntoTheUnshardedSummary) {
  ScratchDir tmp;
  const fs::path study = writeStudy(tmp.path(), "shards", 7, kTwoVariations);
  const fs::path whole = tmp.path() / "whole";
  ASSERT_EQ(rolab("study " + study.string() + " --out " + whole.string() + " --jobs 2 --no-plots --quiet").status, 0);
  std::string shards;
  for (int k = 1; k <= 3; ++k) {
    const fs::path dir = tmp.path() / ("shard" + std::to_string(k));
    const Result r = rolab("study " + study.string() + " --out " + dir.string() + " --shard " + std::to_string(k) +
                           "/3 --jobs 1 --no-plots --quiet");
    ASSERT_EQ(r.status, 0) << r.err;
    shards += " " + dir.string();
  }
  // Two shards are not the whole study.
  const Result partial = rolab("merge " + (tmp.path() / "shard1").string() + " " + (tmp.path() / "shard3").string() +
                               " --out " + (tmp.path() / "partial").string() + " --no-plots");
  EXPECT_EQ(partial.status, 2);
  EXPECT_NE(partial.err.find("runs are in none of the folders"), std::string::npos) << partial.err;
  EXPECT_FALSE(fs::exists(tmp.path() / "partial"));
  const fs::path merged = tmp.path() / "merged";
  const Result m = rolab("merge" + shards + " --out " + merged.string() + " --no-plots");
  ASSERT_EQ(m.status, 0) << m.err;
  expectSameSummaries(whole, merged);
  // The merged folder has its report as a study folder has (written before the rename), holding
  // the same summary table: equal summaries give equal tables.
  ASSERT_TRUE(fs::exists(merged / "report.html"));
  ASSERT_TRUE(fs::exists(whole / "report.html"));
  const std::string whole_report = slurp(whole / "report.html"), merged_report = slurp(merged / "report.html");
  const auto table = [](const std::string& html) {
    const auto from = html.find("<table id=\"metrics\">");
    return html.substr(from, html.find("</table>", from) - from);
  };
  EXPECT_NE(whole_report.find("<table id=\"metrics\">"), std::string::npos);
  EXPECT_EQ(table(whole_report), table(merged_report));
  EXPECT_NE(merged_report.find("<h3>merged_from.txt</h3>"), std::string::npos);
  // A folder of another study is refused.
  const fs::path other = writeStudy(tmp.path(), "other", 7, "");
  ASSERT_EQ(rolab("study " + other.string() + " --out " + (tmp.path() / "o").string() + " --no-plots --quiet").status, 0);
  const Result mixed = rolab("merge" + shards + " " + (tmp.path() / "o").string() + " --out " + (tmp.path() / "mixed").string());
  EXPECT_EQ(mixed.status, 2);
  EXPECT_NE(mixed.err.find("different study"), std::string::npos) << mixed.err;
}

TEST(Study, KilledAndResumedGivesTheUninterruptedSummary) {
  ScratchDir tmp;
  const fs::path study = writeStudy(tmp.path(), "resume", 30, kTwoVariations);
  const fs::path whole = tmp.path() / "whole", killed = tmp.path() / "killed";
  ASSERT_EQ(rolab("study " + study.string() + " --out " + whole.string() + " --jobs 2 --no-plots --quiet").status, 0);

  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int null = open("/dev/null", O_WRONLY);
    dup2(null, 1);
    dup2(null, 2);
    execl(kRolab.c_str(), kRolab.c_str(), "study", study.c_str(), "--out", killed.c_str(), "--jobs", "1", "--no-plots",
          static_cast<char*>(nullptr));
    _exit(127);
  }
  // Kill it (SIGKILL: no chance to clean up) once a few runs have landed; polling, not timing.
  const auto landed = [&] {
    long n = 0;
    std::error_code ec;
    if (fs::is_directory(killed / "runs/v000", ec))
      for (const auto& e : fs::directory_iterator(killed / "runs/v000", ec))
        n += fs::exists(e.path() / "entry.json") ? 1 : 0;
    return n;
  };
  int status = 0;
  bool exited = false;
  while (landed() < 5) {
    if (waitpid(pid, &status, WNOHANG) == pid) {
      exited = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ASSERT_FALSE(exited) << "the study ended before it could be killed";
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  EXPECT_FALSE(fs::exists(killed / "summary.json"));
  EXPECT_LT(landed(), 30);

  const Result resumed = rolab("study " + study.string() + " --out " + killed.string() + " --jobs 2 --no-plots");
  ASSERT_EQ(resumed.status, 0) << resumed.err;
  EXPECT_EQ(resumed.err.find(", 60 to do"), std::string::npos) << resumed.err;  // finished runs were skipped
  expectSameSummaries(whole, killed);
  // Nothing left to do: a third start only rewrites the same summary.
  const Result again = rolab("study " + study.string() + " --out " + killed.string() + " --no-plots");
  ASSERT_EQ(again.status, 0);
  EXPECT_NE(again.err.find(", 0 to do"), std::string::npos) << again.err;
  expectSameSummaries(whole, killed);
}

TEST(Study, FailingAndHangingRunsAreRecordedAndTheStudyGoesOn) {
  ScratchDir tmp;
  // "hangs" asks for 1e6 steps: far past the 1 s time limit, and within limits.max_steps.
  const fs::path study = writeStudy(tmp.path(), "failing", 3,
                                    "time_limit_s: 1\n"
                                    "variations:\n"
                                    "  - {name: ok, set: []}\n"
                                    "  - {name: throws, set: [beacons_known=false]}\n"
                                    "  - {name: hangs, set: [duration_s=1e5]}\n");
  const fs::path out = tmp.path() / "study";
  const Result r = rolab("study " + study.string() + " --out " + out.string() + " --jobs 2 --no-plots");
  ASSERT_EQ(r.status, 0) << r.err;
  auto rows = summaryCsv(out);
  EXPECT_EQ(rows["ok"]["finished"], "3");
  EXPECT_EQ(rows["throws"]["failed"], "3");
  EXPECT_EQ(rows["hangs"]["failed"], "3");
  const std::string summary = slurp(out / "summary.json");
  EXPECT_NE(summary.find("needs known beacon positions"), std::string::npos);  // ekf-loc's own message
  EXPECT_NE(summary.find("time limit of 1 s exceeded"), std::string::npos);
  EXPECT_NE(r.err.find("run 0 failed"), std::string::npos) << r.err;
  // The study's report lists every failed run with its reason in the diagnostics box.
  const std::string report = slurp(out / "report.html");
  const auto box = report.find("<div id=\"diagnostics\" class=\"diagnostics\"><strong>6 diagnostics</strong>");
  ASSERT_NE(box, std::string::npos) << report.substr(0, 4000);
  const std::string diags = report.substr(box, report.find("</div>", box) - box);
  EXPECT_NE(diags.find("throws / ekf-loc: run 0 (seed "), std::string::npos) << diags;
  EXPECT_NE(diags.find("needs known beacon positions"), std::string::npos) << diags;
  EXPECT_NE(diags.find("time limit of 1 s exceeded"), std::string::npos) << diags;
  EXPECT_EQ(report.find("://"), std::string::npos);  // nothing to fetch
}

// A study in which no run finished has no result: it exited 0 as if it had one.
TEST(Study, AStudyWithNoFinishedRunFails) {
  ScratchDir tmp;
  const fs::path study = writeStudy(tmp.path(), "allfail", 2,
                                    "time_limit_s: 1\n"
                                    "variations:\n"
                                    "  - {name: throws, set: [beacons_known=false]}\n"
                                    "  - {name: hangs, set: [duration_s=1e5]}\n");
  const fs::path out = tmp.path() / "study";
  const Result r = rolab("study " + study.string() + " --out " + out.string() + " --jobs 2 --no-plots");
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(r.err.find("none of the 4 runs finished"), std::string::npos) << r.err;
  auto rows = summaryCsv(out);  // the summary still says what happened
  EXPECT_EQ(rows["throws"]["failed"], "2");
  EXPECT_EQ(rows["hangs"]["failed"], "2");
}

TEST(Study, BadArgumentsAndForeignFoldersAreRefused) {
  ScratchDir tmp;
  const fs::path study = writeStudy(tmp.path(), "args", 2, "");
  EXPECT_EQ(rolab("study " + study.string()).status, 2);  // --out missing
  EXPECT_EQ(rolab("study " + study.string() + " --out " + (tmp.path() / "a").string() + " --shard 4/3").status, 2);
  EXPECT_EQ(rolab("study " + study.string() + " --out " + (tmp.path() / "a").string() + " --jobs 0").status, 2);
  fs::create_directories(tmp.path() / "full");
  std::ofstream(tmp.path() / "full/notes.txt") << "mine";
  const Result r = rolab("study " + study.string() + " --out " + (tmp.path() / "full").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("not empty"), std::string::npos) << r.err;
  // A folder started with another study is not resumed with this one.
  ASSERT_EQ(rolab("study " + study.string() + " --out " + (tmp.path() / "b").string() + " --no-plots --quiet").status, 0);
  const fs::path other = writeStudy(tmp.path(), "args", 3, "");
  const Result d = rolab("study " + other.string() + " --out " + (tmp.path() / "b").string() + " --no-plots");
  EXPECT_EQ(d.status, 2);
  EXPECT_NE(d.err.find("different study"), std::string::npos) << d.err;
}

}  // namespace
