// rolab keys, --config FILE and dataset profiles, through the real binary.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "scenarios/keys.h"
#include "tests/support/cli.h"

namespace fs = std::filesystem;

namespace {

const std::string kRolab = std::string(ROLAB_BINARY_DIR) + "/bin/rolab";
const std::string kShort = std::string(ROLAB_SOURCE_DIR) + "/tests/tools/short.yaml";
const fs::path kPlaza = fs::path(ROLAB_SOURCE_DIR) / "tests/data/plaza1";

using rolab::test::ScratchDir;
using Result = rolab::test::CommandResult;

Result runCmd(const std::string& args) { return rolab::test::runCommand(kRolab + " " + args); }

std::string slurp(const fs::path& p) { return rolab::test::readBytes(p); }

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

// Terminal columns of a UTF-8 line.
std::size_t columns(const std::string& line) {
  std::size_t n = 0;
  for (const char c : line) n += (static_cast<unsigned char>(c) & 0xC0) != 0x80;
  return n;
}

// The keys a `rolab keys` table lists: a line without indent names a section ("scenario" for the
// scenario's top, "study" for the study file's), a line indented by two spaces starts with a key
// of it; deeper lines continue the line above. The intro ends at the first empty line.
std::set<std::string> listedKeys(const std::string& text) {
  std::set<std::string> keys;
  std::string section;
  bool table = text.find("\n\n") == std::string::npos;
  for (const std::string& l : lines(text)) {
    if (!table) {
      table = l.empty();
      continue;
    }
    if (l.rfind("Columns", 0) == 0 || l.rfind("   ", 0) == 0) continue;
    if (l.rfind("  ", 0) != 0) {
      section = l;
      continue;
    }
    const std::string key = l.substr(2, l.find(' ', 2) - 2);
    keys.insert(section == "scenario" ? key : section + "." + key);
  }
  return keys;
}

std::set<std::string> loaderKeys(const std::string& prefix_of_study = "study.") {
  std::set<std::string> keys;
  for (const auto& d : rolab::scenarios::scenarioKeys()) keys.insert(d.path());
  for (const auto& d : rolab::scenarios::studyKeys()) keys.insert(prefix_of_study + d.path());
  return keys;
}

TEST(Keys, ListsEveryKeyTheLoaderAccepts) {
  const Result r = runCmd("keys");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(listedKeys(r.out), loaderKeys());
  EXPECT_NE(r.out.find("  rate_hz"), std::string::npos);
}

TEST(Keys, FitsA100ColumnTerminalWithAlignedColumns) {
  const Result r = runCmd("keys");
  ASSERT_EQ(r.status, 0);
  int rows = 0;
  for (const std::string& l : lines(r.out)) {
    EXPECT_LE(columns(l), 100u) << l;
    EXPECT_TRUE(l.empty() || l.back() != ' ') << "trailing space: " << l;
    rows += l.rfind("  ", 0) == 0 && l.rfind("   ", 0) != 0;
  }
  EXPECT_EQ(rows, static_cast<int>(loaderKeys().size()));
  // Within a section every row's type starts in one column (here: sensors.uwb).
  const Result uwb = runCmd("keys sensors.uwb");
  std::set<std::size_t> type_columns;
  bool in_uwb = false;
  for (const std::string& l : lines(uwb.out)) {
    if (l.rfind("  ", 0) != 0) {
      in_uwb = l == "sensors.uwb";
      continue;
    }
    if (in_uwb && l.rfind("   ", 0) != 0) type_columns.insert(l.find_first_not_of(' ', l.find(' ', 2)));
  }
  EXPECT_EQ(type_columns.size(), 1u);
}

TEST(Keys, ASectionFiltersItsKeys) {
  const auto keysUnder = [](const std::string& prefix) {
    std::set<std::string> out;
    for (const std::string& k : loaderKeys()) {
      if (k.rfind(prefix, 0) == 0) out.insert(k);
    }
    return out;
  };
  const Result slam = runCmd("keys estimators.slam");
  ASSERT_EQ(slam.status, 0) << slam.err;
  EXPECT_EQ(listedKeys(slam.out), keysUnder("estimators.N.slam."));
  EXPECT_EQ(listedKeys(runCmd("keys estimators.0.slam").out), keysUnder("estimators.N.slam."));
  EXPECT_EQ(listedKeys(runCmd("keys study").out), keysUnder("study."));
  EXPECT_EQ(listedKeys(runCmd("keys sensors.uwb.rate_hz").out), std::set<std::string>{"sensors.uwb.rate_hz"});
  std::set<std::string> scenario = loaderKeys();
  for (const std::string& k : keysUnder("study.")) scenario.erase(k);
  EXPECT_EQ(listedKeys(runCmd("keys scenario").out), scenario);
}

TEST(Keys, AnUnknownSectionIsAnErrorWithASuggestion) {
  const Result r = runCmd("keys sensors.uwv");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(r.err, "rolab keys: unknown section 'sensors.uwv'; did you mean 'sensors.uwb'?\n");
  const Result far = runCmd("keys zzzzzzzzzz");
  EXPECT_EQ(far.status, 2);
  EXPECT_EQ(far.err, "rolab keys: unknown section 'zzzzzzzzzz'; sections are scenario, study, beacons, estimators, world, "
                     "robot, sensors, odometry, output, limits and their sub-sections (rolab keys lists them)\n");
  EXPECT_EQ(runCmd("keys a b").status, 2);
}

TEST(Keys, IsInTheTopLevelHelpAndHasItsOwn) {
  const Result top = runCmd("--help");
  EXPECT_NE(top.out.find("\n  keys "), std::string::npos) << top.out;
  const Result help = runCmd("help keys"), own = runCmd("keys --help");
  EXPECT_EQ(help.status, 0);
  EXPECT_EQ(help.out, own.out);
  EXPECT_EQ(help.out.rfind("usage: rolab keys [SECTION]", 0), 0u) << help.out;
  EXPECT_NE(runCmd("run --help").out.find("--config FILE"), std::string::npos);
  EXPECT_NE(runCmd("replay --help").out.find("--no-profile"), std::string::npos);
}

// --------------------------------------------------------------------------- run --config ----

TEST(Config, RunRefusesABadFileAtItsLineAndColumnAndWritesNothing) {
  ScratchDir tmp;
  const fs::path config = tmp.path() / "c.yaml", out = tmp.path() / "run";
  std::ofstream(config) << "sensors:\n  uwb:\n    sigma: 0.2\n";
  const Result r = runCmd("run " + kShort + " --no-video --no-plots --quiet --config " + config.string() + " --out " +
                          out.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "rolab run: " + config.string() + ":3:5: unknown key 'sigma'; did you mean 'sigma_m'?\n");
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out.string() + ".partial"));
}

