// `rolab calibrate` through the real binary: on a dataset `rolab run` writes with a known range
// scale, offset and heading drift, the profile recovers each within 3 of its own reported σ; the
// profile is what `rolab replay` then reads; bad input and an existing --out are refused.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <regex>
#include <string>

#include "tests/support/cli.h"

namespace fs = std::filesystem;

namespace {

const std::string kRolab = std::string(ROLAB_BINARY_DIR) + "/bin/rolab";
const std::string kScenario = std::string(ROLAB_SOURCE_DIR) + "/tests/tools/inspect.yaml";

using rolab::test::ScratchDir;
using Result = rolab::test::CommandResult;

Result rolab(const std::string& args) { return rolab::test::runCommand(kRolab + " " + args); }

/// The value and the "±S (1 sigma)" of `key:` in the profile text (σ NaN when absent).
std::pair<double, double> valueAndSigma(const std::string& text, const std::string& key) {
  std::smatch m;
  const std::regex line("\\b" + key + ": ([-+0-9.eE]+)[^\\n]*?(?:±([-+0-9.eE]+) \\(1 sigma\\)[^\\n]*)?\\n");
  if (!std::regex_search(text, m, line)) return {std::nan(""), std::nan("")};
  return {std::stod(m[1]), m[2].matched ? std::stod(m[2]) : std::nan("")};
}

TEST(Calibrate, RecoversRangeScaleOffsetAndDriftWithinThreeOfItsSigma) {
  // The sensor reads z = 1.07·h + 0.2: the correction h = s·z + o has s = 1/1.07, o = −0.2/1.07.
  // The odometry reports 5 mrad/s more turn than the robot made: the drift state is +0.005.
  ScratchDir tmp;
  const fs::path run = tmp.path() / "run";
  const Result r = rolab("run " + kScenario + " --quiet --no-video --no-plots --out " + run.string() +
                         " --set sensors.uwb.scale=1.07 --set sensors.uwb.offset_m=0.2 --set odometry.heading_drift_radps=0.005");
  ASSERT_EQ(r.status, 0) << r.err;
  const fs::path dataset = run / "dataset";
  const Result c = rolab("calibrate " + dataset.string() + " --beacons-known");
  ASSERT_EQ(c.status, 0) << c.err;
  const auto [scale, s_sigma] = valueAndSigma(c.out, "scale");
  const auto [offset, o_sigma] = valueAndSigma(c.out, "offset");
  ASSERT_TRUE(std::isfinite(s_sigma) && std::isfinite(o_sigma)) << c.out;
  EXPECT_NEAR(scale, 1.0 / 1.07, 3.0 * s_sigma) << c.out;
  EXPECT_NEAR(offset, -0.2 / 1.07, 3.0 * o_sigma) << c.out;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(c.out, m, std::regex(R"(heading-rate drift: ([-+0-9.eE]+) rad/s, ±([-+0-9.eE]+) \(1 sigma\))")))
      << c.out;
  EXPECT_NEAR(std::stod(m[1]), 0.005, 3.0 * std::stod(m[2])) << c.out;
  // Beyond 3σ it is a correction of every turn (motion.heading_drift_radps), not a state.
  const auto [drift, d_sigma] = valueAndSigma(c.out, "heading_drift_radps");
  EXPECT_NEAR(drift, 0.005, 3.0 * d_sigma) << c.out;
  EXPECT_NE(c.out.find("estimate_heading_drift: false  # the smoother's heading-rate drift"), std::string::npos) << c.out;
  // The range σ is the simulator's 0.1 m, within what 3000-odd residuals allow (and the model's
  // small position errors): 10 %.
  EXPECT_NEAR(valueAndSigma(c.out, "sigma_m").first, 0.1, 0.01) << c.out;

  // Saved as the dataset's rolab.yaml, rolab replay reads it and says so.
  const Result w = rolab("calibrate " + dataset.string() + " --beacons-known --out " + (dataset / "rolab.yaml").string());
  ASSERT_EQ(w.status, 0) << w.err;
  EXPECT_EQ(rolab::test::readBytes(dataset / "rolab.yaml"), c.out);
  const Result again = rolab("calibrate " + dataset.string() + " --out " + (dataset / "rolab.yaml").string());
  EXPECT_EQ(again.status, 2);
  EXPECT_NE(again.err.find("exists; give --force"), std::string::npos) << again.err;
  const fs::path replay = tmp.path() / "replay";
  const Result p = rolab("replay " + dataset.string() + " --estimator ekf-loc --beacons-known --quiet --no-plots --out " +
                         replay.string());
  ASSERT_EQ(p.status, 0) << p.err;
  EXPECT_NE(rolab::test::readBytes(replay / "replay.json").find("rolab.yaml"), std::string::npos);
}

