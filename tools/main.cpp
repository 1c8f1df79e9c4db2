// rolab: the range-only SLAM laboratory's command line.
//
//   rolab run SCENARIO.yaml [--out DIR] [--seed N] [--no-video] [--set key=value]...
//   rolab replay DATASET_DIR --estimator NAME [--beacons-known] [--out DIR] [--video] [--set key=value]...
//   rolab study STUDY.yaml --out DIR [--jobs N] [--shard K/N]
//   rolab merge DIR... --out DIR
//   rolab live --device SPEC [--estimator NAME] [--record DIR] [--duration S]
//   rolab render RUN_DIR [--layout overlay|side-by-side] [--fps F] [--width W --height H] [--gif] [--every N] [--out DIR]
//   rolab inspect DATASET_DIR [--json FILE]
//   rolab calibrate DATASET_DIR [--out FILE] [--beacons-known]
//   rolab keys [SECTION]
//   rolab compare RUN_DIR RUN_DIR... [--out DIR] [--quiet]
//
// This file is the composition root: it is the only place that wires the simulator, the dataset
// readers, the estimators, evaluation and rendering together.
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "build_info.h"
#include "core/suggest.h"
#include "tools/commands.h"
#include "tools/calibrate.h"
#include "tools/compare.h"
#include "tools/inspect.h"
#include "tools/keys_cmd.h"
#include "tools/live.h"
#include "tools/render_cmd.h"
#include "tools/study.h"

namespace {

const char* kUsage =
    "rolab - range-only localization and mapping laboratory\n"
    "\n"
    "usage: rolab <command> [options]\n"
    "\n"
    "commands:\n"
    "  run      simulate a scenario and run its estimators (rolab run --help)\n"
    "  replay   run an estimator on a recorded dataset folder (rolab replay --help)\n"
    "  study    Monte-Carlo study of a scenario over seeds and variations (rolab study --help)\n"
    "  merge    combine the shard folders of one study into its summary (rolab merge --help)\n"
    "  live     run an estimator on a UWB/sonar device or a capture of one (rolab live --help)\n"
    "  table    the results table of Djugash et al. 2006: five EKF methods over seeds (rolab table --help)\n"
    "  render   draw a run folder's frames again from its belief log, other size/layout/GIF (rolab render --help)\n"
    "  inspect  a dataset doctor: what a dataset folder holds and what is wrong with it (rolab inspect --help)\n"
    "  calibrate fit a dataset's range and odometry models, write its profile (rolab calibrate --help)\n"
    "  compare  several run folders' reports side by side in one report.html (rolab compare --help)\n"
    "  keys     every scenario, estimator, output and study key: type, default, unit, range, meaning\n"
    "           (rolab keys [SECTION], e.g. rolab keys sensors.uwb; rolab keys --help)\n"
    "\n"
    "  help CMD the help of a command (the same as rolab CMD --help)\n"
    "\n"
    "run, replay, study, merge, render and compare write one folder and print its path on stdout\n"
    "(run, replay, study and merge with a self-contained report.html in it); table\n"
    "prints its table, live its estimates, inspect its report, calibrate its profile (or its path\n"
    "with --out), keys its list. rolab --version prints the version, git revision and build.\n";

const std::vector<std::string> kCommands = {"run", "replay", "study", "merge", "live", "table", "render", "inspect", "calibrate", "keys", "compare"};

int dispatch(const std::string& cmd, const std::vector<std::string>& args) {
  if (cmd == "run") return rolab::tools::runCommand(args);
  if (cmd == "replay") return rolab::tools::replayCommand(args);
  if (cmd == "study") return rolab::tools::studyCommand(args);
  if (cmd == "merge") return rolab::tools::mergeCommand(args);
  if (cmd == "live") return rolab::tools::liveCommand(args);
  if (cmd == "table") return rolab::tools::tableCommand(args);
  if (cmd == "render") return rolab::tools::renderCommand(args);
  if (cmd == "inspect") return rolab::tools::inspectCommand(args);
  if (cmd == "calibrate") return rolab::tools::calibrateCommand(args);
  if (cmd == "keys") return rolab::tools::keysCommand(args);
  if (cmd == "compare") return rolab::tools::compareCommand(args);
  const auto near = rolab::closestMatch(cmd, kCommands);
  std::fprintf(stderr, "rolab: unknown command '%s'%s\n\n%s", cmd.c_str(),
               near ? ("; did you mean '" + *near + "'?").c_str() : "", kUsage);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "--help" || args[0] == "-h" || (args[0] == "help" && args.size() == 1)) {
    std::fputs(kUsage, args.empty() ? stderr : stdout);
    return args.empty() ? 2 : 0;
  }
  if (args[0] == "--version" || args[0] == "version") {
    std::printf("rolab %s (git %s, %s build)\n", ROLAB_VERSION, ROLAB_GIT_REVISION, ROLAB_BUILD_TYPE);
    return 0;
  }
  if (args[0] == "help") return dispatch(args[1], {"--help"});  // rolab help CMD = rolab CMD --help
  const std::string cmd = args[0];
  args.erase(args.begin());
  return dispatch(cmd, args);
}
