#pragma once
/// @file live.h
/// @brief `rolab live`: an estimator on a real device (or a capture of one), printing the estimate
/// as it goes and, with --record DIR, keeping the raw bytes and a dataset folder that
/// `rolab replay` reads back to the same estimates.
///
///   rolab live --device SPEC [--estimator NAME] [--record DIR] [--duration S] [--seed N]
///              [--set key=value]... [--quiet]
///
/// SPEC: hw/device_spec.h (e.g. dwm1001:/dev/ttyACM0, capture:DIR/capture.rlc). Stdout: one line
/// per frame "t=<s> x=<m> y=<m> sigma=<m> ranges=<used>/<given>" (sigma = sqrt of the larger
/// eigenvalue of the position covariance), then the record folder's path when recording. The stream
/// ends at --duration seconds of stream time, at the end of a capture, or on Ctrl-C (SIGINT/SIGTERM);
/// the outputs are written in every case.
///
/// Record folder (built as DIR.partial, renamed when complete):
///   capture.rlc     every byte read and written, with stamps (hw/transport.h); `--device capture:` replays it
///   dataset/        Plaza layout (GT.txt and DR.txt empty: no truth, no odometry; TL.txt = the
///                   known beacons; robot.txt); `rolab replay DIR/dataset --estimator NAME --beacons-known`
///   estimates/      the run's trajectory and beacons (pipeline.h), metrics.json, live.json
#include <string>
#include <vector>

namespace rolab::tools {

int liveCommand(const std::vector<std::string>& args);

}  // namespace rolab::tools
