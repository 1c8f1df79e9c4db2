#pragma once
/// @file fast_math.h
/// @brief sin, cos and log written so that a compiler can vectorize a loop of them (the C
/// library's are opaque calls, one value at a time). Used where a ring of thousands of
/// Monte-Carlo samples is drawn per range (estimator/beacon_pdf.cpp, RingShape::ofSamples), whose
/// positions are then stored in float: these need to be far better than float, not last-bit exact.
///
/// Contracts (tests/core/test_fast_math.cpp checks dense sweeps against the C library):
///  - sinCos(x) for x in [0, 2π]: sin and cos each within 4e−15 absolute.
///  - logUnit(u) for u in [2⁻¹⁰²², 1] (positive normal numbers up to 1): within
///    1e−15·(1 + |log u|) of log(u), exactly 0 at 1.
/// Same input, same output on every x86-64 (IEEE +, −, ×, ÷, conversions and integer bit
/// operations only, no contraction under ROLAB_STRICT_FP).
///
/// Methods: sinCos reduces x = q·π/2 + t with q = round(2x/π) (by adding 1.5·2⁵², whose low
/// mantissa bits then hold q) and π/2 split in a 33-bit high part (q·hi exact for q ≤ 4) and a low
/// part, |t| ≤ π/4; Taylor polynomials of t to degree 15 (sin) and 14 (cos), remainders below
/// (π/4)¹⁷/17! = 5e−17 and (π/4)¹⁶/16! = 1.0e−15; the quadrant q mod 4 swaps and negates.
/// logUnit splits u = 2^e·m with m in [√½, √2) and takes log m = 2·atanh(s), s = (m − 1)/(m + 1),
/// |s| ≤ 0.1716, by its series to s¹⁷ (remainder below 2·0.1716¹⁹/19 = 3e−16), plus e·ln2 with ln2
/// split in a high part (e·hi exact for |e| ≤ 1022) and a low part.
#include <bit>
#include <cstdint>

namespace rolab {

inline void sinCos(double x, double* s, double* c) {
  constexpr double kTwoOverPi = 6.36619772367581382433e-01;
  constexpr double kPiO2Hi = 1.57079632673412561417e+00;  // first 33 bits of π/2
  constexpr double kPiO2Lo = 6.07710050650619224932e-11;  // π/2 − kPiO2Hi
  constexpr double kShifter = 0x1.8p52;
  const double qd = x * kTwoOverPi + kShifter;
  const double q = qd - kShifter;
  const double t = (x - q * kPiO2Hi) - q * kPiO2Lo;
  const double t2 = t * t;
  const double sin_t =
      t + t * t2 *
              (-1.0 / 6 + t2 * (1.0 / 120 + t2 * (-1.0 / 5040 + t2 * (1.0 / 362880 + t2 * (-1.0 / 39916800 +
              t2 * (1.0 / 6227020800 + t2 * (-1.0 / 1307674368000.0)))))));
  const double cos_t =
      1.0 + t2 * (-0.5 + t2 * (1.0 / 24 + t2 * (-1.0 / 720 + t2 * (1.0 / 40320 + t2 * (-1.0 / 3628800 +
            t2 * (1.0 / 479001600 + t2 * (-1.0 / 87178291200.0)))))));
  const std::int64_t qi = std::bit_cast<std::int64_t>(qd) - std::bit_cast<std::int64_t>(kShifter);
  // sin(qπ/2 + t), cos(qπ/2 + t) for q mod 4 = 0: (s, c); 1: (c, −s); 2: (−s, −c); 3: (−c, s).
  const bool swap = (qi & 1) != 0, neg_s = (qi & 2) != 0, neg_c = ((qi + 1) & 2) != 0;
  const double a = swap ? cos_t : sin_t, b = swap ? sin_t : cos_t;
  *s = neg_s ? -a : a;
  *c = neg_c ? -b : b;
}

inline double logUnit(double u) {
  constexpr double kLn2Hi = 6.93147180369123816490e-01;  // 32 significant bits
  constexpr double kLn2Lo = 1.90821492927058770002e-10;
  constexpr double kSqrt2 = 1.41421356237309504880;
  const std::uint64_t bits = std::bit_cast<std::uint64_t>(u);
  // The biased exponent as a double without an integer conversion (x86 has no packed one): its
  // 11 bits put under the mantissa of 2⁵², then 2⁵² taken away (exact).
  const double biased = std::bit_cast<double>((bits >> 52) | 0x4330000000000000ULL) - 0x1p52;
  const double m0 = std::bit_cast<double>((bits & 0x000fffffffffffffULL) | 0x3ff0000000000000ULL);  // [1, 2)
  const bool high = m0 > kSqrt2;
  const double m = high ? 0.5 * m0 : m0;
  const double e = (biased - 1023.0) + (high ? 1.0 : 0.0);
  const double s = (m - 1.0) / (m + 1.0), s2 = s * s;
  const double series =
      1.0 + s2 * (1.0 / 3 + s2 * (1.0 / 5 + s2 * (1.0 / 7 + s2 * (1.0 / 9 + s2 * (1.0 / 11 + s2 * (1.0 / 13 +
            s2 * (1.0 / 15 + s2 * (1.0 / 17))))))));
  return e * kLn2Hi + (2.0 * s * series + e * kLn2Lo);
}

}  // namespace rolab
