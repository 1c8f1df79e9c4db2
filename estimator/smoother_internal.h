#pragma once
#include <algorithm>
/// @file smoother_internal.h
/// @brief What the batch smoother (smoother.h) and the fixed-lag smoother (smoother_fixed_lag.h)
/// share: the odometry noise of a run of frames, calibration keys, square-root informations and
/// the block-tridiagonal marginals. Internal to the estimator module.
#include <array>
#include <cstdint>
#include <functional>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include <ceres/ceres.h>

#include "core/measurement.h"
#include "core/types.h"
#include "estimator/motion_model.h"
#include "estimator/options.h"
#include "estimator/sensor_bias.h"
#include "estimator/smoother_factors.h"

namespace rolab::smoother_detail {

/// Levenberg–Marquardt's first trust-region radius in both smoothers' solves (Ceres' default is
/// 1e4): large, so the first steps are nearly Gauss–Newton's (why: smoother.cpp, solve()).
inline constexpr double kInitialTrustRegionRadius = 1e10;

/// Throws std::invalid_argument (naming `label`) for options whose problem has no unique answer:
/// the odometry distance scale and the range scale both estimated against unknown beacons. A map
/// scaled by λ with both scales multiplied by λ explains the same data (only their ratio is
/// observable), and the fitted mixture noise shrinks with the map, so the solve runs to a map of
/// zero size (Plaza1: range scale 0.0, 33.7 m path error, no error raised).
void checkObservable(const EstimatorSpec& spec, const std::string& label);

/// U with Uᵀ U = Σ⁻¹ (Σ symmetrized; a tiny diagonal keeps an ill-conditioned Σ invertible).
Mat3 sqrtInformation(const Mat3& cov);

/// Which calibration pair a range uses (sensor_bias.h's rule); nothing: the fixed calibration.
std::optional<CalibrationKey> calibrationKey(const RangeMeasurement& z, RangeCalibrationScope scope);

/// The suffix of a calibration's report name: "" (global), "_uwb", "_beacon7".
std::string keyName(const CalibrationKey& key);

/// Relative pose covariance (in the start frame) of a run of frame pieces under the α-model, in
/// four parts that propagate separately (the propagation is linear in them): the distance part
/// (σ_d² and the sideways floor), the turn part (σ_θ²), the no-odometry walk, and the sideways
/// slip (σ_s = `lateral_per_m` · |d| per frame, across the direction of travel). The smoother
/// scales the distance, turn and slip parts by the variance factors it fits to the data (λ_d, λ_θ,
/// λ_s).
class SegmentNoise {
 public:
  enum Part { kDistance = 0, kTurn = 1, kWalk = 2, kSlip = 3 };
  explicit SegmentNoise(const EkfConfig& ekf, double lateral_per_m = 0.0) : ekf_(ekf), lateral_per_m_(lateral_per_m) {}
  /// Adds `piece`, a share `fraction` of a frame with increment `frame_u` (has_odometry) lasting span_s.
  void add(const Piece& piece, double fraction, bool has_odometry, const Odometry& frame_u, double span_s) {
    if (!has_odometry) {
      const double q2 = std::pow(ekf_.no_odometry_sigma_mps * span_s, 2) * fraction;
      parts_[kWalk](0, 0) += q2;
      parts_[kWalk](1, 1) += q2;
      parts_[kWalk](2, 2) += span_s * span_s * fraction;
      return;
    }
    const Eigen::Vector2d sig = incrementSigma(ekf_.motion, frame_u, ekf_.motion_floor_m, ekf_.motion_floor_rad);
    // Across the direction of travel at the piece's middle, in the start frame.
    const double across = rel_(2) + 0.5 * piece.dth;
    const Vec3 n(-std::sin(across), std::cos(across), 0.0);
    Mat3 F;
    Mat32 G;
    arcPredict(rel_, Odometry{piece.d, piece.dth}, &F, &G);
    for (Mat3& c : parts_) c = F * c * F.transpose();
    parts_[kDistance] += sig(0) * sig(0) * fraction * G.col(0) * G.col(0).transpose();
    parts_[kTurn] += sig(1) * sig(1) * fraction * G.col(1) * G.col(1).transpose();
    // A unicycle's increment noise has rank 2 (no sideways slip); a sideways σ of the distance
    // floor per frame makes the 3x3 information exist, and is the EKF's model as that floor → 0.
    const double lateral2 = ekf_.motion_floor_m * ekf_.motion_floor_m * fraction;
    parts_[kDistance](0, 0) += lateral2;
    parts_[kDistance](1, 1) += lateral2;
    // Sideways slip (a skid-steered or bumped robot moves across its heading without turning):
    // without it a sideways jump can only be explained by a turn, which then rotates everything
    // after it (Plaza1, unknown beacons: the map rotated 0.06 rad about the start by the first
    // manoeuvre's 0.11 m sideways step).
    const double slip = lateral_per_m_ * frame_u.distance_m;  // the frame's σ; a piece carries its share
    parts_[kSlip] += slip * slip * fraction * n * n.transpose();
  }
  /// Adds var [m²] to both position axes (an odometry spike's jump: core/odometry_noise.h); isotropic, so
  /// the later pieces' transitions leave it as it is.
  void addPositionVariance(double var) {
    parts_[kWalk](0, 0) += var;
    parts_[kWalk](1, 1) += var;
  }
  Mat3 cov(double lambda_d = 1.0, double lambda_theta = 1.0, double lambda_slip = 1.0) const {
    return lambda_d * parts_[kDistance] + lambda_theta * parts_[kTurn] + parts_[kWalk] + lambda_slip * parts_[kSlip];
  }
  const std::array<Mat3, 4>& parts() const { return parts_; }

