#pragma once
/// @file truth_writer.h
/// @brief The simulator's truth as text files beside the Plaza files of a dataset folder
/// (hw::writePlazaFolder); rolab extensions that replay never reads:
///   range_truth.txt   time sender receiver sensor true_range range los outlier
///                     one row per TD.txt row, in the same order; sensor 0 = UWB, 1 = sonar;
///                     los 1 = no wall on the segment; outlier 1 = multipath / late echo
///   beacon_truth.txt  time id x y on   moving or switching beacons at time 0 and every frame
/// Formatted like writePlazaFolder: times %.6f, values %.9g, "C" locale (std::to_chars), '\n'
/// line ends, a '#' header line. The functions return the text; the caller writes the file.
#include <string>
#include <vector>

#include "sim/range_log.h"
#include "sim/simulated_source.h"

namespace rolab::sim {

/// range_truth.txt for `truth` (SimulatedSource::rangeTruth(), in stream order).
std::string rangeTruthText(const std::vector<RangeTruth>& truth);
/// beacon_truth.txt for `samples` (SimulatedSource::beaconTruth()).
std::string beaconTruthText(const std::vector<BeaconTruthSample>& samples);

}  // namespace rolab::sim
