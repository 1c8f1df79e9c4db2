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
/// The Gaussian that samples become is not the moment fit of the samples but the Laplace fit of
/// the ranges they absorbed: a sample belief keeps its ranges (robot position, corrected range; at
/// most kMaxRangeHistory, the first one the ring's), and at the switch a robust Gauss-Newton
/// (iteratively reweighted by each range's inlier probability) started at the sample mean finds
/// the mode of Π_k p(z_k | b), whose covariance is (Σ_k β_k H_kᵀH_k / σ²)⁻¹. Why: the samples never
/// move, so by the time their fit is small only a handful carry weight (a ring of radius 5 m at 20
/// samples per metre keeps 2 to 20 of its 630, effective size 1 to 4), and the moment fit of a
/// handful is far too small and off-centre (2-D NEES 14 to 35 at the switch with the robot path
/// known, against 2). The sample mean only has to land in the right basin. Without ranges (samples
/// made by BeaconPdf::samples) or when Gauss-Newton fails, the moment fit is used.
///
/// Every range is weighed with the robust likelihood of estimator/range_likelihood.h. For a
/// Gaussian (or a mode) the range's posterior is a two-component mixture, "inlier: EKF update" with
/// probability β and "outlier: no update" with 1 − β; it is reduced to one Gaussian by moment
/// matching (as a probabilistic data association filter does):
///   m' = m + β·Kν,   P' = β·P⁺ + (1 − β)·P + β(1 − β)·(Kν)(Kν)ᵀ,
/// with P⁺ the Joseph-form EKF covariance, ν = z − ||m − p||, S = H P Hᵀ + σ².
///
/// Ownership and sharing: a belief that more than one map holds never changes. update() returns a
/// new one, so particles that share a belief after resampling hold the same
/// shared_ptr<const BeaconPdf> until one of them writes, and then only its own pointer moves
/// (copy-on-write). A belief held by one map only is updated in place (updateInPlace, through
/// BeaconMap::writable): nobody else can see it, and the step allocates nothing for it. Safe to
/// read from many threads at once.
///
/// Sample storage: the positions of a ring's samples are made once per range (RingShape) and
/// shared, read-only, by every particle that places that ring; a particle's belief holds only where
/// it put the ring (centre and turn), which of the ring's samples survive (an index array shared
/// by the beliefs that follow until the next pruning), and their weights (4 bytes per sample of
/// its own, none at all until the first reweighting). A
/// range is weighed in the ring's own frame (the robot's position turned into it once per range),
/// so no sample is ever moved. Why: at first sight every particle needs the whole ring, thousands
/// of samples, and copying them per particle was most of the memory and time of a step.
///
/// Precision: positions (relative to their ring's centre) and weights are stored as float, and a
/// range's inlier density per sample is evaluated in float (core/fast_exp.h expNonPositiveF);
/// the likelihood (the sum of the weights as stored) is taken in double, the inlier mass and the
/// moments of a reweighting in float blocks of 16 samples per lane added up in double
/// (beacon_pdf.cpp, reweigh), so the belief's weights sum to 1 to double rounding and its mean and
/// covariance are those of its samples to about 1e−6 of their spread (below the rounding of the
/// positions themselves); the moments after a pruning and those of withRing() are in double.
/// Why: the sample passes are most of a Monte-Carlo step, and float halves their memory traffic
/// and doubles the lanes of the square root and exp. What it costs: a position is rounded by at
/// most 2⁻²⁴ of its distance from the centre (0.3 µm at 5 m, against sample spacings of mm and
/// σ of cm), a sample's density is relative-accurate to 2.5e−7 + 2⁻²²·(1 + ν²/(2σ²)) +
/// (|ν|/σ²)·2⁻²¹·(z + d) with ν its innovation, z the range and d the sample's distance (the exp,
/// the roundings of the exponent, and those of d and z, which move ν), a weight is rounded to 2⁻²⁴
/// of itself per update; and the inlier density is 0 beyond ν²/(2σ²) > 87 (13.2 σ, where
/// it is below 1.7e−38 of its peak), so without an outlier component a range farther than that
/// from every sample leaves the belief unchanged (with doubles: 37 σ).
#include <cstddef>
#include <cstdint>
#include <memory>
#include <type_traits>
#include <utility>
#include <vector>

