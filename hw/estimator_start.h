#pragma once
/// @file estimator_start.h
/// @brief Where an estimator starts on recorded or live data: the rules `rolab replay` and
/// `rolab live` share, so a live run and the replay of its recording start the same way.
#include <string>
#include <vector>

#include "core/estimator.h"
#include "hw/dataset.h"

namespace rolab::hw {

/// The start of an estimator on a stream without truth or odometry (a bare tag): at the centroid
/// of the known beacons, position σ = the largest beacon distance from it (at least 1 m), heading
/// unknown (σ = π), so the first ranges are not gated away wherever the tag is. Leaves `init`
/// unchanged when there are no known beacons.
void startBareTag(EstimatorInit& init, const std::vector<KnownBeacon>& surveyed);

/// The start on a recorded dataset; sets init.time_s and init.initial_pose (and, for a bare tag,
/// initial_cov), nothing else:
///  - with ground truth: its first row's time and pose; for position-only truth the heading is
///    that of the first 0.3 m of true motion (0 when the truth never moves that far). This fixes the
///    map frame, so unaligned errors are meaningful;
///  - else with odometry: its first time, at the origin;
///  - else (a bare tag recording, e.g. from `rolab live`): startBareTag with `surveyed`.
/// Ground truth whose time span does not overlap the odometry's (or, without odometry, the
/// ranges') is not used for the start: the estimator starts as without truth, and the returned
/// notes (one sentence each, for the run's diagnostics) say so. Empty when nothing needs saying.
///  When the truth's heading is off its own direction of travel by a near-constant angle
///  (truthHeadingIsOff) c, the start heading is the first row's less c — less exactly the nearest
///  multiple of π/2 when c is within 0.05 rad of one (a heading convention) — and a note says so.
std::vector<std::string> startOnDataset(EstimatorInit& init, const Dataset& ds, const std::vector<KnownBeacon>& surveyed);

/// The truth has headings, and they differ from its direction of travel (hw::checkTruthHeading) by a
/// mean beyond 0.1 rad with a circular std under 0.5 rad over at least 10 moving stretches: a
/// heading convention or mounting off by a constant (π: a reversed axis). rolab replay then scores
/// against headings from travel (hw::headingsFromTravel).
bool truthHeadingIsOff(const Dataset& ds);

}  // namespace rolab::hw
