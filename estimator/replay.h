#pragma once
/// @file replay.h
/// @brief Replaying kept frames through an estimator, for the two-pass methods' finish().
#include <vector>

#include "core/estimator.h"

namespace rolab {

/// The frames a two-pass method keeps for its second pass, in the order they were processed.
using FrameLog = std::vector<Frame>;

/// Runs `frames` (in order) through `est`, which the caller has reset, and appends its pose
/// estimate after each frame to `out` (one RevisedPose per frame; the estimator is not copied).
inline void appendReplay(Estimator& est, const FrameLog& frames, std::vector<RevisedPose>& out) {
  out.reserve(out.size() + frames.size());
  for (const Frame& f : frames) {
    est.process(f);
    const Estimate e = est.estimate();
    out.push_back({e.time_s, e.pose, e.pose_cov});
  }
}

/// The trajectory Estimator::finish() returns: `est`'s estimate before the first frame, then one
/// pose per frame of `frames`.
inline std::vector<RevisedPose> replayFrames(Estimator& est, const FrameLog& frames) {
  std::vector<RevisedPose> out;
  const Estimate e = est.estimate();
  out.push_back({e.time_s, e.pose, e.pose_cov});
  appendReplay(est, frames, out);
  return out;
}

}  // namespace rolab