TEST(Config, RunAppliesFilesInOrderBeforeSetAndRecordsThem) {
  ScratchDir tmp;
  const fs::path a = tmp.path() / "a.yaml", b = tmp.path() / "b.yaml";
  std::ofstream(a) << "sensors: {uwb: {sigma_m: 0.3, rate_hz: 2}}\n";
  std::ofstream(b) << "# second\nsensors.uwb.sigma_m: 0.2\n";
  const fs::path with = tmp.path() / "with", plain = tmp.path() / "plain";
  ASSERT_EQ(runCmd("run " + kShort + " --no-video --no-plots --quiet --config " + a.string() + " --config=" + b.string() +
                   " --set sensors.uwb.rate_hz=4 --out " + with.string())
                .status,
            0);
  ASSERT_EQ(runCmd("run " + kShort + " --no-video --no-plots --quiet --set sensors.uwb.sigma_m=0.2 --set "
                   "sensors.uwb.rate_hz=4 --out " + plain.string())
                .status,
            0);
  // The same scenario (the file's max_range_m 30 kept), so the same data.
  for (const char* f : {"scenario.yaml", "dataset/TD.txt", "estimates/ekf-loc.tum"}) {
    EXPECT_EQ(slurp(with / f), slurp(plain / f)) << f;
  }
  EXPECT_NE(slurp(with / "scenario.yaml").find("max_range_m: 30"), std::string::npos);
  EXPECT_EQ(slurp(with / "config/1-a.yaml"), slurp(a));
  EXPECT_EQ(slurp(with / "config/2-b.yaml"), slurp(b));
  const std::string metrics = slurp(with / "metrics.json");
  EXPECT_NE(metrics.find("\"file\": \"" + b.string() + "\",\n        \"from\": \"--config\",\n        \"copy\": \"config/2-b.yaml\""),
            std::string::npos)
      << metrics;
  EXPECT_FALSE(fs::exists(plain / "config"));
  EXPECT_EQ(slurp(plain / "metrics.json").find("\"config\""), std::string::npos);
}

// ------------------------------------------------------------------------- replay profiles ----

/// A dataset folder holding Plaza1's files (links) and, when given, a profile rolab.yaml.
fs::path plazaWithProfile(const fs::path& where, const std::string& profile) {
  fs::create_directories(where);
  for (const char* f : {"GT.txt", "DR.txt", "TD.txt", "TL.txt"}) fs::create_symlink(kPlaza / f, where / f);
  if (!profile.empty()) std::ofstream(where / "rolab.yaml") << profile;
  return where;
}

const std::string kReplay = " --estimator ekf-loc --beacons-known --no-plots --quiet --out ";
const std::string kNoise = " --set motion.alpha_dd=0.15 --set motion.alpha_tt=0.0001 --set motion.alpha_td=0.0001";