 private:
  EkfConfig ekf_;
  double lateral_per_m_ = 0.0;
  Vec3 rel_ = Vec3::Zero();
  std::array<Mat3, 4> parts_{Mat3::Zero(), Mat3::Zero(), Mat3::Zero(), Mat3::Zero()};
};

/// The marginal covariances H⁻¹ of a problem whose Jacobian J (H = JᵀJ) has the columns of the
/// variable poses first (3 each, in time order) and m other columns after them: each term touches
/// at most two consecutive poses, so the pose block A of H is block tridiagonal and
///   H = [A B; Bᵀ C],  S = C − Bᵀ A⁻¹ B,  H⁻¹ = [A⁻¹ + X S⁻¹ Xᵀ, −X S⁻¹; ·, S⁻¹],  X = A⁻¹ B.
/// A⁻¹'s diagonal and first off-diagonal blocks come from the block LDLᵀ of A and a backward pass
/// (the Rauch–Tung–Striebel recursion); X from the same factorization. O(poses · m²) time and
/// memory, where ceres::Covariance's sparse QR took 20–30 s on Plaza1's 9 658 poses.
struct Marginals {
  bool ok = false;
  int np = 0, m = 0;
  std::vector<Mat3> pose;  // Σ(k, k)
  std::vector<Mat3> next;  // Σ(k, k + 1)
  MatX pose_other;         // Σ_AC, 3·np × m
  MatX other;              // Σ_CC, m × m
};

Marginals marginalsOf(const ceres::CRSMatrix& J, int np, int m);

/// A dense linear prior ½‖U Δ + e‖² over parameter blocks of ambient sizes `sizes`: Δ the stacked
/// differences of the blocks to `mean`, the third entry (a heading [rad]) of an `angular` block
/// wrapped. The fixed-lag smoother's marginalization prior (smoother_fixed_lag.h).
class DenseLinearPrior final : public ceres::CostFunction {
 public:
  DenseLinearPrior(std::vector<int> sizes, std::vector<bool> angular, Eigen::VectorXd mean, MatX U, Eigen::VectorXd e);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  std::vector<int> sizes_;
  std::vector<bool> angular_;
  Eigen::VectorXd mean_;
  MatX U_;
  Eigen::VectorXd e_;
};

/// The robot range z of a frame that spans `span` [s] from `t_prev` with increment u: the pieces
/// `run` since the anchor (whose noise is `noise`), plus the share of u up to z's time (as
/// stepThroughFrame places ranges inside a frame). Written once for the batch's and the window's
/// range records (`Range`: fields anchor, pieces, pos_cov, z, beacon, key).
template <class Range, class Anchor>
Range anchoredRange(Anchor anchor, const std::vector<Piece>& run, const SegmentNoise& noise,
                                    const RangeMeasurement& z, const Odometry& u, bool has_odometry, double t_prev,
                                    double span, RangeCalibrationScope scope) {
  const double frac = span > 0.0 ? std::clamp((z.time_s - t_prev) / span, 0.0, 1.0) : 1.0;
  Range r;
  r.anchor = anchor;
  r.pieces = run;
  const Piece part{u.distance_m * frac, u.dtheta_rad * frac, span * frac};
  r.pieces.push_back(part);
  SegmentNoise partial = noise;
  partial.add(part, frac, has_odometry, u, span);
  r.pos_cov = partial.cov().topLeftCorner<2, 2>();
  r.z = z.range_m;
  r.beacon = z.to;
  r.key = calibrationKey(z, scope);
  return r;
}

/// What marginalizeBlock added: the prior's residual block (null when none), its rank and width
/// (tangent size of the separator) and the separator's blocks.
struct MarginalizedPrior {
  ceres::ResidualBlockId id = nullptr;
  int rows = 0;
  int columns = 0;
  std::vector<double*> blocks;
  std::vector<ceres::ResidualBlockId> removed;  ///< the terms it replaced (gone from the problem)
};

/// Removes `block` and every term touching it from `problem` (built with enable_fast_removal),
/// replacing those terms by their Gauss–Newton linearization at the current values with `block`
/// eliminated (the Schur complement of the information onto the separator: the other variable
/// blocks of those terms; robust weights applied as the solver does): one DenseLinearPrior over
/// the separator, whose gradient and curvature at the current values are those of the removed
/// terms minimized over `block`. For a linear problem the solution over the remaining blocks is
/// unchanged. `angular(b)`: the block b is a pose (x, y, θ) whose θ differences wrap.
/// `order(id)`, when given, ranks the terms (e.g. by when they were added): Ceres hands a block's
/// terms back in the order of a hash set of their addresses, which changes from run to run, and
/// the order of the terms is the order of the sums that form the prior, so without a rank the same
/// run could end in different last digits.
MarginalizedPrior marginalizeBlock(ceres::Problem& problem, double* block, const std::function<bool(const double*)>& angular,
                                   const std::function<std::uint64_t(ceres::ResidualBlockId)>& order = {});

}  // namespace rolab::smoother_detail
