#pragma once
/// @file fast_exp.h
/// @brief exp(x) for x ≤ 0 to single precision, written so that a compiler can vectorize a loop of
/// it (the C library's exp is an opaque call, one value at a time). Used where a filter evaluates
/// a Gaussian for thousands of samples per range (estimator/beacon_pdf.cpp): a sample weight needs
/// no more than 7 significant digits, far finer than the Monte-Carlo error of any sample set.
///
/// Contract: for x in [−708, 0] the relative error against exp(x) is below 2.5e−7
/// (tests/core/test_fast_exp.cpp checks a dense sweep against std::exp); the range is double's:
/// for x < −708 (and −∞) it is exactly 0, where exp(x) < 3.3e−308 is at most a subnormal; NaN gives
/// NaN; exp(0) = 1 exactly. x > 0 is outside the contract. Same input, same output on every x86-64
/// (IEEE +, −, ×, conversions and integer bit operations only, no contraction under
/// ROLAB_STRICT_FP).
///
/// Method: x = k·ln2 + r with k = round(x/ln2) and |r| ≤ ln2/2 in double (Cody-Waite: ln2 split in
/// a high part with trailing zero bits, so k·ln2_hi is exact, and a low part); exp(r) by its Taylor
/// polynomial of degree 7 in float (remainder below 0.35⁸/8! ≈ 5e−9, the rest is float rounding),
/// evaluated by Estrin's scheme (short dependency chains); 2^k built in double's exponent bits.
/// k is rounded by adding 1.5·2⁵² (round to nearest), whose low mantissa bits then hold k.
///
/// expNonPositiveF is the same in float throughout, for loops that keep their samples in float
/// (twice the lanes per instruction): for x in [−87, 0] the relative error against exp(x) is below
/// 2.5e−7 (tests/core/test_fast_exp.cpp); for x < −87 (and −∞) it is exactly 0, where exp(x) <
/// 1.7e−38 is at most a subnormal float; NaN gives NaN; exp(0) = 1 exactly. Same reduction with ln2
/// split into a 16-bit high part (k·ln2_hi is exact for |k| ≤ 127) and a low part, same polynomial.
#include <bit>
#include <cstdint>

namespace rolab {

inline double expNonPositive(double x) {
  constexpr double kLog2e = 1.4426950408889634074;
  constexpr double kLn2Hi = 6.93147180369123816490e-01;  // 32 significant bits
  constexpr double kLn2Lo = 1.90821492927058770002e-10;
  constexpr double kShifter = 0x1.8p52;
  constexpr double kMin = -708.0;
  const double xc = x < kMin ? kMin : x;
  const double kd = xc * kLog2e + kShifter;
  const double k = kd - kShifter;
  const double r = (xc - k * kLn2Hi) - k * kLn2Lo;
  const float rf = static_cast<float>(r);
  const float r2 = rf * rf, r4 = r2 * r2;
  const float p = ((1.0f + rf) + (0.5f + 1.66666672e-01f * rf) * r2) +
                  ((4.16666679e-02f + 8.33333377e-03f * rf) + (1.38888892e-03f + 1.98412701e-04f * rf) * r2) * r4;
  // k + 1023 in the exponent field: k ≥ −1022 here, so 2^k is a normal number.
  const std::int64_t ki = std::bit_cast<std::int64_t>(kd) - std::bit_cast<std::int64_t>(kShifter);
  const double two_k = std::bit_cast<double>(static_cast<std::uint64_t>(ki + 1023) << 52);
  const double y = static_cast<double>(p) * two_k;
  return x < kMin ? 0.0 : y;
}

inline float expNonPositiveF(float x) {
  constexpr float kLog2e = 1.44269504f;
  constexpr float kLn2Hi = 6.93145751953125e-01f;  // 0x3f317200: 16 significant bits
  constexpr float kLn2Lo = 1.42860676533018704e-06f;
  constexpr float kShifter = 0x1.8p23f;
  constexpr float kMin = -87.0f;
  const float xc = x < kMin ? kMin : x;
  const float kd = xc * kLog2e + kShifter;
  const float k = kd - kShifter;
  const float r = (xc - k * kLn2Hi) - k * kLn2Lo;
  const float r2 = r * r, r4 = r2 * r2;
  const float p = ((1.0f + r) + (0.5f + 1.66666672e-01f * r) * r2) +
                  ((4.16666679e-02f + 8.33333377e-03f * r) + (1.38888892e-03f + 1.98412701e-04f * r) * r2) * r4;
  // k + 127 in the exponent field: k ≥ −126 here, so 2^k is a normal number.
  const std::int32_t ki = std::bit_cast<std::int32_t>(kd) - std::bit_cast<std::int32_t>(kShifter);
  const float two_k = std::bit_cast<float>(static_cast<std::uint32_t>(ki + 127) << 23);
  const float y = p * two_k;
  return x < kMin ? 0.0f : y;
}

}  // namespace rolab
