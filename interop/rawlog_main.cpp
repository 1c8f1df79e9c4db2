// rolab-rawlog: converts between rolab dataset folders and MRPT range-only rawlogs (rawlog_io.h).
// A separate program so that rolab itself never depends on MRPT.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "hw/dataset.h"
#include "interop/rawlog_io.h"

namespace {
namespace fs = std::filesystem;
using namespace rolab;

const char* kUsage = R"(usage:
  rolab-rawlog export DATASET_DIR OUT.rawlog [options]
  rolab-rawlog import IN.rawlog OUT_DIR [options]
  rolab-rawlog info IN.rawlog

export: a dataset folder (GT/DR/TD/TL.txt, robot.txt) -> an MRPT rawlog of (action, sensory frame)
  pairs, one per DR.txt row (CActionRobotMovement2D + CObservationBeaconRanges), plus
  OUT_ground_truth.txt (beacons) and OUT_ground_truth_robot_path.txt (path) when the folder has truth.
  --alpha-dd A  --alpha-dt A  --alpha-td A  --alpha-tt A   rolab's motion α-model, written as MRPT's
                Gaussian odometry model a1..a4 of each action (defaults 0.02 0 0.01 0.02)
  --min-std-xy M  --min-std-phi R   MRPT's additive floors (defaults 0.001 m, 0.0005 rad)
  --range-sigma S   stdError of the range observations [m] (default 0.1)

import: an MRPT rawlog (action/sensory-frame pairs or observations, plain or .gz) -> a dataset
  folder OUT_DIR (must not exist) with DR.txt (integrated odometry increments), TD.txt, robot.txt,
  and GT.txt / TL.txt when truth is given.
  --beacons FILE    beacon truth "id x y z ..." (e.g. RO-SLAM_demo_ground_truth.txt) -> TL.txt
  --path FILE       path truth "time x y z yaw pitch roll" or "x y z yaw pitch roll" -> GT.txt
  --robot-radio N   id of the robot's radio (default: the smallest id no beacon uses)
  --pairs-only      read only (action, sensory frame) pairs, exactly what rbpf-slam processes
                    (default: a leading frame is a zero-motion step, a trailing action a step)
  --split-turns     an increment no arc holds (turn, then move) becomes two DR rows, exactly:
                    a turn in place, then the arc (the replay gets one more frame for it)
  --dt S            restamp step k at (k+1)·S s (for simulated rawlogs with wall-clock stamps)

info: what import would read, and the rawlog's odometry noise and range σ.
)";

[[noreturn]] void usageError(const std::string& msg) {
  std::cerr << "rolab-rawlog: " << msg << "\n\n" << kUsage;
  std::exit(2);
}

double numberArg(const std::string& flag, const std::string& text) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || text.empty()) usageError(flag + ": expected a number, got '" + text + "'");
  return v;
}

void printImport(const interop::ImportReport& r) {
  std::fprintf(stderr,
               "rawlog: format %s, %zu objects, %zu steps, %zu ranges (%zu invalid dropped), %zu other objects skipped, %zu unpaired left out, %zu steps split\n"
               "rawlog: range stdError %.4g m; odometry poseChange std (mean over steps) x %.4g m, y %.4g m, phi %.4g rad\n",
               r.format.c_str(), r.entries, r.steps, r.ranges, r.invalid_ranges, r.skipped_objects, r.unpaired, r.split_steps, r.range_std_error_m,
               r.mean_std_x_m, r.mean_std_y_m, r.mean_std_phi_rad);
  for (const auto& [name, count] : r.classes) std::fprintf(stderr, "rawlog:   %6zu %s\n", count, name.c_str());
  for (const auto& n : r.notes) std::fprintf(stderr, "rawlog: note: %s\n", n.c_str());
}

