// The bad-input sweep, as a table per category, through the real binary: each row is an input a
// user could hand rolab, the exit status it must get, what stderr must say, and what metrics.json
// must hold (null where a number cannot be computed, the diagnostics that say why). Every row was
// a silent wrong result or a misleading message before.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "eval/json.h"
#include "tests/support/cli.h"

namespace fs = std::filesystem;

namespace {

const std::string kRolab = std::string(ROLAB_BINARY_DIR) + "/bin/rolab";
const fs::path kPlaza = fs::path(ROLAB_SOURCE_DIR) / "tests/data/plaza1";

using rolab::eval::Json;
using rolab::test::ScratchDir;

std::string slurp(const fs::path& p) { return rolab::test::readBytes(p); }

/// Rewrites every row of a whitespace-separated file with `edit` (comments kept).
void rewriteRows(const fs::path& file, const std::function<std::string(std::vector<std::string>&, std::size_t)>& edit) {
  std::istringstream in(slurp(file));
  std::string line, out;
  std::size_t row = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') {
      out += line + "\n";
      continue;
    }
    std::istringstream f(line);
    std::vector<std::string> fields;
    for (std::string x; f >> x;) fields.push_back(x);
    out += edit(fields, row++) + "\n";
  }
  std::ofstream(file, std::ios::binary) << out;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : " ") + x;
  return s;
}

/// What a row expects of metrics.json: a key of the estimator's entry that is null, and text
/// that one of the top-level diagnostics holds.
struct MetricsExpect {
  std::vector<std::string> null_keys;
  std::vector<std::string> diagnostics;
};

struct DatasetCase {
  std::string name;
  std::function<void(const fs::path&)> spoil;  ///< edits a copy of Plaza1
  std::string args;                            ///< after "replay DIR"
  int status;
  std::string stderr_has;
  MetricsExpect metrics;
};

void PrintTo(const DatasetCase& c, std::ostream* os) { *os << c.name; }

class BadDataset : public ::testing::TestWithParam<DatasetCase> {};

TEST_P(BadDataset, IsSaidNotSilentlyWrong) {
  const DatasetCase& c = GetParam();
  ScratchDir tmp;
  const fs::path data = tmp.path() / "data";
  fs::copy(kPlaza, data, fs::copy_options::recursive);
  c.spoil(data);
  const fs::path out = tmp.path() / "out";
  const auto r = rolab::test::runCommand(kRolab + " replay " + data.string() + " " + c.args + " --no-plots --quiet --out " +
                                         out.string());
  ASSERT_EQ(r.status, c.status) << r.err;
  EXPECT_NE(r.err.find(c.stderr_has), std::string::npos) << r.err;
  if (c.status != 0) {
    EXPECT_FALSE(fs::exists(out));
    return;
  }
  const Json m = Json::parseFile(out / "metrics.json");
  const Json* est = m.find("estimators");
  ASSERT_NE(est, nullptr);
  ASSERT_EQ(est->members().size(), 1u);
  const Json& e = est->members().front().second;
  for (const std::string& k : c.metrics.null_keys) {
    const Json* v = e.find(k);
    ASSERT_NE(v, nullptr) << k;
    EXPECT_TRUE(v->isNull()) << k << " = " << v->dump();
  }
  const Json* diags = m.find("diagnostics");
  ASSERT_NE(diags, nullptr);
  for (const std::string& want : c.metrics.diagnostics) {
    bool found = false;
    for (const Json& d : diags->items()) found = found || d.text().find(want) != std::string::npos;
    EXPECT_TRUE(found) << "no diagnostic holds '" << want << "' in " << diags->dump();
    EXPECT_NE(r.err.find(want), std::string::npos) << "stderr does not say '" << want << "'";
  }
  // Every estimate row is whole (8 fields, its own line): one per step, plus the start pose unless
  // the first frame shares its stamp (then the frame's pose replaces it).
  const std::string tum = slurp(out / "estimates" / (est->members().front().first + ".tum"));
  ASSERT_FALSE(tum.empty());
  EXPECT_EQ(tum.back(), '\n');
  std::istringstream rows(tum);
  std::size_t poses = 0;
  for (std::string line; std::getline(rows, line);) {
    if (line.starts_with("#")) continue;
    std::istringstream f(line);
    std::size_t fields = 0;
    for (std::string x; f >> x;) ++fields;
    EXPECT_EQ(fields, 8u) << line.substr(0, 80);
    ++poses;
  }
  EXPECT_GE(static_cast<double>(poses), e.number("steps"));
  EXPECT_LE(static_cast<double>(poses), e.number("steps") + 1.0);
}

const std::string kLoc = "--estimator ekf-loc --beacons-known";

