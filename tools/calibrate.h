#pragma once
/// @file calibrate.h
/// @brief `rolab calibrate DATASET_DIR [--out FILE] [--beacons-known] [--config FILE]... [--set k=v]...`:
/// fits a dataset's range and odometry models with the batch smoother (estimator/smoother.h) from
/// odometry and ranges alone, and writes a dataset profile: a YAML overlay of the keys `rolab
/// replay --set` takes (range.scale, range.offset, range.sigma_m, and with given beacons
/// motion.alpha_*), each with a comment saying how it was obtained and its 1σ uncertainty
/// ("±S (1 sigma)"). Saved as DATASET_DIR/rolab.yaml it is what `rolab replay` reads by default.
/// Ground truth is used as rolab replay uses it: for the start pose only.
#include <string>
#include <vector>

namespace rolab::tools {

/// Exit status 0 written, 1 the fit failed (no ranges used, singular information: said on stderr,
/// nothing written), 2 bad usage or bad input (nothing written; an existing --out FILE is refused).
int calibrateCommand(const std::vector<std::string>& args);

}  // namespace rolab::tools
