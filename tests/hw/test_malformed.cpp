/// Each malformed input gives a DatasetError "file:line:col: expected ..., got '...'" at the field
/// that is wrong (1-based line and column, counted in the raw file including comments).
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "hw/dataset.h"
#include "test_util.h"

namespace rolab::hw {
namespace {

namespace fs = std::filesystem;

struct BadCase {
  std::string name;
  std::string layout;                        ///< "plaza" or "labyrinth"
  std::map<std::string, std::string> files;  ///< overrides of the valid defaults
  std::string bad_file;                      ///< the file the message must name
  std::string expected;                      ///< the message after "<dir>/<bad_file>"
};

std::ostream& operator<<(std::ostream& os, const BadCase& c) { return os << c.name; }

const std::map<std::string, std::string> kValidPlaza = {
    {"GT.txt", "0 0 0 0\n1 0.1 0 0\n"}, {"DR.txt", "1 0.1 0\n"},
    {"TD.txt", "1 2 0 5.0\n"},          {"TL.txt", "0 1 2\n"}};
const std::map<std::string, std::string> kValidLabyrinth = {
    {"Indoor_UWB_Input.txt",
     "range2 0.1 1.5 0.01 -0.02 -0.01 105 0\nodom2diff 0.1 0 0 0 0.0785 0.0001 0.0001 0.0001\n"},
    {"Indoor_UWB_GT.txt", "point2 0.1 1 2 0 0 0 0\n"}};

class Malformed : public ::testing::TestWithParam<BadCase> {};

TEST_P(Malformed, ReportsFileLineAndColumn) {
  const BadCase& c = GetParam();
  test::ScratchDir dir;
  auto files = c.layout == "plaza" ? kValidPlaza : kValidLabyrinth;
  for (const auto& [name, contents] : c.files) files[name] = contents;
  for (const auto& [name, contents] : files) dir.write(name, contents);
  try {
    readDataset(dir.path());
    FAIL() << "no error for " << c.name;
  } catch (const DatasetError& e) {
    EXPECT_EQ(std::string(e.what()), (dir / c.bad_file).string() + c.expected);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Hw, Malformed,
    ::testing::Values(
        // Line "3858.062 2 5" has 12 characters: the missing 4th field would start at column 13.
        BadCase{"TooFewFields", "plaza", {{"TD.txt", "3858.062 2 5\n"}}, "TD.txt",
                ":1:13: expected range [m] (field 4 of 5), got end of line"},
        BadCase{"TooManyFields", "plaza", {{"TD.txt", "1 2 5 3.0 sonar 7\n"}}, "TD.txt",
                ":1:17: expected end of line after 5 fields (time [s] sender receiver range [m] sensor), "
                "got '7'"},
        BadCase{"UnknownSensor", "plaza", {{"TD.txt", "1 2 5 3.0 7\n"}}, "TD.txt",
                ":1:11: expected sensor 'uwb' or 'sonar', got '7'"},
        BadCase{"NonNumeric", "plaza", {{"TD.txt", "1 2 5 abc\n"}}, "TD.txt",
                ":1:7: expected a number for range [m], got 'abc'"},
        BadCase{"TrailingJunk", "plaza", {{"DR.txt", "1 0.1x 0\n"}}, "DR.txt",
                ":1:3: expected a number for distance [m], got '0.1x'"},
        BadCase{"NotFinite", "plaza", {{"DR.txt", "1 0.1 nan\n"}}, "DR.txt",
                ":1:7: expected a finite number for heading change [rad], got 'nan'"},
        BadCase{"NegativeRange", "plaza", {{"TD.txt", "1.0 2 5 -1.5\n"}}, "TD.txt",
                ":1:9: expected a non-negative range [m], got '-1.5'"},
        BadCase{"NonIntegerId", "plaza", {{"TD.txt", "1.0 2.5 5 3\n"}}, "TD.txt",
                ":1:5: expected an integer id for sender, got '2.5'"},
        BadCase{"NegativeId", "plaza", {{"TD.txt", "1.0 2 -5 3\n"}}, "TD.txt",
                ":1:7: expected an integer id for receiver, got '-5'"},
        // Comments and blank lines count as lines; the CR of a CRLF file is not part of a field.
        BadCase{"CrlfCommentsAndBlankLines", "plaza",
                {{"TD.txt", "# time sender receiver range\r\n\r\n1 2 5 3\r\n2 2 x 3\r\n"}},
                "TD.txt",
                ":4:5: expected an integer id for receiver, got 'x'"},
        // A tab is one column.
        BadCase{"Tabs", "plaza", {{"TL.txt", "0\t1\t2\n1\t1\ty\n"}}, "TL.txt",
                ":2:5: expected a number for y [m], got 'y'"},
        BadCase{"DuplicateBeacon", "plaza", {{"TL.txt", "0 1 2\n  0 3 4\n"}}, "TL.txt",
                ":2:3: expected a beacon id not listed before (it is on line 1), got '0'"},
        BadCase{"GtTooFew", "plaza", {{"GT.txt", "0 0 0 0\n1 0.1\n"}}, "GT.txt",
                ":2:6: expected y [m] (field 3 of 4), got end of line"},
        BadCase{"RobotFileTwoIds", "plaza", {{"robot.txt", "2\n3\n"}}, "robot.txt",
                ":2:1: expected end of file after the robot radio id, got '3'"},
        BadCase{"RobotFileNotAnId", "plaza", {{"robot.txt", "robot\n"}}, "robot.txt",
                ":1:1: expected an integer id for robot radio id, got 'robot'"},
        BadCase{"LabyrinthUnknownRecord", "labyrinth",
                {{"Indoor_UWB_Input.txt", "range2 0.1 1.5 0.01 -0.02 -0.01 105 0\nimu2 0.2 1\n"}},
                "Indoor_UWB_Input.txt",
                ":2:1: expected a record type (range2 or odom2diff), got 'imu2'"},
        BadCase{"LabyrinthAnchorMoved", "labyrinth",
                {{"Indoor_UWB_Input.txt",
                  "range2 0.1 1.5 0.01 -0.02 -0.01 105 0\nrange2 0.2 1.5 0.01 -0.02 -0.0105 105 0\n"
                  "range2 0.3 1.5 0.01 -0.0225 -0.01 105 0\n"}},
                "Indoor_UWB_Input.txt",
                ":3:21: expected anchor x of UWB module 105 within 1 mm of its value on line 1 "
                "(-0.02), got '-0.0225'"},
        BadCase{"LabyrinthOdometryTimeNotIncreasing", "labyrinth",
                {{"Indoor_UWB_Input.txt",
                  "odom2diff 0.5 0 0 0 0.0785 0.0001 0.0001 0.0001\n"
                  "odom2diff 0.5 0 0 0 0.0785 0.0001 0.0001 0.0001\n"}},
                "Indoor_UWB_Input.txt",
                ":2:11: expected a time after the previous odometry time 0.5, got '0.5'"},
        BadCase{"LabyrinthZeroWheelDistance", "labyrinth",
                {{"Indoor_UWB_Input.txt", "odom2diff 0.5 0 0 0 0 0.0001 0.0001 0.0001\n"}},
                "Indoor_UWB_Input.txt",
                ":1:21: expected a positive wheel distance [m], got '0'"},
        BadCase{"LabyrinthRangeFieldMissing", "labyrinth",
                {{"Indoor_UWB_Input.txt", "range2 0.1 1.5 0.01 -0.02 -0.01\n"}},
                "Indoor_UWB_Input.txt",
                ":1:32: expected UWB module id (field 7 of 8), got end of line"},
        BadCase{"LabyrinthGtRecord", "labyrinth", {{"Indoor_UWB_GT.txt", "gt2 0.1 1 2\n"}},
                "Indoor_UWB_GT.txt", ":1:1: expected a record type (point2), got 'gt2'"}),
    [](const ::testing::TestParamInfo<BadCase>& param) { return param.param.name; });

TEST(MalformedFolder, MissingRequiredFile) {
  test::ScratchDir dir;
  dir.write("TD.txt", "1 2 0 5.0\n");
  try {
    readDataset(dir.path());
    FAIL();
  } catch (const DatasetError& e) {
    EXPECT_EQ(std::string(e.what()), (dir / "DR.txt").string() + ": required file is missing");
  }
}

TEST(MalformedFolder, UnknownLayout) {
  test::ScratchDir dir;
  dir.write("notes.txt", "hello\n");
  try {
    readDataset(dir.path());
    FAIL();
  } catch (const DatasetError& e) {
    EXPECT_EQ(std::string(e.what()),
              dir.path().string() +
                  ": expected a dataset folder (DR.txt and TD.txt, or Indoor_UWB_Input.txt), got "
                  "neither");
  }
  EXPECT_THROW(readDataset(dir / "does-not-exist"), DatasetError);
}

// Something that is not a file where a dataset file belongs is named for what it is: these were
// all reported as "required file is missing" (or, for optional files, silently skipped).
struct NotAFileCase {
  std::string name, file;  ///< the case, the file replaced
  std::string what;        ///< the message after "<dir>/<file>: "
};

TEST(MalformedFolder, NotAFileIsNamedForWhatItIs) {
  const std::vector<NotAFileCase> cases = {
      {"DirectoryTd", "TD.txt", "is a directory, not a file"},
      {"FifoTd", "TD.txt", "is a FIFO (named pipe), not a file"},
      {"LoopTd", "TD.txt", "is a symlink loop"},
      {"DanglingDr", "DR.txt", "is a dangling symlink"},
      {"DirectoryGt", "GT.txt", "is a directory, not a file"},
      {"LoopTl", "TL.txt", "is a symlink loop"},
      {"FifoRobot", "robot.txt", "is a FIFO (named pipe), not a file"},
  };
  for (const NotAFileCase& c : cases) {
    SCOPED_TRACE(c.name);
    test::ScratchDir dir;
    for (const auto& [name, contents] : kValidPlaza) dir.write(name, contents);
    const fs::path target = dir / c.file;
    fs::remove(target);
    if (c.name.starts_with("Directory")) fs::create_directory(target);
    if (c.name.starts_with("Fifo")) {
      ASSERT_EQ(mkfifo(target.c_str(), 0600), 0);
    }
    if (c.name.starts_with("Loop")) fs::create_symlink(target, target);
    if (c.name.starts_with("Dangling")) fs::create_symlink(dir / "nowhere", target);
    try {
      readDataset(dir.path());
      ADD_FAILURE() << "no error";
    } catch (const DatasetError& e) {
      EXPECT_EQ(std::string(e.what()), target.string() + ": " + c.what);
    }
  }
}

TEST(MalformedFolder, EmptyAndCommentOnlyFilesAreEmptyTables) {
  test::ScratchDir dir;
  dir.write("DR.txt", "");
  dir.write("TD.txt", "# nothing yet\n\n   \n");
  const Dataset ds = readPlazaFolder(dir.path());
  EXPECT_TRUE(ds.dr.empty());
  EXPECT_TRUE(ds.td.empty());
  EXPECT_TRUE(ds.gt.empty());
}

}  // namespace
}  // namespace rolab::hw
