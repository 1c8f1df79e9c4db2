#pragma once
/// @file beacon_pdf.h
/// @brief One particle's belief about one beacon's position (Blanco et al., ICRA 2008), in the
/// representation its uncertainty calls for:
///  - samples: weighted points; created on a thick ring around the robot at first sight, later
///    ranges only reweight them (w_i ∝ w_i·p(z | s_i)), negligible ones are pruned;
///  - Gaussian: mean and covariance, updated by an EKF;
///  - mixture (sum of Gaussians): a ring of Gaussians at first sight, one EKF per mode, mode
///    weights from their innovations (w_k ∝ w_k·p(z | mode k)), pruning and merging of modes.
/// Samples and mixtures become one Gaussian once the largest std of their Gaussian fit is below
/// BeaconPdfOptions::gaussian_std_m (a mixture also when one mode is left).
///
/// Every range is weighed with the robust likelihood of estimator/range_likelihood.h. For a
/// Gaussian (or a mode) the range's posterior is a two-component mixture, "inlier: EKF update" with
/// probability β and "outlier: no update" with 1 − β; it is reduced to one Gaussian by moment
/// matching (as a probabilistic data association filter does):
///   m' = m + β·Kν,   P' = β·P⁺ + (1 − β)·P + β(1 − β)·(Kν)(Kν)ᵀ,
/// with P⁺ the Joseph-form EKF covariance, ν = z − ||m − p||, S = H P Hᵀ + σ².
///
/// Ownership and sharing: a BeaconPdf never changes after it is made (all members const in
/// effect). update() returns a new one, so particles that share a belief after resampling hold the
/// same shared_ptr<const BeaconPdf> until one of them writes, and then only its own pointer moves
/// (copy-on-write). Safe to read from many threads at once.
#include <cstdint>
#include <memory>
#include <vector>

#include "core/config.h"
#include "core/estimate.h"
#include "core/rng.h"
#include "core/types.h"
#include "estimator/range_likelihood.h"

namespace rolab {

/// What every beacon belief needs to know, taken once from the configs.
struct BeaconPdfOptions {
  double sigma_m = 0.1;                ///< [m] σ of a corrected range, > 0
  RobustRangeLikelihood likelihood;    ///< outlier mixture
  double ring_samples_per_m = 10.0;    ///< [1/m] samples per metre of ring circumference
  int ring_max_samples = 4000;         ///< cap on one ring's samples
  double sog_spacing_sigmas = 2.0;     ///< mixture ring: mode spacing in σ
  double negligible_weight = 1e-5;     ///< prune below this fraction of the largest weight
  double gaussian_std_m = 0.3;         ///< [m] switch to one Gaussian below this fitted std
  double merge_mahalanobis = 0.5;      ///< merge modes closer than this

  static BeaconPdfOptions from(const EkfConfig& shared, const RbpfConfig& rbpf);
};

class BeaconPdf : public std::enable_shared_from_this<BeaconPdf> {
 public:
  enum class Kind : std::uint8_t { kSamples, kGaussian, kMixture };
  using Ptr = std::shared_ptr<const BeaconPdf>;

  /// Fewest samples on a ring, however small it is [count].
  static constexpr int kMinRingSamples = 16;
  /// Fewest modes on a mixture ring.
  static constexpr int kMinRingModes = 4;
  /// Mixtures with more modes than this are pruned but not searched for merges (the search is
  /// quadratic; right after insertion the modes are well apart anyway).
  static constexpr int kMaxModesToMerge = 64;

  /// First sight as samples: RingShape::ofSamples(radius_m, o, rng).placeAt(centre).
  static Ptr ringOfSamples(const Vec2& centre, double radius_m, const BeaconPdfOptions& o, Rng& rng);
  /// First sight as a mixture: RingShape::ofGaussians(radius_m, o).placeAt(centre).
  static Ptr ringOfGaussians(const Vec2& centre, double radius_m, const BeaconPdfOptions& o);
  /// A Gaussian belief (cov may be zero: a surveyed beacon the updates leave where it is).
  static Ptr gaussian(const Vec2& mean, const Mat2& cov);
  /// Samples with the given weights (normalized here; they must not all be zero).
  /// `cell_variance_m2` is the sampling resolution added to the Gaussian fit (see cov()).
  static Ptr samples(std::vector<WeightedPoint> points, double cell_variance_m2 = 0.0);
  /// A mixture with the given modes (weights normalized here).
  static Ptr mixture(std::vector<Gaussian2> modes);

