// End-to-end tests of the rolab command line: they run the real binary as a user would.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>
#include "eval/json.h"
#include "tests/support/cli.h"

namespace fs = std::filesystem;

namespace {

const std::string kRolab = std::string(ROLAB_BINARY_DIR) + "/bin/rolab";
const std::string kShort = std::string(ROLAB_SOURCE_DIR) + "/tests/tools/short.yaml";
const std::string kPlaza = std::string(ROLAB_SOURCE_DIR) + "/tests/data/plaza1";

using rolab::test::ScratchDir;
using Result = rolab::test::CommandResult;

Result runCmd(const std::string& args) { return rolab::test::runCommand(kRolab + " " + args); }

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Reads a number that follows "key": in a JSON text (enough for our flat metrics).
double jsonNumber(const std::string& json, const std::string& key) {
  const auto k = json.find("\"" + key + "\"");
  if (k == std::string::npos) return std::nan("");
  return std::strtod(json.c_str() + json.find(':', k) + 1, nullptr);
}

TEST(Cli, RunWritesTheRunFolderLayout) {
  ScratchDir tmp;
  const fs::path out = tmp.path() / "run";
  const Result r = runCmd("run " + kShort + " --quiet --out " + out.string());
  ASSERT_EQ(r.status, 0);
  EXPECT_EQ(r.out, out.string() + "\n");  // stdout is the run folder
  for (const char* f : {"scenario.yaml", "dataset/GT.txt", "dataset/DR.txt", "dataset/TD.txt", "dataset/TL.txt",
                        "truth.tum", "estimates/ekf-loc.tum", "estimates/ekf-loc_beacons.csv", "metrics.json",
                        "video.mp4", "frames/frame_00000.png"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  EXPECT_FALSE(fs::exists(out.string() + ".partial"));
  const std::string metrics = slurp(out / "metrics.json");
  // 120 frames of a well-conditioned localisation problem: the error is a few σ of 0.1 m at most;
  // the bound of 0.5 m only catches a broken filter or a frame mix-up.
  EXPECT_LT(jsonNumber(metrics, "ate_rmse_m"), 0.5);
  EXPECT_GE(jsonNumber(metrics, "xte_mean_m"), 0.0);
  EXPECT_EQ(jsonNumber(metrics, "steps"), 120.0);
  // 120 steps, one frame every 4 -> 30 video frames.
  const auto video = metrics.find("\"video\"");
  ASSERT_NE(video, std::string::npos);
  EXPECT_EQ(jsonNumber(metrics.substr(video), "frames"), 30.0);
  if (std::system("command -v ffprobe >/dev/null 2>&1") == 0) {
    FILE* p = popen(("ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=codec_name,nb_read_frames "
                     "-of csv=p=0 " + (out / "video.mp4").string()).c_str(), "r");
    char buf[256];
    std::string probe(buf, fread(buf, 1, sizeof buf, p));
    pclose(p);
    EXPECT_EQ(probe, "h264,30\n");
  }
  EXPECT_TRUE(fs::exists(out / "frames/frame_00029.png"));
  EXPECT_FALSE(fs::exists(out / "frames/frame_00030.png"));
}

TEST(Cli, SameSeedIsByteIdenticalDifferentSeedDiffers) {
  ScratchDir tmp;
  const fs::path a = tmp.path() / "a", b = tmp.path() / "b", c = tmp.path() / "c";
  ASSERT_EQ(runCmd("run " + kShort + " --quiet --no-video --no-plots --out " + a.string()).status, 0);
  ASSERT_EQ(runCmd("run " + kShort + " --quiet --no-video --no-plots --out " + b.string()).status, 0);
  ASSERT_EQ(runCmd("run " + kShort + " --quiet --no-video --no-plots --seed 4 --out " + c.string()).status, 0);
  for (const char* f : {"dataset/GT.txt", "dataset/DR.txt", "dataset/TD.txt", "dataset/TL.txt", "truth.tum",
                        "estimates/ekf-loc.tum", "scenario.yaml"})
    EXPECT_EQ(slurp(a / f), slurp(b / f)) << f;
  EXPECT_NE(slurp(a / "dataset/TD.txt"), slurp(c / "dataset/TD.txt"));
  EXPECT_NE(slurp(a / "estimates/ekf-loc.tum"), slurp(c / "estimates/ekf-loc.tum"));
}

TEST(Cli, ARevisedTrajectoryKeepsItsOnlineFiguresBesideIt) {
  // The same filter twice, once as it is by default (smoothing its trajectory at the end,
  // smooth_trajectory) and once with the smoothing off: the smoothed one's `online` block is the
  // plain one's figures (the same filter, step for step), its own figures differ, and the plain
  // one, which revises nothing, has no `online` block.
  ScratchDir tmp;
  const fs::path out = tmp.path() / "r";
  const std::string loc = "name: ekf-loc, beacons_known: true, range: {sigma_m: 0.1}";
  ASSERT_EQ(runCmd("run " + kShort + " --quiet --no-video --no-plots --out " + out.string() + " --set 'estimators=[{" + loc +
                   ", smooth_trajectory: false}, {" + loc + ", label: smoothed}]'")
                .status,
            0);
  const rolab::eval::Json m = rolab::eval::Json::parseFile(out / "metrics.json");
  const rolab::eval::Json& plain = *m.find("estimators")->find("ekf-loc");
  const rolab::eval::Json& smoothed = *m.find("estimators")->find("smoothed");
  EXPECT_EQ(plain.find("online"), nullptr);
  const rolab::eval::Json* online = smoothed.find("online");
  ASSERT_NE(online, nullptr);
  for (const char* k : {"ate_rmse_m", "ate_rmse_aligned_m", "final_error_m"}) EXPECT_EQ(online->number(k), plain.number(k)) << k;
  EXPECT_NE(smoothed.number("ate_rmse_m"), plain.number("ate_rmse_m"));
  // The results table (printed, and in report.html) shows the online ATE beside the revised one:
  // the plain filter's figure in the smoothed row, "-" in the plain row.
  const std::string report = slurp(out / "report.html");
  const std::string open = "<pre id=\"results\">";
  const auto pre = report.find(open);
  ASSERT_NE(pre, std::string::npos);
  const auto from = pre + open.size();
  std::istringstream table(report.substr(from, report.find("</pre>", from) - from));
  std::string line;
  std::vector<std::vector<std::string>> rows;
  while (std::getline(table, line)) {
    std::istringstream words(line);
    std::vector<std::string> w;
    for (std::string x; words >> x;) w.push_back(x);
    rows.push_back(w);
  }
  ASSERT_GE(rows.size(), 3u);
  ASSERT_GE(rows[0].size(), 6u);
  EXPECT_EQ(rows[0][3] + " " + rows[0][4] + " " + rows[0][5], "online ATE [m]");  // after "estimator ATE [m]"
  char plain_ate[32];
  std::snprintf(plain_ate, sizeof plain_ate, "%.3f", plain.number("ate_rmse_m"));
  ASSERT_GE(rows[1].size(), 3u);
  ASSERT_GE(rows[2].size(), 3u);
  EXPECT_EQ(rows[1][0], "ekf-loc");
  EXPECT_EQ(rows[1][2], "-");
  EXPECT_EQ(rows[2][0], "smoothed");
  EXPECT_EQ(rows[2][2], plain_ate);
}

TEST(Cli, BadScenarioExitsNonZeroAndWritesNothing) {
  ScratchDir tmp;
  const fs::path bad = tmp.path() / "bad.yaml";
  std::string text = slurp(kShort);
  text.replace(text.find("sigma_m: 0.1, max_range_m"), 12, "sigma_m: -1.0");
  std::ofstream(bad) << text;
  const fs::path out = tmp.path() / "run";
  FILE* p = popen((kRolab + " run " + bad.string() + " --out " + out.string() + " 2>&1").c_str(), "r");
  char buf[4096];
  std::string err(buf, fread(buf, 1, sizeof buf, p));
  const int st = pclose(p);
  EXPECT_EQ(WEXITSTATUS(st), 2);
  EXPECT_NE(err.find(bad.string() + ":"), std::string::npos) << err;  // file:line:col
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out.string() + ".partial"));
}

TEST(Cli, UnknownOptionIsRejectedWithASuggestion) {
  FILE* p = popen((kRolab + " run " + kShort + " --no-vide 2>&1").c_str(), "r");
  char buf[4096];
  std::string err(buf, fread(buf, 1, sizeof buf, p));
  EXPECT_EQ(WEXITSTATUS(pclose(p)), 2);
  EXPECT_NE(err.find("did you mean '--no-video'"), std::string::npos) << err;
}

TEST(Cli, ReplayPlaza1WithKnownBeaconsBeatsThePrototype) {
  ScratchDir tmp;
  const fs::path out = tmp.path() / "plaza";
  // The data README's range calibration and hand-set noise, used exactly as configured (no bias
  // states, no noise adaptation).
  const Result r = runCmd("replay " + kPlaza + " --estimator ekf-loc --beacons-known --quiet --no-plots --set range.scale=0.934 "
                          "--set range.offset=0.02 --set range.sigma_m=0.6 --set motion.alpha_dd=0.15 --set motion.alpha_tt=0.0001 "
                          "--set motion.alpha_td=0.0001 --set range.adapt_sigma=false --set motion.adapt=false "
                          "--set slam.estimate_range_scale=false --set slam.estimate_range_offset=false "
                          "--set slam.estimate_heading_drift=false --out " + out.string());
  ASSERT_EQ(r.status, 0);
  const std::string metrics = slurp(out / "metrics.json");
  // The issue's bar: a quick gated-EKF prototype reached 0.30 m ATE on these corrected ranges.
  EXPECT_LT(jsonNumber(metrics, "ate_rmse_m"), 0.30);
  EXPECT_GT(jsonNumber(metrics, "reordered_ranges"), 0.0);  // TD.txt is not in time order
}

// With no flag at all the defaults must find Plaza1's 7 % range scale and 0.5 m range σ from the
// data (bias states, noise adaptation): before them the same command ended 7.6 m off, worse than
// dead reckoning (1.97 m, data README). The bar is a fifth of dead reckoning's error.
TEST(Cli, ReplayPlaza1WithNoFlagsFindsItsOwnNoise) {
  ScratchDir tmp;
  const fs::path out = tmp.path() / "plaza";
  const Result r = runCmd("replay " + kPlaza + " --estimator ekf-loc --beacons-known --quiet --no-plots --out " + out.string());
  ASSERT_EQ(r.status, 0);
  const std::string metrics = slurp(out / "metrics.json");
  EXPECT_LT(jsonNumber(metrics, "ate_rmse_m"), 1.97 / 5);
}

TEST(Cli, ReplayWithoutBeaconsKnownTellsWhy) {
  ScratchDir tmp;
  FILE* p = popen((kRolab + " replay " + kPlaza + " --estimator ekf-loc --quiet --out " + (tmp.path() / "x").string() + " 2>&1").c_str(), "r");
  char buf[4096];
  std::string err(buf, fread(buf, 1, sizeof buf, p));
  EXPECT_NE(WEXITSTATUS(pclose(p)), 0);
  EXPECT_NE(err.find("known beacon"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(tmp.path() / "x"));
}

// ------------------------------------------------------------------ one command-line layer ----
// Every command parses its options with tools/cli.h: the same mistake, the same message.

struct UsageCase {
  std::string args, message;
};

void expectUsageErrors(const std::vector<UsageCase>& cases) {
  for (const UsageCase& c : cases) {
    const Result r = runCmd(c.args);
    EXPECT_EQ(r.status, 2) << c.args;
    EXPECT_EQ(r.err, c.message + "\n") << c.args;
    EXPECT_EQ(r.out, "") << c.args;
  }
}

TEST(CliLayer, ABadNumberNamesTheOptionInEveryCommand) {
  ScratchDir tmp;
  const std::string out = (tmp.path() / "x").string();
  expectUsageErrors({
      {"run " + kShort + " --seed=abc", "rolab run: --seed expects a whole number >= 0, got 'abc'"},
      {"replay " + kPlaza + " --estimator=ekf-loc --seed=-3", "rolab replay: --seed expects a whole number >= 0, got '-3'"},
      {"table " + kShort + " --seeds abc", "rolab table: --seeds expects a whole number >= 1, got 'abc'"},
      {"table " + kShort + " --seeds=0", "rolab table: --seeds expects a whole number >= 1, got '0'"},
      {"table " + kShort + " --first-seed=x", "rolab table: --first-seed expects a whole number >= 0, got 'x'"},
      // Seeds S..S+N-1 must not wrap past the largest seed to 0.
      {"table " + kShort + " --first-seed 18446744073709551615 --seeds 2",
       "rolab table: --seeds 2 from --first-seed 18446744073709551615 would go past the largest seed "
       "18446744073709551615; with --seeds 2 the first seed can be at most 18446744073709551614"},
      {"table " + kShort + " --set seed=18446744073709551606 --seeds 20",
       "rolab table: --seeds 20 from the scenario's seed 18446744073709551606 would go past the largest seed "
       "18446744073709551615; with --seeds 20 the first seed can be at most 18446744073709551596"},
      {"study s.yaml --out=" + out + " --jobs=many", "rolab study: --jobs expects a whole number from 1 to 4096, got 'many'"},
      {"live --device=linktrack:/dev/null --duration=-1",
       "rolab live: --duration expects a positive number of seconds, got '-1'"},
      {"live --device linktrack:/dev/null --seed 1.5", "rolab live: --seed expects a whole number >= 0, got '1.5'"},
      {"render " + out + " --every=0", "rolab render: --every expects a whole number >= 1, got '0'"},
      {"render " + out + " --fps=fast", "rolab render: --fps expects a positive number, got 'fast'"},
  });
}

TEST(CliLayer, ATypoGetsDidYouMeanAndAnythingElseTheHelpHint) {
  expectUsageErrors({
      {"run " + kShort + " --no-vidoe", "rolab run: unknown option '--no-vidoe'; did you mean '--no-video'?"},
      {"replay " + kPlaza + " --estimater ekf-loc", "rolab replay: unknown option '--estimater'; did you mean '--estimator'?"},
      {"table " + kShort + " --seed=3", "rolab table: unknown option '--seed'; did you mean '--seeds'?"},
      {"study s.yaml --job 2", "rolab study: unknown option '--job'; did you mean '--jobs'?"},
      {"merge a --ot b", "rolab merge: unknown option '--ot'; did you mean '--out'?"},
      {"live --devcie x", "rolab live: unknown option '--devcie'; did you mean '--device'?"},
      {"render r --fsp 3", "rolab render: unknown option '--fsp'; did you mean '--fps'?"},
      {"run " + kShort + " --frobnicate", "rolab run: unknown option '--frobnicate' (see rolab run --help)"},
      {"table " + kShort + " --frobnicate=1", "rolab table: unknown option '--frobnicate' (see rolab table --help)"},
      {"render r --frobnicate", "rolab render: unknown option '--frobnicate' (see rolab render --help)"},
  });
}

// evo (and the TUM tools) reject repeated stamps: the Labyrinth replay's start pose and first frame
// share one, and its truth has positions only; both TUM files have strictly increasing stamps and
// the truth's heading is the direction of travel, said in its header.
TEST(Cli, TumFilesHaveStrictlyIncreasingStampsAndSayWhereTheirHeadingIsFrom) {
  ScratchDir tmp;
  const fs::path out = tmp.path() / "lab";
  const Result r = runCmd("replay " + std::string(ROLAB_SOURCE_DIR) + "/tests/data/labyrinth-uwb --estimator ekf-loc "
                          "--beacons-known --set range.sigma_m=0.15 --no-plots --quiet --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.err;
  for (const fs::path& f : {out / "truth.tum", out / "estimates" / "ekf-loc.tum"}) {
    std::istringstream in(slurp(f));
    std::string line;
    double previous = -1e300;
    std::size_t rows = 0;
    bool turns = false;
    while (std::getline(in, line)) {
      if (line.starts_with("#")) continue;
      std::istringstream fields(line);
      double t, x, y, z, qx, qy, qz, qw;
      ASSERT_TRUE(fields >> t >> x >> y >> z >> qx >> qy >> qz >> qw) << line;
      EXPECT_GT(t, previous) << f << ": " << line;
      previous = t;
      turns = turns || std::abs(qz) > 0.1;
      ++rows;
    }
    EXPECT_GT(rows, 200u) << f;
    EXPECT_TRUE(turns) << f << ": the heading never leaves identity";
  }
  EXPECT_NE(slurp(out / "truth.tum").find("# heading: the direction of travel (the ground truth has positions only)"),
            std::string::npos);
}

TEST(CliLayer, VersionAndHelpOfACommand) {
  const Result v = runCmd("--version");
  ASSERT_EQ(v.status, 0);
  EXPECT_TRUE(std::regex_match(v.out, std::regex(R"(rolab \d+\.\d+\.\d+ \(git ([0-9a-f]{12}(-modified)?|unknown), \w+ build\)\n)")))
      << v.out;
  for (const char* cmd : {"run", "replay", "study", "merge", "live", "table", "render", "inspect", "calibrate", "keys"}) {
    const Result help = runCmd(std::string("help ") + cmd), own = runCmd(std::string(cmd) + " --help");
    EXPECT_EQ(help.status, 0) << cmd;
    EXPECT_EQ(help.out, own.out) << cmd;  // rolab help CMD is rolab CMD --help
    EXPECT_NE(help.out.find(std::string("usage: rolab ") + cmd), std::string::npos) << cmd;
  }
}

TEST(CliLayer, AMistypedCommandGetsDidYouMean) {
  const Result r = runCmd("rnu " + kShort);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err.rfind("rolab: unknown command 'rnu'; did you mean 'run'?\n\nrolab - range-only", 0), 0u) << r.err;
}

TEST(CliLayer, ValuesFlagsAndRepeatsFollowOneRule) {
  expectUsageErrors({
      {"run " + kShort + " --quiet=yes", "rolab run: --quiet takes no value"},
      {"table " + kShort + " --out", "rolab table: --out needs a value"},
      {"live --device a --device b", "rolab live: --device given more than once"},
      {"render r --out a --out=b", "rolab render: --out given more than once"},
      {"merge /rolab-no-such-study --out=/rolab-no-such-merge",
       "rolab merge: /rolab-no-such-study is not a study folder (no study.json)"},
  });
}

TEST(CliLayer, KeyEqualsValueMeansTheSameAsKeySpaceValue) {
  ScratchDir tmp;
  const fs::path a = tmp.path() / "a", b = tmp.path() / "b", t = tmp.path() / "t";
  ASSERT_EQ(runCmd("run " + kShort + " --quiet --no-video --no-plots --seed 4 --set range.sigma_m=0.2 --out " + a.string()).status, 0);
  ASSERT_EQ(runCmd("run " + kShort + " --quiet --no-video --no-plots --seed=4 --set=range.sigma_m=0.2 --out=" + b.string()).status, 0);
  for (const char* f : {"dataset/TD.txt", "estimates/ekf-loc.tum", "scenario.yaml"}) EXPECT_EQ(slurp(a / f), slurp(b / f)) << f;
  const Result r = runCmd("table " + kShort + " --quiet --seeds=1 --first-seed=3 --out=" + t.string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(t / "seed-3" / "metrics.json"));
  EXPECT_NE(r.out.find("1 seed (3..3)"), std::string::npos) << r.out;
}

}  // namespace