TEST(Profile, ReplayReadsTheDatasetsRolabYamlAndRecordsIt) {
  ScratchDir tmp;
  const fs::path ds = plazaWithProfile(tmp.path() / "ds", "range: {scale: 0.934, offset: 0.02, sigma_m: 0.6}\n");
  const fs::path with = tmp.path() / "with", ref = tmp.path() / "ref", skipped = tmp.path() / "skipped",
                 plain = tmp.path() / "plain";
  ASSERT_EQ(runCmd("replay " + ds.string() + kReplay + with.string() + kNoise).status, 0);
  ASSERT_EQ(runCmd("replay " + kPlaza.string() + " --no-profile" + kReplay + ref.string() + kNoise +
                   " --set range.scale=0.934 --set range.offset=0.02 --set range.sigma_m=0.6")
                .status,
            0);
  EXPECT_EQ(slurp(with / "estimates/ekf-loc.tum"), slurp(ref / "estimates/ekf-loc.tum"));
  const std::string replay = slurp(with / "replay.json");
  const std::string profile = (ds / "rolab.yaml").string();
  EXPECT_NE(replay.find("\"profile\": \"" + profile + "\""), std::string::npos) << replay;
  EXPECT_NE(replay.find("\"from\": \"profile\""), std::string::npos) << replay;
  EXPECT_EQ(slurp(with / "config/1-rolab.yaml"), slurp(ds / "rolab.yaml"));

  // --no-profile: the defaults, as a replay of a folder without one.
  ASSERT_EQ(runCmd("replay " + ds.string() + kReplay + skipped.string() + kNoise + " --no-profile").status, 0);
  ASSERT_EQ(runCmd("replay " + kPlaza.string() + " --no-profile" + kReplay + plain.string() + kNoise).status, 0);
  EXPECT_EQ(slurp(skipped / "estimates/ekf-loc.tum"), slurp(plain / "estimates/ekf-loc.tum"));
  EXPECT_NE(slurp(skipped / "estimates/ekf-loc.tum"), slurp(with / "estimates/ekf-loc.tum"));
  EXPECT_NE(slurp(skipped / "replay.json").find("\"profile\": null"), std::string::npos);
  EXPECT_FALSE(fs::exists(skipped / "config"));
}

TEST(Profile, DefaultsThenProfileThenConfigThenSet) {
  ScratchDir tmp;
  const fs::path ds = plazaWithProfile(tmp.path() / "ds", "range: {scale: 0.5, offset: 0.02, sigma_m: 0.6}\n");
  const fs::path config = tmp.path() / "c.yaml";
  std::ofstream(config) << "range.scale: 0.9\n";
  const fs::path by_config = tmp.path() / "by_config", by_set = tmp.path() / "by_set", ref_config = tmp.path() / "rc",
                 ref_set = tmp.path() / "rs";
  ASSERT_EQ(runCmd("replay " + ds.string() + kReplay + by_config.string() + kNoise + " --config " + config.string()).status, 0);
  ASSERT_EQ(runCmd("replay " + ds.string() + kReplay + by_set.string() + kNoise + " --config " + config.string() +
                   " --set range.scale=0.934")
                .status,
            0);
  const std::string rest = " --set range.offset=0.02 --set range.sigma_m=0.6";
  ASSERT_EQ(runCmd("replay " + kPlaza.string() + " --no-profile" + kReplay + ref_config.string() + kNoise + rest + " --set range.scale=0.9").status, 0);
  ASSERT_EQ(runCmd("replay " + kPlaza.string() + " --no-profile" + kReplay + ref_set.string() + kNoise + rest + " --set range.scale=0.934").status, 0);
  EXPECT_EQ(slurp(by_config / "estimates/ekf-loc.tum"), slurp(ref_config / "estimates/ekf-loc.tum"));
  EXPECT_EQ(slurp(by_set / "estimates/ekf-loc.tum"), slurp(ref_set / "estimates/ekf-loc.tum"));
  EXPECT_NE(slurp(by_config / "estimates/ekf-loc.tum"), slurp(by_set / "estimates/ekf-loc.tum"));
  const std::string replay = slurp(by_set / "replay.json");
  EXPECT_LT(replay.find("config/1-rolab.yaml"), replay.find("config/2-c.yaml")) << replay;
}

TEST(Profile, ABadProfileIsReportedAtItsLineAndColumn) {
  ScratchDir tmp;
  const fs::path ds = plazaWithProfile(tmp.path() / "ds", "range:\n  scale: 0.934\n  ofset: 0.02\n");
  const fs::path out = tmp.path() / "out";
  const Result r = runCmd("replay " + ds.string() + kReplay + out.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "rolab replay: " + (ds / "rolab.yaml").string() + ":3:3: unknown key 'ofset'; did you mean 'offset'?\n");
  EXPECT_FALSE(fs::exists(out));
  // --no-profile does not read it at all.
  EXPECT_EQ(runCmd("replay " + ds.string() + kReplay + out.string() + " --no-profile").status, 0);
}

}  // namespace
