#pragma once
/// @file registry.h
/// @brief Creates estimators by name from their validated specs (the names the scenario loader
/// accepts). The caller owns the result.
#include <memory>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/estimator.h"

namespace rolab {

/// Throws std::invalid_argument for an unknown name.
std::unique_ptr<Estimator> makeEstimator(const EstimatorSpec& spec);
const std::vector<std::string>& estimatorNames();

}  // namespace rolab