  struct Update {
    Ptr pdf;                          ///< the posterior (this belief itself when nothing changed)
    double likelihood = 0.0;          ///< [1/m] p(z | robot, belief): the belief integrated out
    double inlier_probability = 0.0;  ///< posterior probability that z was no outlier
  };
  /// Bayes update with one corrected range z [m] measured from robot position `robot` [m]:
  /// likelihood = Σ_i w_i·p(z | ||s_i − robot||, σ²) for samples, Σ_k w_k·p(z | h_k, S_k) for
  /// Gaussians and mixtures, each p the robust likelihood. If the likelihood underflows to zero
  /// (possible only without an outlier component) the belief is returned unchanged.
  Update update(const Vec2& robot, double corrected_range_m, const BeaconPdfOptions& o) const;

  Kind kind() const { return kind_; }
  /// Mean [m] and covariance [m²] of the belief: the weighted sample mean and covariance plus the
  /// cell variance times I for samples; the mixture moments for modes.
  const Vec2& mean() const { return mean_; }
  const Mat2& cov() const { return cov_; }
  /// The samples (kSamples, weights summing to 1; empty otherwise).
  const std::vector<WeightedPoint>& sampleSet() const { return samples_; }
  /// The modes: one for kGaussian, several (weights summing to 1) for kMixture, none for kSamples.
  std::vector<Gaussian2> modes() const;
  /// How many of the latest ranges in a row had inlier probability < 1/2.
  int outlierRun() const { return outlier_run_; }
  double cellVariance() const { return cell_variance_m2_; }

 private:
  struct Token {};  // make_shared needs a public constructor; the token keeps it private in effect

 public:
  explicit BeaconPdf(Token) {}

 private:
  static Ptr fromSamples(std::vector<WeightedPoint> points, double cell_variance_m2, int outlier_run,
                         const BeaconPdfOptions* switch_options);
  static Ptr fromModes(std::vector<Gaussian2> modes, int outlier_run, const BeaconPdfOptions* options);
  Update updateSamples(const Vec2& robot, double z, const BeaconPdfOptions& o) const;
  Update updateGaussian(const Vec2& robot, double z, const BeaconPdfOptions& o) const;
  Update updateMixture(const Vec2& robot, double z, const BeaconPdfOptions& o) const;

  Kind kind_ = Kind::kGaussian;
  Vec2 mean_ = Vec2::Zero();
  Mat2 cov_ = Mat2::Zero();
  std::vector<WeightedPoint> samples_;
  std::vector<Gaussian2> modes_;  // kMixture only; a Gaussian is mean_ and cov_
  double cell_variance_m2_ = 0.0;
  int outlier_run_ = 0;
};

/// The shape of a first-sight ring relative to its centre, made once per range and placed around
/// each particle's own position, turned by an angle of the particle's own. The trigonometry and
/// draws of a ring are paid once instead of once per particle; the turn keeps the particles' rings
/// independent in where their samples (or modes) fall along the ring, so that the discretization
/// errors of the rings average out over the particles instead of adding up.
class RingShape {
 public:
  /// n = clamp(ceil(2π·r·ring_samples_per_m), kMinRingSamples, ring_max_samples) equally weighted
  /// samples at angle 2π(i + U_i)/n (stratified, U_i uniform in [0, 1)) and distance
  /// |r + σ·N(0, 1)| [m]. (The exact posterior of a flat prior also carries a factor ρ/r across the
  /// ring's thickness; at r ≫ σ it is ignored.) Each sample stands for an arc cell of length
  /// s = 2πr/n: its variance s²/12 is the cell variance of the belief (BeaconPdf::cov()).
  static RingShape ofSamples(double radius_m, const BeaconPdfOptions& o, Rng& rng);
  /// K = max(kMinRingModes, ceil(2πr / (sog_spacing_sigmas·σ))) equally weighted modes at angles
  /// 2πk/K on the circle of radius r, each with std σ across the ring and s/2 along it
  /// (s = 2πr/K, the actual spacing).
  static RingShape ofGaussians(double radius_m, const BeaconPdfOptions& o);
  /// The belief of the ring turned by `turn_rad` and centred at `centre` [m, world frame].
  BeaconPdf::Ptr placeAt(const Vec2& centre, double turn_rad = 0.0) const;

 private:
  std::vector<WeightedPoint> points_;  // offsets from the centre (samples)
  std::vector<Gaussian2> modes_;       // offsets from the centre (mixture)
  double cell_variance_m2_ = 0.0;
};

/// Largest eigenvalue of a symmetric 2x2 matrix.
double largestEigenvalue(const Mat2& m);

}  // namespace rolab