TEST(Calibrate, ADatasetWithNoRangeBiasGetsAProfileWithoutOne) {
  // Unbiased ranges and no drift: the smoother's BIC tests drop the range calibration and the
  // drift, and the profile says so instead of writing states that do not exist (it once failed its
  // own validation with "range.scale: expected a number, got nothing"). It is a valid profile.
  ScratchDir tmp;
  const fs::path run = tmp.path() / "run";
  const Result r = rolab("run " + kScenario + " --quiet --no-video --no-plots --out " + run.string());
  ASSERT_EQ(r.status, 0) << r.err;
  const fs::path dataset = run / "dataset";
  const Result c = rolab("calibrate " + dataset.string() + " --out " + (dataset / "rolab.yaml").string());
  ASSERT_EQ(c.status, 0) << c.err;
  const std::string profile = rolab::test::readBytes(dataset / "rolab.yaml");
  EXPECT_NE(profile.find("the smoother dropped its range calibration states"), std::string::npos) << profile;
  EXPECT_TRUE(std::isnan(valueAndSigma(profile, "scale").first)) << profile;
  EXPECT_NE(profile.find("estimate_heading_drift: false  # the smoother dropped"), std::string::npos) << profile;
  // Its decisions go to the smoothers' keys too, so that they do not test again what it decided,
  // and its noise is where the filters' online fits start, not a frozen value.
  EXPECT_NE(profile.find("smoother:\n  lateral_slip_per_m: 0  #"), std::string::npos) << profile;
  EXPECT_EQ(profile.find("estimate_range_scale"), std::string::npos) << profile;
  EXPECT_NE(profile.find("  adapt_sigma: auto  #"), std::string::npos) << profile;
  EXPECT_NE(profile.find("  adapt: auto  #"), std::string::npos) << profile;
  const Result p = rolab("replay " + dataset.string() + " --estimator ekf-loc --beacons-known --quiet --no-plots --out " +
                         (tmp.path() / "replay").string());
  EXPECT_EQ(p.status, 0) << p.err;
}

TEST(Calibrate, TheShippedProfilesAreWhatCalibrateWritesNow) {
  // tests/data/*/rolab.yaml are `rolab calibrate`'s output, not hand-made: a change to the fit or
  // to the profile's layout must come with the profiles written again (README "Shipped profiles").
  const std::string src = ROLAB_SOURCE_DIR;
  for (const char* name : {"plaza1", "labyrinth-uwb"}) {
    const std::string rel = std::string("tests/data/") + name;
    const Result c = rolab::test::runCommand("cd " + src + " && " + kRolab + " calibrate " + rel);
    ASSERT_EQ(c.status, 0) << c.err;
    EXPECT_EQ(c.out, rolab::test::readBytes(fs::path(src) / rel / "rolab.yaml"))
        << "write it again: build/bin/rolab calibrate " << rel << " --out " << rel << "/rolab.yaml --force";
    if (std::string(name) == "plaza1") {
      // Plaza1's range scale within 0.01 of the data README's fit against the truth, 0.934.
      EXPECT_NEAR(valueAndSigma(c.out, "scale").first, 0.934, 0.01) << c.out;
    }
  }
}

TEST(Calibrate, BadInputIsRefusedAndNothingIsWritten) {
  ScratchDir tmp;
  const Result missing = rolab("calibrate " + (tmp.path() / "nothing").string() + " --out " + (tmp.path() / "p.yaml").string());
  EXPECT_EQ(missing.status, 2);
  EXPECT_FALSE(fs::exists(tmp.path() / "p.yaml"));
  const Result bad_key = rolab("calibrate " + std::string(ROLAB_SOURCE_DIR) + "/tests/data/plaza1 --set smoother.robust_los=none");
  EXPECT_EQ(bad_key.status, 2);
  EXPECT_NE(bad_key.err.find("robust_loss"), std::string::npos) << bad_key.err;  // the suggestion
  const Result help = rolab("help calibrate");
  EXPECT_EQ(help.status, 0);
  EXPECT_NE(help.out.find("usage: rolab calibrate"), std::string::npos);
}

/// ATE of `rolab replay DATASET --estimator ekf-loc --beacons-known` and its stderr.
std::pair<double, std::string> replayAte(const fs::path& dataset, const fs::path& out) {
  const Result r = rolab("replay " + dataset.string() + " --estimator ekf-loc --beacons-known --no-plots --json --out " + out.string());
  EXPECT_EQ(r.status, 0) << r.err;
  std::smatch m;
  if (!std::regex_search(r.out, m, std::regex(R"("ate_rmse_m": ([-+0-9.eE]+))"))) return {std::nan(""), r.err};
  return {std::stod(m[1]), r.err};
}

TEST(ReplayStart, ATruthHeadingOffByPiIsSaidAndTheStartIsTheDirectionOfTravel) {
  // The truth's heading column turned by π (a reversed convention): the replay says so, starts from
  // the direction of travel and ends as on the clean dataset (within 20 %, the issue's bound); the
  // clean dataset gets no such note.
  ScratchDir tmp;
  const fs::path run = tmp.path() / "run";
  ASSERT_EQ(rolab("run " + kScenario + " --quiet --no-video --no-plots --out " + run.string()).status, 0);
  const auto [clean, clean_err] = replayAte(run / "dataset", tmp.path() / "clean");
  EXPECT_EQ(clean_err.find("direction of travel by"), std::string::npos) << clean_err;
  const fs::path gt = run / "dataset" / "GT.txt";
  std::istringstream in(rolab::test::readBytes(gt));
  std::string flipped;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') {
      flipped += line + "\n";
      continue;
    }
    std::istringstream f(line);
    double t, x, y, th;
    f >> t >> x >> y >> th;
    char row[160];
    std::snprintf(row, sizeof row, "%.9f %.9g %.9g %.9g\n", t, x, y, th + M_PI);
    flipped += row;
  }
  std::ofstream(gt, std::ios::binary) << flipped;
  const auto [ate, err] = replayAte(run / "dataset", tmp.path() / "flipped");
  EXPECT_NE(err.find("differs from its own direction of travel by"), std::string::npos) << err;
  EXPECT_LT(ate, 1.2 * clean) << err;
  EXPECT_NE(rolab::test::readBytes(tmp.path() / "flipped" / "truth.tum").find("off it by a constant"), std::string::npos);
}

}  // namespace