int run(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "--help" || args[0] == "-h") {
    std::cout << kUsage;
    return args.empty() ? 2 : 0;
  }
  const std::string cmd = args[0];
  std::vector<std::string> pos;
  interop::ExportOptions eo;
  interop::ImportOptions io;
  for (std::size_t i = 1; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> const std::string& {
      if (i + 1 >= args.size()) usageError(a + ": expected a value");
      return args[++i];
    };
    if (a == "--alpha-dd") eo.motion.a1 = numberArg(a, value());
    else if (a == "--alpha-dt") eo.motion.a2 = numberArg(a, value());
    else if (a == "--alpha-td") eo.motion.a3 = numberArg(a, value());
    else if (a == "--alpha-tt") eo.motion.a4 = numberArg(a, value());
    else if (a == "--min-std-xy") eo.motion.min_std_xy_m = numberArg(a, value());
    else if (a == "--min-std-phi") eo.motion.min_std_phi_rad = numberArg(a, value());
    else if (a == "--range-sigma") eo.range_sigma_m = numberArg(a, value());
    else if (a == "--pairs-only") io.pairs_only = true;
    else if (a == "--split-turns") io.split_turns = true;
    else if (a == "--beacons") io.beacon_truth = value();
    else if (a == "--path") io.path_truth = value();
    else if (a == "--robot-radio") {
      const double v = numberArg(a, value());
      if (v < 0 || v > 4294967295.0 || v != static_cast<double>(static_cast<long long>(v))) {
        usageError("--robot-radio: expected an integer in [0, 2^32)");
      }
      io.robot_radio = static_cast<std::uint32_t>(v);
    } else if (a == "--dt") {
      const double v = numberArg(a, value());
      if (!(v > 0)) usageError("--dt: expected a positive number of seconds");
      io.restamp_dt_s = v;
    } else if (a.rfind("--", 0) == 0) {
      usageError("unknown option '" + a + "'");
    } else {
      pos.push_back(a);
    }
  }
  if (cmd == "export") {
    if (pos.size() != 2) usageError("export: expected DATASET_DIR OUT.rawlog");
    const hw::Dataset ds = hw::readDataset(pos[0]);
    interop::ExportReport rep;
    try {
      rep = interop::writeRawlog(ds, pos[1], eo);
    } catch (const interop::RawlogError& e) {
      // Row errors name the dataset file ("DR.txt row 6: ..."): say which folder.
      const std::string what = e.what();
      throw interop::RawlogError(what.rfind("DR.txt", 0) == 0 || what.rfind("TD.txt", 0) == 0
                                    ? (fs::path(pos[0]) / what).string()
                                    : what);
    }
    const auto side = interop::writeTruthFiles(ds, pos[1]);
    std::fprintf(stderr, "rawlog: %zu pairs, %zu ranges%s; %zu beacon-to-beacon ranges left out\n", rep.pairs, rep.ranges,
                 rep.trailing_pair ? " (the last pair carries ranges after the last odometry row)" : "", rep.skipped_b2b);
    for (const auto& p : side) std::fprintf(stderr, "rawlog: wrote %s\n", p.string().c_str());
    std::cout << pos[1] << "\n";
    return 0;
  }
  if (cmd == "import") {
    if (pos.size() != 2) usageError("import: expected IN.rawlog OUT_DIR");
    if (fs::exists(pos[1])) usageError("import: " + pos[1] + " already exists");
    interop::ImportReport rep;
    const hw::Dataset ds = interop::readRawlog(pos[0], io, &rep);
    printImport(rep);
    // Written beside and renamed when whole, so that a folder that exists is complete.
    const fs::path partial = pos[1] + ".partial";
    fs::remove_all(partial);
    hw::writePlazaFolder(ds, partial);
    fs::rename(partial, pos[1]);
    std::cout << pos[1] << "\n";
    return 0;
  }
  if (cmd == "info") {
    if (pos.size() != 1) usageError("info: expected IN.rawlog");
    interop::ImportReport rep;
    interop::readRawlog(pos[0], io, &rep);
    printImport(rep);
    return 0;
  }
  usageError("unknown command '" + cmd + "'");
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "rolab-rawlog: " << e.what() << "\n";
    return 1;
  }
}