INSTANTIATE_TEST_SUITE_P(
    Replay, BadDataset,
    ::testing::Values(
        DatasetCase{"WrongRobotId", [](const fs::path& d) { std::ofstream(d / "robot.txt") << "7\n"; }, kLoc, 0,
                    "none of the 3529 ranges involves the robot's radio 7 (robot.txt)",
                    {{"beacon_rmse_m", "beacon_rmse_aligned_m"},
                     {"involves the robot's radio 7", "ekf-loc: used none of its 3529 ranges"}}},
        DatasetCase{"RobotIdAlsoABeaconWithoutRobotFile",
                    // The robot's id 2 is also a TL.txt beacon and there is no robot.txt: radio 2 is a party to
                    // every range, so it is taken for the robot (said), not every range for a beacon-to-beacon one.
                    [](const fs::path& d) { std::ofstream(d / "TL.txt", std::ios::app) << "2 0 0\n"; }, kLoc, 0,
                    "radio 2 is the robot (inferred: a party to nearly every range) and also a beacon in TL.txt",
                    {{}, {"beacon 2 is left out of the survey"}}},
        DatasetCase{"RangesToAnUnsurveyedRadio",
                    [](const fs::path& d) {
                      rewriteRows(d / "TD.txt", [](std::vector<std::string>& f, std::size_t i) {
                        if (i % 4 == 3) f[2] = "99";
                        return join(f);
                      });
                    },
                    kLoc, 0, "are to radios not in TL.txt (99: ",
                    {{}, {"robot ranges are to radios not in TL.txt (99: "}}},
        DatasetCase{"TruthFromAnotherTime",
                    [](const fs::path& d) {
                      rewriteRows(d / "GT.txt", [](std::vector<std::string>& f, std::size_t) {
                        f[0] = std::to_string(std::stod(f[0]) + 1e5);
                        return join(f);
                      });
                    },
                    "--estimator ekf-slam", 0, "does not overlap the odometry",
                    {{}, {"does not overlap the odometry"}}},
        DatasetCase{"TruthBackwards",
                    [](const fs::path& d) {
                      std::istringstream in(slurp(d / "GT.txt"));
                      std::vector<std::string> rows;
                      for (std::string l; std::getline(in, l);) rows.push_back(l);
                      std::ofstream o(d / "GT.txt");
                      for (auto it = rows.rbegin(); it != rows.rend(); ++it) o << *it << "\n";
                    },
                    kLoc, 0, "GT.txt: the rows run backwards in time; the ground truth was sorted by time",
                    {{"beacon_rmse_m"}, {"GT.txt: the rows run backwards in time"}}},
        DatasetCase{"AHugeOdometryDistance",
                    [](const fs::path& d) {
                      rewriteRows(d / "DR.txt", [](std::vector<std::string>& f, std::size_t i) {
                        if (i == 100) f[1] = "1e300";
                        return join(f);
                      });
                    },
                    "--estimator ekf-slam", 0, "", {{}, {}}},
        DatasetCase{"AbsurdParticleCount", [](const fs::path&) {}, "--estimator rbpf --set rbpf.particles=1000000000",
                    2, "1000000000 particles x 4 beacons of the dataset = 4e+09 beacon beliefs exceed "
                       "limits.max_particle_beacons = 5e+05", {}},
        DatasetCase{"TdIsADirectory",
                    [](const fs::path& d) {
                      fs::remove(d / "TD.txt");
                      fs::create_directory(d / "TD.txt");
                    },
                    kLoc, 2, "TD.txt: is a directory, not a file", {}}),
    [](const ::testing::TestParamInfo<DatasetCase>& p) { return p.param.name; });

// With no path truth, the known-beacon map is not scored as if it were an estimate.
TEST(BadDataset, AKnownMapIsNotScoredAsAnEstimate) {
  ScratchDir tmp;
  const fs::path out = tmp.path() / "out";
  const auto r = rolab::test::runCommand(kRolab + " replay " + kPlaza.string() + " " + kLoc +
                                         " --set range.scale=0.934 --set range.sigma_m=0.6 --no-plots --quiet --out " +
                                         out.string());
  ASSERT_EQ(r.status, 0) << r.err;
  const Json m = Json::parseFile(out / "metrics.json");
  const Json& e = *m.find("estimators")->find("ekf-loc");
  for (const char* k : {"beacon_rmse_m", "beacon_rmse_aligned_m", "beacon_rmse_affine_m", "beacon_nees_mean"})
    EXPECT_TRUE(e.find(k) != nullptr && e.find(k)->isNull()) << k;
  EXPECT_FALSE(fs::exists(out / "estimates" / "ekf-loc_beacon_errors.csv"));
  EXPECT_TRUE(std::isfinite(e.number("ate_rmse_m")));
}

}  // namespace

namespace {

// A particle filter has no NIS: its nis_mean is null, not the 0 it read before (the study then
// showed "NIS 0.00" against bounds around 1 for every RBPF group).
TEST(BadDataset, AParticleFilterReportsNoNis) {
  ScratchDir tmp;
  const fs::path out = tmp.path() / "out";
  const auto r = rolab::test::runCommand(kRolab + " run " + std::string(ROLAB_SOURCE_DIR) +
                                         "/tests/tools/short.yaml --set 'estimators=[{name: rbpf, beacons_known: false, "
                                         "rbpf: {particles: 20}}]' --no-video --no-plots --quiet --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.err;
  const Json m = Json::parseFile(out / "metrics.json");
  const Json& e = *m.find("estimators")->find("rbpf");
  EXPECT_GT(e.number("ranges_used"), 0.0);
  ASSERT_NE(e.find("nis_mean"), nullptr);
  EXPECT_TRUE(e.find("nis_mean")->isNull()) << e.find("nis_mean")->dump();
}

}  // namespace
