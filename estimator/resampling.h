#pragma once
/// @file resampling.h
/// @brief Particle weights: effective sample size and systematic resampling.
#include <cstddef>
#include <vector>

namespace rolab {

/// Effective sample size 1 / Σ w_i² of weights that sum to 1 (N for uniform weights, 1 when one
/// particle holds all the weight).
double effectiveSampleSize(const std::vector<double>& weights);

/// Systematic resampling (Kitagawa 1996): draw j = 0..N−1 picks the particle whose cumulative
/// weight interval [C_{i−1}, C_i) holds (j + u0) / N, N = weights.size(), u0 in [0, 1) the one
/// random number. Weights must sum to 1. Particle i is picked ⌊N·w_i⌋ or ⌈N·w_i⌉ times, N·w_i on
/// average over u0. The result is sorted (parents in index order).
std::vector<std::size_t> systematicResample(const std::vector<double>& weights, double u0);

}  // namespace rolab