#include "core/estimate.h"
#include "core/rng.h"
#include "core/types.h"
#include "estimator/options.h"
#include "estimator/range_likelihood.h"

namespace rolab {

/// Allocator that leaves new elements default-initialized (for double: not written), so that a
/// weight array sized for a pass that writes every entry is not first zeroed.
template <class T>
struct DefaultInitAllocator : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = DefaultInitAllocator<U>;
  };
  DefaultInitAllocator() = default;
  template <class U>
  DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept {}
  template <class U>
  void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>) {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};
/// A belief's own sample weights, in single precision (see BeaconPdf, "Precision").
using SampleWeights = std::vector<float, DefaultInitAllocator<float>>;

/// A ring's sample positions [m, ring frame], made once per range and shared read-only by every
/// belief that places the ring; coordinates in two arrays (the sample loops vectorize over them),
/// in single precision (see BeaconPdf, "Precision"); operator[] gives them back exactly.
struct RingPoints {
  std::vector<float> x, y;
  std::size_t size() const { return x.size(); }
  Vec2 operator[](std::size_t i) const { return {static_cast<double>(x[i]), static_cast<double>(y[i])}; }
  void push_back(const Vec2& p) {
    x.push_back(static_cast<float>(p.x()));
    y.push_back(static_cast<float>(p.y()));
  }
};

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
  /// One range a sample belief has absorbed: robot position [m, world] and corrected range [m].
  struct RangeRecord {
    Vec2 robot = Vec2::Zero();
    double range_m = 0.0;
  };
  /// A sample belief keeps at most this many ranges for its Laplace fit; later ones are not kept
  /// (the fit then knows less than the samples do, which errs on the wide side).
  static constexpr std::size_t kMaxRangeHistory = 256;

  /// Samples with the given weights (normalized here; they must not all be zero).
  /// `cell_variance_m2` is the sampling resolution added to the Gaussian fit (see cov());
  /// `history` the ranges that made these samples (see the file comment), empty if none.
  static Ptr samples(std::vector<WeightedPoint> points, double cell_variance_m2 = 0.0,
                     std::vector<RangeRecord> history = {});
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
  /// The same update written into this belief (samples and Gaussians; a mixture gets a new one),
  /// returning this belief as Update::pdf. Only for a belief nobody else holds (one map's entry,
  /// BeaconMap::writable): then no reader can see the change, and the step allocates nothing.
  Update updateInPlace(const Vec2& robot, double corrected_range_m, const BeaconPdfOptions& o);

  Kind kind() const { return kind_; }
  /// Mean [m] and covariance [m²] of the belief: the weighted sample mean and covariance plus the
  /// cell variance times I for samples; the mixture moments for modes.
  const Vec2& mean() const { return mean_; }
  const Mat2& cov() const { return cov_; }
  /// The samples in the world frame (kSamples, weights summing to 1; empty otherwise), at most
  /// `max_count` of them, evenly strided (sample j·n/max_count), in storage order. Made on call.
  std::vector<WeightedPoint> sampleSet(std::size_t max_count = static_cast<std::size_t>(-1)) const;
  /// Number of samples (kSamples; 0 otherwise).
  std::size_t sampleCount() const;
  /// Bytes this belief owns for its samples (their weights), not counting what it may share with
  /// other beliefs: the ring positions and survivor indices, which visitShared() hands to
  /// `visit(const void* block, std::size_t bytes)` (count each block once).
  std::size_t ownedSampleBytes() const;
  template <class Visit>
  void visitShared(Visit&& visit) const {
    for (const SamplePiece& piece : pieces_) {
      visit(piece.points.get(), piece.points->size() * 2 * sizeof(float));
      if (piece.index) visit(piece.index.get(), piece.index->size() * sizeof(std::uint32_t));
    }
  }
  /// A copy sharing nothing with this one, the ring positions included (RbpfConfig::deep_copy_maps).
  Ptr deepCopy() const;
  /// The modes: one for kGaussian, several (weights summing to 1) for kMixture, none for kSamples.
  std::vector<Gaussian2> modes() const;
  /// A sample or mixture belief after a range that contradicts it (inlier probability < 1/2):
  /// its samples (modes) plus `ring`, a ring of the same kind placed around the robot with that
  /// range (RingShape::placeAt), so that the hypothesis "the earlier ranges were the outliers,
  /// this one is right" has samples (modes) of its own. Why: a ring is all a belief can ever be
  /// about, so a ring started by a multipath range would otherwise only ever settle where later
  /// ranges happen to cross it (on the Blanco replica with 5 % outliers: 3 to 4 m off).
  /// Called on the posterior of that range (this range last in the history). Each sample keeps
  /// the weight of the importance sampler that drew it: Π_i p(z_i | s) over the ranges its own
  /// ring did not come from, times its share of that ring's length (2πr/n), so that two rings'
  /// weights are comparable; a new mode is run through the robust EKF of every earlier range and
  /// weighed by the product of their predictive likelihoods, times 2πr/K. A ring from an outlier
  /// then carries the outlier floor of every earlier range and is pruned at once; a ring from a
  /// true range takes over from one started by an outlier. Returns this belief itself when it is
  /// neither samples nor a mixture, `ring` is of another kind, the history is full, or the union
  /// would exceed 4·ring_max_samples samples (4·kMaxUnionModes modes).
  Ptr withRing(const BeaconPdf& ring, const BeaconPdfOptions& o) const;

  /// Most modes a mixture may reach by withRing().
  static constexpr std::size_t kMaxUnionModes = 1024;

  /// The ranges a sample or mixture belief has absorbed, its ring's first (empty for a Gaussian
  /// and for beliefs made by samples() or mixture() without one).
  const std::vector<RangeRecord>& rangeHistory() const { return history_; }
  /// How many of the latest ranges in a row had inlier probability < 1/2.
  int outlierRun() const { return outlier_run_; }
  double cellVariance() const { return cell_variance_m2_; }

 private:
  friend class RingShape;  // places rings through fromSamples, with their mass
  struct Token {};  // make_shared needs a public constructor; the token keeps it private in effect

 public:
  explicit BeaconPdf(Token) {}

 private:
  static Ptr fromSamples(std::vector<WeightedPoint> points, double cell_variance_m2, std::vector<RangeRecord> history,
                         double log_mass, int outlier_run, const BeaconPdfOptions* switch_options);
  static Ptr fromModes(std::vector<Gaussian2> modes, std::vector<RangeRecord> history, double log_mass,
                       int outlier_run, const BeaconPdfOptions* options);
  /// Samples of one placed ring: world position of sample j = centre + R(turn)·(*points)[index[j]].
  struct SamplePiece {
    std::shared_ptr<const RingPoints> points;  // shared ring positions (ring frame) [m]
    Vec2 centre = Vec2::Zero();                       // [m, world]
    double cos_turn = 1.0, sin_turn = 0.0;
    // The surviving points, ascending; null: all of them. Shared by the beliefs that follow this
    // one until a pruning removes more.
    std::shared_ptr<const std::vector<std::uint32_t>> index;
    SampleWeights weight;  // per survivor, not normalized (see weight_total_); empty: uniform_weight each
    double uniform_weight = 0.0;
    std::size_t size() const { return !weight.empty() ? weight.size() : index ? index->size() : points->size(); }
    /// World position of a ring-frame point, and a world point in the ring frame.
    Vec2 toWorld(const Vec2& q) const {
      return centre + Vec2(cos_turn * q.x() - sin_turn * q.y(), sin_turn * q.x() + cos_turn * q.y());
    }
    Vec2 toRing(const Vec2& w) const {
      const Vec2 d = w - centre;
      return {cos_turn * d.x() + sin_turn * d.y(), -sin_turn * d.x() + cos_turn * d.y()};
    }
  };
 public:
  /// Sums of a piece's (unnormalized) weights w_j and points q_j (ring frame), when the caller
  /// has them: s0 = Σw, s1 = Σw(q − shift), s2 = Σw(q − shift)(q − shift)ᵀ, and min/max w.
  struct PieceSums {
    double s0 = 0.0;
    Vec2 shift = Vec2::Zero();
    Vec2 s1 = Vec2::Zero();
    Mat2 s2 = Mat2::Zero();
    double w_min = 0.0, w_max = 0.0;
  };

 private:
  /// Prunes, normalizes and takes the moments; `sums` (one per piece, optional) spare the pass
  /// over the samples when nothing is to be pruned. `fresh` (one per piece, optional, only with
  /// `sums`): the pieces' weights, in place of their own (which are then overwritten with the
  /// survivors'); the arrays are used as scratch.
  static Ptr fromPieces(std::vector<SamplePiece> pieces, double cell_variance_m2, std::vector<RangeRecord> history,
                        double log_mass, int outlier_run, const BeaconPdfOptions* switch_options,
                        const std::vector<PieceSums>* sums = nullptr, std::vector<SampleWeights>* fresh = nullptr);
  /// Fills this belief as fromPieces() describes (all its sample state is replaced).
  void assignPieces(std::vector<SamplePiece> pieces, double cell_variance_m2, std::vector<RangeRecord> history,
                    double log_mass, int outlier_run, const BeaconPdfOptions* switch_options,
                    const std::vector<PieceSums>* sums, std::vector<SampleWeights>* fresh = nullptr);
  /// The posterior goes into a new belief, or with `target` (this belief, not const) into it.
  Update updateSamples(const Vec2& robot, double z, const BeaconPdfOptions& o, BeaconPdf* target) const;
  Update updateGaussian(const Vec2& robot, double z, const BeaconPdfOptions& o) const;
  Update updateMixture(const Vec2& robot, double z, const BeaconPdfOptions& o) const;
  Ptr withModeRing(const BeaconPdf& ring, const BeaconPdfOptions& o) const;

  Kind kind_ = Kind::kGaussian;
  Vec2 mean_ = Vec2::Zero();
  Mat2 cov_ = Mat2::Zero();
  std::vector<SamplePiece> pieces_;  // kSamples only: one piece per placed ring (two or more after withRing)
  // kSamples: the sum of the stored weights over all pieces (a sample's probability is its weight
  // over this). Stored weights are the previous ones times the range's likelihood over the previous
  // total, so they sum to the last likelihood: bounded, and never rescaled in a pass of their own.
  double weight_total_ = 1.0;
  std::vector<Gaussian2> modes_;  // kMixture only; a Gaussian is mean_ and cov_
  std::vector<RangeRecord> history_;  // kSamples and kMixture only
  // kSamples, kMixture: log of the total weight before normalization (ring length times the
  // marginal likelihood of every later range), to weigh one ring against another.
  double log_mass_ = 0.0;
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
  /// The belief of the ring turned by `turn_rad` and centred at `centre` [m, world frame]. A sample
  /// ring records its range (centre, radius) as the first of its range history. O(1) for samples:
  /// the belief shares this shape's positions (see BeaconPdf, "Sample storage").
  BeaconPdf::Ptr placeAt(const Vec2& centre, double turn_rad = 0.0) const;

 private:
  double radius_m_ = 0.0;
  std::shared_ptr<const RingPoints> points_;  // offsets from the centre (samples), shared by placements
  Vec2 points_mean_ = Vec2::Zero();                  // their equally weighted mean and covariance
  Mat2 points_cov_ = Mat2::Zero();
  std::vector<Gaussian2> modes_;  // offsets from the centre (mixture)
  double cell_variance_m2_ = 0.0;
};

/// Largest eigenvalue of a symmetric 2x2 matrix.
double largestEigenvalue(const Mat2& m);

}  // namespace rolab
