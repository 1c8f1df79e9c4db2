#include "estimator/smoother.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <cstdlib>
#include <set>

#include <Eigen/Cholesky>
#include <ceres/ceres.h>

#include "core/format.h"
#include "estimator/beacon_grid.h"
#include "estimator/ceres_loss.h"
#include "estimator/ekf_slam.h"
#include "estimator/motion_model.h"
#include "estimator/range_model.h"
#include "estimator/registry.h"
#include "estimator/robust_loss.h"
#include "estimator/sensor_bias.h"
#include "estimator/smoother_factors.h"
#include "estimator/smoother_internal.h"

namespace rolab {
namespace {

using namespace smoother_detail;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// A beacon with more than this share of its ranges beyond the loss's bend is placed again.
constexpr double kMisplacedShare = 0.3;

double nowMs() {
  using namespace std::chrono;
  return duration<double, std::milli>(steady_clock::now().time_since_epoch()).count();
}

}  // namespace

// Shared with the fixed-lag smoother (smoother_internal.h).
namespace smoother_detail {

/// U with Uᵀ U = Σ⁻¹ (Σ symmetrized; a tiny diagonal keeps an ill-conditioned Σ invertible).
Mat3 sqrtInformation(const Mat3& cov) {
  Mat3 S = 0.5 * (cov + cov.transpose());
  S.diagonal().array() += 1e-12 * std::max(1.0, S.diagonal().maxCoeff());
  const Mat3 info = S.inverse();
  return Eigen::LLT<Mat3>(0.5 * (info + info.transpose())).matrixU();
}

/// Which calibration pair a range uses (sensor_bias.h's rule); nothing: the fixed calibration.
std::optional<CalibrationKey> calibrationKey(const RangeMeasurement& z, RangeCalibrationScope scope) {
  switch (scope) {
    case RangeCalibrationScope::kGlobal: return CalibrationKey::global();
    case RangeCalibrationScope::kSensor: return CalibrationKey::ofSensor(z.sensor);
    case RangeCalibrationScope::kBeacon:
      if (z.link == LinkKind::kBeaconToBeacon) return std::nullopt;
      return CalibrationKey::ofBeacon(z.to);
  }
  return std::nullopt;
}

std::string keyName(const CalibrationKey& key) {
  switch (key.scope) {
    case RangeCalibrationScope::kGlobal: return "";
    case RangeCalibrationScope::kSensor: {
      std::string name = "_";
      name += toString(key.sensor);
      return name;
    }
    case RangeCalibrationScope::kBeacon: return "_beacon" + std::to_string(key.beacon.value);
  }
  return "";
}

}  // namespace smoother_detail

namespace {


// ------------------------------------------------------------------ problem structure ----

/// A robot range, placed on the timeline.
struct RangeTerm {
  int anchor = 0;              // pose unknown before the range
  std::vector<Piece> pieces;   // odometry from the anchor to the range's time
  Mat2 pos_cov = Mat2::Zero(); // odometry position covariance over the pieces (anchor frame)
  double z = 0.0;
  BeaconId beacon;
  std::optional<CalibrationKey> key;
};
struct BeaconTerm {
  BeaconId a, b;
  double z = 0.0;
  std::optional<CalibrationKey> key;
};
struct OdometryTerm {
  int a = 0, b = 0;
  std::vector<Piece> pieces;
  std::array<Mat3, 4> parts;  // SegmentNoise's parts
};


// -------------------------------------------------------------------------- the solver ----

/// One solve's values (the unknowns, in Ceres' parameter blocks) and its results.
struct Solution {
  std::vector<std::array<double, 3>> poses;         // per pose unknown
  std::map<BeaconId, std::array<double, 2>> beacons;
  std::map<CalibrationKey, std::array<double, 2>> cal;
  std::array<double, 2> fixed_cal{1.0, 0.0};
  double drift = 0.0;
  double k = 1.0;
  double cost = kNaN;          // 2 × Ceres cost
  double initial_cost = kNaN;
  double expected_cost = kNaN;
  int iterations = 0;
  bool converged = false;
  int outliers = 0;
  std::string message;
  std::vector<double> range_residuals_m;  // robot and b2b, at the end
  std::vector<Mat3> pose_cov;             // per pose unknown (NaN when not computed)
  std::map<BeaconId, Mat2> beacon_cov;
  bool cov_ok = false;
  // Variance components (see solve) of the odometry's distance, turn and slip parts.
  std::array<double, 3> odo_num{0.0, 0.0, 0.0}, odo_den{0.0, 0.0, 0.0};
  std::vector<double> odo_stat;  // per odometry term its squared w-statistic eᵀe / tr(R) (see solveWithNoise)
  std::map<BeaconId, std::pair<int, int>> beacon_outliers;     // robot ranges beyond the bend, and all
  std::map<CalibrationKey, std::array<double, 2>> cal_sigma;   // σ of (scale, offset), from the marginals
  double drift_sigma = kNaN, k_sigma = kNaN;
};

/// Everything the solves share: the timeline and the terms on it.
struct Layout {
  std::vector<double> times;        // per pose unknown
  std::vector<int> unknown_of_pose; // per pose (0 = start, i = after frame i): its unknown, or -1
  std::vector<std::size_t> pose_of_unknown;
  std::vector<int> anchor_of_pose;  // per pose: the unknown at or before it
  std::vector<std::vector<Piece>> pieces_from_anchor;  // per pose: odometry from its anchor to it
  std::vector<Mat3> cov_from_anchor;                    // per pose: its covariance in the anchor frame
  std::vector<OdometryTerm> odometry;
  std::vector<RangeTerm> ranges;
  std::vector<BeaconTerm> beacon_ranges;
  std::set<CalibrationKey> keys;
  std::set<BeaconId> ranged;         // beacons with robot ranges
  double max_range_m = 0.0;
  int ignored = 0;
};

Layout layoutOf(const FrameLog& frames, const EstimatorInit& init, const EstimatorSpec& spec) {
  const SmootherOptions& o = spec.smoother;
  Layout L;
  const std::size_t n = frames.size();
  L.unknown_of_pose.assign(n + 1, -1);
  L.anchor_of_pose.assign(n + 1, 0);
  L.pieces_from_anchor.resize(n + 1);
  L.cov_from_anchor.assign(n + 1, Mat3::Zero());
  L.unknown_of_pose[0] = 0;
  L.pose_of_unknown.push_back(0);
  L.times.push_back(init.time_s);
  const bool every_frame = !(o.keyframe_distance_m > 0.0) && !(o.keyframe_turn_rad > 0.0);
  int anchor = 0;
  std::vector<Piece> run;   // pieces since the anchor
  // The slip part exists where it is fitted: held at its nominal it would be a guess in every
  // solution, and the fixed-lag smoother, which fits no noise, has none.
  const double slip_per_m = o.estimate_odometry_noise ? o.lateral_slip_per_m : 0.0;
  SegmentNoise noise(spec.ekf, slip_per_m);
  double travelled = 0.0, turned = 0.0;
  double t_prev = init.time_s;
  // Single-frame odometry spikes (core/odometry_noise.h), the filters' rule: the spiked frame's term gets
  // the jump as position variance (the walk part, which no variance factor scales).
  OdometrySpikeCheck spikes(spec.ekf.spike_sigmas, spec.ekf.motion, spec.ekf.motion_floor_m, spec.ekf.motion_floor_rad);
  for (std::size_t i = 0; i < n; ++i) {
    const Frame& f = frames[i];
    const double span = f.time_s - t_prev;
    const Odometry u = f.has_odometry ? f.odometry : Odometry{};
    if (const double spike = spikes.observe(f.has_odometry ? &f.odometry : nullptr, span); spike > 0.0) {
      if (!run.empty()) {
        noise.addPositionVariance(spike);
      } else if (!L.odometry.empty()) {
        L.odometry.back().parts[SegmentNoise::kWalk](0, 0) += spike;
        L.odometry.back().parts[SegmentNoise::kWalk](1, 1) += spike;
      }
    }
    // Ranges of this frame, each at its own time inside the frame (as stepThroughFrame places them).
    for (const RangeMeasurement& z : f.ranges) {
      if (!std::isfinite(z.range_m) || z.range_m < 0.0 || z.from == z.to) {
        ++L.ignored;
        continue;
      }
      if (z.link == LinkKind::kBeaconToBeacon) {
        if (!o.beacon_to_beacon) {
          ++L.ignored;
          continue;
        }
        L.beacon_ranges.push_back({z.from, z.to, z.range_m, calibrationKey(z, o.range_calibration_per)});
      } else {
        if (z.from != init.robot_radio) {
          ++L.ignored;
          continue;
        }
        RangeTerm r = anchoredRange<RangeTerm>(anchor, run, noise, z, u, f.has_odometry, t_prev, span, o.range_calibration_per);
        L.ranges.push_back(std::move(r));
        L.ranged.insert(z.to);
      }
      L.max_range_m = std::max(L.max_range_m, z.range_m);
      if (auto key = calibrationKey(z, o.range_calibration_per)) L.keys.insert(*key);
    }
    const Piece whole{u.distance_m, u.dtheta_rad, span};
    run.push_back(whole);
    noise.add(whole, 1.0, f.has_odometry, u, span);
    travelled += std::abs(u.distance_m);
    turned += std::abs(u.dtheta_rad);
    const bool last = i + 1 == n;
    const bool key = every_frame || last || (o.keyframe_distance_m > 0.0 && travelled >= o.keyframe_distance_m) ||
                     (o.keyframe_turn_rad > 0.0 && turned >= o.keyframe_turn_rad);
    const std::size_t pose = i + 1;
    if (key) {
      const int next = static_cast<int>(L.times.size());
      L.times.push_back(f.time_s);
      L.odometry.push_back({anchor, next, run, noise.parts()});
      L.unknown_of_pose[pose] = next;
      L.pose_of_unknown.push_back(pose);
      L.anchor_of_pose[pose] = next;
      anchor = next;
      run.clear();
      noise = SegmentNoise(spec.ekf, slip_per_m);
      travelled = turned = 0.0;
    } else {
      L.anchor_of_pose[pose] = anchor;
      L.pieces_from_anchor[pose] = run;
      L.cov_from_anchor[pose] = noise.cov();
    }
    t_prev = f.time_s;
  }
  return L;
}

}  // namespace

// Shared with the fixed-lag smoother (smoother_internal.h).
namespace smoother_detail {

Marginals marginalsOf(const ceres::CRSMatrix& J, int np, int m) {
  Marginals out;
  out.np = np;
  out.m = m;
  const int na = 3 * np;
  std::vector<Mat3> D(static_cast<std::size_t>(np), Mat3::Zero()), E(static_cast<std::size_t>(std::max(np - 1, 0)), Mat3::Zero());
  MatX B = MatX::Zero(na, m), C = MatX::Zero(m, m);
  for (int row = 0; row < J.num_rows; ++row) {
    const int begin = J.rows[static_cast<std::size_t>(row)], end = J.rows[static_cast<std::size_t>(row) + 1];
    for (int u = begin; u < end; ++u) {
      const int cu = J.cols[static_cast<std::size_t>(u)];
      const double vu = J.values[static_cast<std::size_t>(u)];
      for (int w = begin; w < end; ++w) {
        const int cw = J.cols[static_cast<std::size_t>(w)];
        const double h = vu * J.values[static_cast<std::size_t>(w)];
        if (cu < na && cw < na) {
          const int pu = cu / 3, pw = cw / 3;
          if (pu == pw) {
            D[static_cast<std::size_t>(pu)](cu % 3, cw % 3) += h;
          } else if (pw == pu + 1) {
            E[static_cast<std::size_t>(pu)](cu % 3, cw % 3) += h;
          } else if (pu != pw + 1) {
            return out;  // not block tridiagonal
          }
        } else if (cu < na) {
          B(cu, cw - na) += h;
        } else if (cw >= na) {
          C(cu - na, cw - na) += h;
        }
      }
    }
  }
  // Forward: Λ_k = D_k − E_{k−1}ᵀ Λ_{k−1}⁻¹ E_{k−1}; Y = L⁻¹ B.
  std::vector<Mat3> Li(static_cast<std::size_t>(np));
  MatX Y = B;
  for (int k = 0; k < np; ++k) {
    const std::size_t uk = static_cast<std::size_t>(k);
    Mat3 Lk = D[uk];
    if (k > 0) {
      const Mat3 T = E[uk - 1].transpose() * Li[uk - 1];
      Lk -= T * E[uk - 1];
      if (m > 0) Y.middleRows<3>(3 * k) -= T * Y.middleRows<3>(3 * (k - 1));
    }
    Eigen::LLT<Mat3> llt(0.5 * (Lk + Lk.transpose()));
    if (llt.info() != Eigen::Success) return out;
    Li[uk] = llt.solve(Mat3::Identity());
  }
  // Backward: X = A⁻¹ B, and A⁻¹'s blocks.
  MatX X = MatX::Zero(na, m);
  std::vector<Mat3> Ad(static_cast<std::size_t>(np)), An(static_cast<std::size_t>(std::max(np - 1, 0)));
  for (int k = np - 1; k >= 0; --k) {
    const std::size_t uk = static_cast<std::size_t>(k);
    if (m > 0) {
      if (k == np - 1) {
        X.middleRows<3>(3 * k) = Li[uk] * Y.middleRows<3>(3 * k);
      } else {
        X.middleRows<3>(3 * k) = Li[uk] * (Y.middleRows<3>(3 * k) - E[uk] * X.middleRows<3>(3 * (k + 1)));
      }
    }
    if (k == np - 1) {
      Ad[uk] = Li[uk];
    } else {
      const Mat3 G = Li[uk] * E[uk];
      An[uk] = -G * Ad[uk + 1];
      Ad[uk] = Li[uk] - An[uk] * G.transpose();
    }
  }
  MatX Si = MatX::Zero(m, m);
  if (m > 0) {
    const MatX S = C - B.transpose() * X;
    Eigen::LLT<MatX> llt(0.5 * (S + S.transpose()));
    if (llt.info() != Eigen::Success) return out;
    Si = llt.solve(MatX::Identity(m, m));
  }
  out.pose.resize(static_cast<std::size_t>(np));
  out.next.resize(static_cast<std::size_t>(std::max(np - 1, 0)));
  const MatX XS = m > 0 ? MatX(X * Si) : MatX::Zero(na, 0);
  for (int k = 0; k < np; ++k) {
    const std::size_t uk = static_cast<std::size_t>(k);
    out.pose[uk] = Ad[uk];
    if (k + 1 < np) out.next[uk] = An[uk];
    if (m > 0) {
      out.pose[uk] += XS.middleRows<3>(3 * k) * X.middleRows<3>(3 * k).transpose();
      if (k + 1 < np) out.next[uk] += XS.middleRows<3>(3 * k) * X.middleRows<3>(3 * (k + 1)).transpose();
    }
  }
  out.pose_other = -XS;
  out.other = Si;
  out.ok = true;
  return out;
}

}  // namespace smoother_detail

namespace {


/// The EM fit of (σ, ε) of a Gaussian + uniform-on-[0, R] mixture to residuals r [m].
std::pair<double, double> fitRangeNoise(const std::vector<double>& r, double sigma, double share, double R) {
  if (r.size() < 10) return {sigma, share};
  const double uniform = 1.0 / R;
  for (int it = 0; it < 200; ++it) {
    double w_sum = 0.0, w_r2 = 0.0;
    for (double e : r) {
      const double g = (1.0 - share) * std::exp(-0.5 * e * e / (sigma * sigma)) / (std::sqrt(2.0 * M_PI) * sigma);
      const double w = g / (g + share * uniform);
      w_sum += w;
      w_r2 += w * e * e;
    }
    const double sigma_new = std::max(1e-3, std::sqrt(w_r2 / std::max(w_sum, 1.0)));
    // The share stays inside (0.1 %, 50 %): beyond half the ranges the "outliers" are the model.
    const double share_new = std::clamp(1.0 - w_sum / static_cast<double>(r.size()), 1e-3, 0.5);
    const bool settled = std::abs(sigma_new - sigma) < 1e-6 * sigma && std::abs(share_new - share) < 1e-6;
    sigma = sigma_new;
    share = share_new;
    if (settled) break;
  }
  return {sigma, share};
}

// The largest slip factor: 10 × the nominal 0.1 m/m is a third of the distance driven sideways,
// beyond any wheeled robot. Without a bound the slip soaks up whatever else misfits (Plaza1 with the
// range scale states off: λ_s 34, the path 9.7 m off; 5 % outlier ranges without a robust loss:
// λ_s 3 500, 8.3 m), and at the bound the run says so.
constexpr double kSlipMaxFactor = 10.0;

struct Noise {
  double sigma_m;
  double share;
  double outlier_range_m;
  double lambda_d = 1.0;      // variance factor of the odometry's distance part
  double lambda_theta = 1.0;  // ... of its turn part
  double lambda_slip = 1.0;   // ... and of its sideways slip part (0: dropped)
  bool slip_tested = false;   // whether the data were asked if they want the slip part
  std::vector<double> odo_mult = {};  // per odometry term a covariance multiplier (data snooping); empty: all 1
  /// The factor of variance component c (0 distance, 1 turn, 2 slip) and the SegmentNoise part it scales.
  double& lambda(int c) { return c == 0 ? lambda_d : c == 1 ? lambda_theta : lambda_slip; }
  double lambda(int c) const { return c == 0 ? lambda_d : c == 1 ? lambda_theta : lambda_slip; }
  static int partOf(int c) { return c == 0 ? SegmentNoise::kDistance : c == 1 ? SegmentNoise::kTurn : SegmentNoise::kSlip; }
};

/// H⁻¹ restricted to the columns `cols` of a Jacobian laid out as Marginals says (pose columns
/// first). Only pose pairs at most one apart are available, which is all one term touches.
MatX inverseOn(const Marginals& M, const std::vector<int>& cols) {
  const int na = 3 * M.np;
  const int n = static_cast<int>(cols.size());
  MatX out(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const int a = cols[static_cast<std::size_t>(i)], b = cols[static_cast<std::size_t>(j)];
      double v = 0.0;
      if (a < na && b < na) {
        const int pa = a / 3, pb = b / 3;
        if (pa == pb) {
          v = M.pose[static_cast<std::size_t>(pa)](a % 3, b % 3);
        } else if (pb == pa + 1) {
          v = M.next[static_cast<std::size_t>(pa)](a % 3, b % 3);
        } else if (pa == pb + 1) {
          v = M.next[static_cast<std::size_t>(pb)](b % 3, a % 3);
        }
      } else if (a < na) {
        v = M.pose_other(a, b - na);
      } else if (b < na) {
        v = M.pose_other(b, a - na);
      } else {
        v = M.other(a - na, b - na);
      }
      out(i, j) = v;
    }
  }
  return out;
}

/// Builds the problem on `s`'s values, solves it in place and fills the costs and residuals.
void solve(Solution& s, const Layout& L, const EstimatorInit& init, const EstimatorSpec& spec,
           const Noise& noise, bool beacons_known, bool with_covariance, bool minimize = true) {
  const SmootherOptions& o = spec.smoother;
  ceres::Problem::Options popt;
  popt.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  popt.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  popt.manifold_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(popt);
  for (auto& p : s.poses) problem.AddParameterBlock(p.data(), 3);
  problem.AddParameterBlock(&s.drift, 1);
  problem.AddParameterBlock(&s.k, 1);
  if (!o.estimate_heading_drift) problem.SetParameterBlockConstant(&s.drift);
  if (!o.distanceScale(beacons_known)) problem.SetParameterBlockConstant(&s.k);
  problem.AddParameterBlock(s.fixed_cal.data(), 2);
  problem.SetParameterBlockConstant(s.fixed_cal.data());
  double expected = 0.0;  // E[Σ ρ] at the truth
  int estimated = 0;      // parameters estimated
  const RangeCalibration& c0 = spec.ekf.range;
  for (auto& [key, v] : s.cal) {
    problem.AddParameterBlock(v.data(), 2);
    if (!o.estimate_range_scale && !o.estimate_range_offset) {
      problem.SetParameterBlockConstant(v.data());
      continue;
    }
    if (!o.estimate_range_scale || !o.estimate_range_offset)
      problem.SetManifold(v.data(), new ceres::SubsetManifold(2, {o.estimate_range_scale ? 1 : 0}));
    using Prior = DiagonalPrior<2>;
    auto* prior = new Prior{{c0.scale, c0.offset_m}, {1.0 / o.range_scale_sigma, 1.0 / o.range_offset_sigma_m}};
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<Prior, 2, 2>(prior), nullptr, v.data());
    expected += (o.estimate_range_scale ? 1 : 0) + (o.estimate_range_offset ? 1 : 0);
    estimated += (o.estimate_range_scale ? 1 : 0) + (o.estimate_range_offset ? 1 : 0);
  }
  if (o.estimate_heading_drift) {
    auto* prior = new DiagonalPrior<1>{{0.0}, {1.0 / o.heading_drift_sigma_radps}};
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<DiagonalPrior<1>, 1, 1>(prior), nullptr, &s.drift);
    expected += 1;
    ++estimated;
  }
  if (o.distanceScale(beacons_known)) {
    auto* prior = new DiagonalPrior<1>{{1.0}, {1.0 / o.distance_scale_sigma}};
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<DiagonalPrior<1>, 1, 1>(prior), nullptr, &s.k);
    expected += 1;
    ++estimated;
  }
  std::set<BeaconId> fixed;
  for (const KnownBeacon& b : init.known_beacons) fixed.insert(b.id);
  for (auto& [id, v] : s.beacons) {
    problem.AddParameterBlock(v.data(), 2);
    if (fixed.contains(id)) {
      problem.SetParameterBlockConstant(v.data());
    } else {
      estimated += 2;
    }
  }
  estimated += 3 * static_cast<int>(s.poses.size());
  if (beacons_known) {
    Mat3 P0 = init.initial_cov;
    P0(0, 0) += spec.ekf.initial_sigma_xy_m * spec.ekf.initial_sigma_xy_m;
    P0(1, 1) += spec.ekf.initial_sigma_xy_m * spec.ekf.initial_sigma_xy_m;
    P0(2, 2) += spec.ekf.initial_sigma_theta_rad * spec.ekf.initial_sigma_theta_rad;
    auto* prior = new PosePrior{Vec3(init.initial_pose.x, init.initial_pose.y, init.initial_pose.theta), sqrtInformation(P0)};
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PosePrior, 3, 3>(prior), nullptr, s.poses[0].data());
    expected += 3;
  } else {
    // The first pose defines the map frame.
    problem.SetParameterBlockConstant(s.poses[0].data());
    estimated -= 3;
  }
  std::vector<Mat3> odometry_u;
  std::vector<ceres::ResidualBlockId> odometry_blocks;
  for (const OdometryTerm& t : L.odometry) {
    const double mult = noise.odo_mult.empty() ? 1.0 : noise.odo_mult[odometry_u.size()];
    const Mat3 U = sqrtInformation(mult * (noise.lambda_d * t.parts[SegmentNoise::kDistance] + noise.lambda_theta * t.parts[SegmentNoise::kTurn] +
                                   t.parts[SegmentNoise::kWalk] + noise.lambda_slip * t.parts[SegmentNoise::kSlip]));
    auto* f = new OdometryFactor{t.pieces, U};
    odometry_u.push_back(U);
    odometry_blocks.push_back(problem.AddResidualBlock(new ceres::AutoDiffCostFunction<OdometryFactor, 3, 3, 3, 1, 1>(f), nullptr,
                             s.poses[static_cast<std::size_t>(t.a)].data(), s.poses[static_cast<std::size_t>(t.b)].data(),
                             &s.drift, &s.k));
    expected += 3;
  }
  const double sigma2 = noise.sigma_m * noise.sigma_m;
  const bool mixture = o.robust_loss == RobustLoss::kMixture;
  const double a2 = mixture ? mixtureCrossover(noise.sigma_m, noise.share, noise.outlier_range_m) : 0.0;
  // E[ρ] of one range term at the truth: 1 for a Gaussian inlier; the mixture's share of outliers
  // costs a² each. (Huber and Cauchy cost less than 1 per inlier; 1 is the bound used.)
  const double per_range = mixture ? (1.0 - noise.share) + noise.share * a2 : 1.0;
  auto lossA = [&](double sigma) { return mixture ? std::sqrt(a2) : o.robust_scale_m / sigma; };
  auto calOf = [&](const std::optional<CalibrationKey>& key) -> double* {
    return key ? s.cal.at(*key).data() : s.fixed_cal.data();
  };
  struct RangeBlock {
    ceres::ResidualBlockId id;
    double sigma;
    std::optional<BeaconId> beacon;  // the ranged beacon of a robot range
  };
  std::vector<RangeBlock> range_blocks;
  for (const RangeTerm& t : L.ranges) {
    auto it = s.beacons.find(t.beacon);
    if (it == s.beacons.end()) continue;
    // Between keyframes the odometry's position uncertainty along the ray adds to the range's.
    auto& a = s.poses[static_cast<std::size_t>(t.anchor)];
    double px = a[0], py = a[1], th = a[2];
    composePieces(t.pieces, s.drift, s.k, px, py, th);
    Vec2 ray(it->second[0] - px, it->second[1] - py);
    double var = sigma2;
    if (ray.norm() > 1e-9 && t.pieces.size() > 1) {
      const Eigen::Rotation2Dd R(a[2]);
      const Vec2 u = R.inverse() * ray.normalized();
      var += u.dot(t.pos_cov * u);
    }
    const double sigma = std::sqrt(var);
    auto* f = new RangeFactor{t.pieces, t.z, 1.0 / sigma, spec.ekf.range.scale};
    range_blocks.emplace_back(
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RangeFactor, 1, 3, 2, 2, 1, 1>(f),
                                 detail::makeCeresLoss(o.robust_loss, lossA(sigma)), a.data(),
                                 it->second.data(), calOf(t.key), &s.drift, &s.k),
        sigma, t.beacon);
    expected += per_range;
  }
  const double b2b_sigma = spec.slam.slam.b2b_sigma_m;
  for (const BeaconTerm& t : L.beacon_ranges) {
    auto ia = s.beacons.find(t.a), ib = s.beacons.find(t.b);
    if (ia == s.beacons.end() || ib == s.beacons.end()) continue;
    if (fixed.contains(t.a) && fixed.contains(t.b) && !t.key) continue;  // nothing to learn
    auto* f = new BeaconRangeFactor{t.z, 1.0 / b2b_sigma, spec.ekf.range.scale};
    const double a_b2b = mixture ? std::sqrt(mixtureCrossover(b2b_sigma, noise.share, noise.outlier_range_m))
                                 : o.robust_scale_m / b2b_sigma;
    range_blocks.emplace_back(
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<BeaconRangeFactor, 1, 2, 2, 2>(f),
                                 detail::makeCeresLoss(o.robust_loss, a_b2b), ia->second.data(), ib->second.data(),
                                 calOf(t.key)),
        b2b_sigma, std::nullopt);
    expected += per_range;
  }

  ceres::Solver::Options sopt;
  sopt.minimizer_type = ceres::TRUST_REGION;
  sopt.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  sopt.linear_solver_type =
      o.solver == SmootherSolver::kSparseSchur ? ceres::SPARSE_SCHUR : ceres::SPARSE_NORMAL_CHOLESKY;
  if (o.solver == SmootherSolver::kSparseSchur) {
    // Beacons first: they share no term with each other except beacon-to-beacon ranges, so only
    // the beacons no such range joins form the eliminated group.
    auto* ordering = new ceres::ParameterBlockOrdering;
    std::set<BeaconId> joined;
    for (const BeaconTerm& t : L.beacon_ranges) {
      joined.insert(t.a);
      joined.insert(t.b);
    }
    for (auto& [id, v] : s.beacons) ordering->AddElementToGroup(v.data(), joined.contains(id) ? 1 : 0);
    for (auto& p : s.poses) ordering->AddElementToGroup(p.data(), 1);
    for (auto& [key, v] : s.cal) ordering->AddElementToGroup(v.data(), 1);
    ordering->AddElementToGroup(s.fixed_cal.data(), 1);
    ordering->AddElementToGroup(&s.drift, 1);
    ordering->AddElementToGroup(&s.k, 1);
    if (ordering->GroupSize(0) == 0) {
      delete ordering;
    } else {
      sopt.linear_solver_ordering.reset(ordering);
    }
  }
  sopt.max_num_iterations = o.max_iterations;
  sopt.max_solver_time_in_seconds = o.max_solver_time_s;
  sopt.num_threads = 1;
  sopt.function_tolerance = 1e-10;
  sopt.gradient_tolerance = 1e-12;
  sopt.parameter_tolerance = 1e-10;
  // Start Levenberg–Marquardt nearly at Gauss–Newton. The damping is diag(JᵀJ)/radius, and the
  // diagonal of a pose is large (its odometry terms are tight) while the problem's softest
  // direction, the whole path and map turning about the start (held only by the first odometry
  // steps), is a collective motion of every pose with a tiny curvature: at Ceres' default radius
  // (1e4) a step along it is cut to a fraction, every step succeeds, and the radius has to grow ×3
  // per iteration for a dozen iterations before the step is allowed (Plaza1: 14–16 iterations for
  // each re-solve from a converged start, moving 2·cost by < 1). A rejected step still shrinks the
  // radius, so a poor first guess costs a few failed steps, not divergence. Plaza1: 142 → 63
  // iterations in all, the same solution (path and beacons to the millimetre).
  sopt.initial_trust_region_radius = kInitialTrustRegionRadius;
  sopt.logging_type = ceres::SILENT;
  if (minimize) {
    ceres::Solver::Summary summary;
    ceres::Solve(sopt, &problem, &summary);
    s.initial_cost = 2.0 * summary.initial_cost;
    s.cost = 2.0 * summary.final_cost;
    s.iterations += static_cast<int>(summary.iterations.size());
    s.converged = summary.termination_type == ceres::CONVERGENCE;
    s.message = summary.BriefReport();
  } else {
    // At a solution already (the marginals' pass): the problem is only evaluated.
    double cost = 0.0;
    problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, nullptr);
    s.cost = 2.0 * cost;
  }
  s.expected_cost = std::max(1.0, expected - estimated);

  // Residuals [m] of the range terms at the solution, and how many lie beyond the loss's bend.
  s.range_residuals_m.clear();
  s.outliers = 0;
  s.beacon_outliers.clear();
  for (const RangeBlock& b : range_blocks) {
    double r = 0.0;
    problem.EvaluateResidualBlock(b.id, false, nullptr, &r, nullptr);
    s.range_residuals_m.push_back(r * b.sigma);
    const double bend = mixture ? std::sqrt(a2) : o.robust_scale_m / b.sigma;
    const bool outlier = o.robust_loss != RobustLoss::kNone && std::abs(r) > bend;
    if (outlier) ++s.outliers;
    if (b.beacon) {
      auto& [out, all] = s.beacon_outliers[*b.beacon];
      out += outlier ? 1 : 0;
      ++all;
    }
  }

  if (!with_covariance) return;
  // Columns: the variable poses in time order, then every other variable block. Rows: the
  // odometry terms first, in order, then every other term.
  ceres::Problem::EvaluateOptions eo;
  {
    std::vector<ceres::ResidualBlockId> all;
    problem.GetResidualBlocks(&all);
    const std::set<ceres::ResidualBlockId> odo(odometry_blocks.begin(), odometry_blocks.end());
    eo.residual_blocks = odometry_blocks;
    for (ceres::ResidualBlockId id : all) {
      if (!odo.contains(id)) eo.residual_blocks.push_back(id);
    }
  }
  std::vector<int> pose_column(s.poses.size(), -1);
  for (std::size_t j = 0; j < s.poses.size(); ++j) {
    if (problem.IsParameterBlockConstant(s.poses[j].data())) continue;
    pose_column[j] = static_cast<int>(eo.parameter_blocks.size());
    eo.parameter_blocks.push_back(s.poses[j].data());
  }
  const int np = static_cast<int>(eo.parameter_blocks.size());
  int m = 0;
  std::map<BeaconId, int> beacon_column;
  auto addOther = [&](double* block) {
    if (problem.IsParameterBlockConstant(block)) return -1;
    const int at = 3 * np + m;
    eo.parameter_blocks.push_back(block);
    m += problem.ParameterBlockTangentSize(block);
    return at;
  };
  for (auto& [id, v] : s.beacons) beacon_column[id] = addOther(v.data());
  std::map<CalibrationKey, int> cal_column;
  for (auto& [key, v] : s.cal) cal_column[key] = addOther(v.data());
  const int drift_column = addOther(&s.drift);
  const int k_column = addOther(&s.k);
  eo.apply_loss_function = true;
  ceres::CRSMatrix J;
  s.pose_cov.assign(s.poses.size(), Mat3::Constant(kNaN));
  s.beacon_cov.clear();
  double ignored_cost = 0.0;
  std::vector<double> residuals;
  if (!problem.Evaluate(eo, &ignored_cost, &residuals, nullptr, &J)) return;
  const Marginals M = marginalsOf(J, np, m);
  s.cov_ok = M.ok;
  if (!M.ok) return;
  // Variance components of the odometry (Förstner's estimator): for each part i of the odometry
  // covariance λ_i Q_i, with whitened residuals e and their covariance R = I − J H⁻¹ Jᵀ,
  //   λ_i ← λ_i · Σ eᵀ Q̃_i e / Σ tr(Q̃_i R),   Q̃_i = U λ_i Q_i Uᵀ,
  // which is 1 when the residuals are as large as the model says (E[eᵀQ̃e] = tr(Q̃R)).
  s.odo_num = {0.0, 0.0, 0.0};
  s.odo_den = {0.0, 0.0, 0.0};
  for (std::size_t t = 0; t < L.odometry.size(); ++t) {
    std::vector<int> cols;
    for (int row = 3 * static_cast<int>(t); row < 3 * static_cast<int>(t) + 3; ++row) {
      for (int u = J.rows[static_cast<std::size_t>(row)]; u < J.rows[static_cast<std::size_t>(row) + 1]; ++u) {
        const int c = J.cols[static_cast<std::size_t>(u)];
        if (std::find(cols.begin(), cols.end(), c) == cols.end()) cols.push_back(c);
      }
    }
    MatX Jt = MatX::Zero(3, static_cast<Eigen::Index>(cols.size()));
    for (int row = 0; row < 3; ++row) {
      const int r = 3 * static_cast<int>(t) + row;
      for (int u = J.rows[static_cast<std::size_t>(r)]; u < J.rows[static_cast<std::size_t>(r) + 1]; ++u) {
        const auto at = std::find(cols.begin(), cols.end(), J.cols[static_cast<std::size_t>(u)]) - cols.begin();
        Jt(row, at) = J.values[static_cast<std::size_t>(u)];
      }
    }
    const Mat3 R = Mat3::Identity() - Jt * inverseOn(M, cols) * Jt.transpose();
    const Vec3 e(residuals[3 * t], residuals[3 * t + 1], residuals[3 * t + 2]);
    if (s.odo_stat.size() != L.odometry.size()) s.odo_stat.assign(L.odometry.size(), 0.0);
    s.odo_stat[t] = e.squaredNorm() / std::max(R.trace(), 1e-9);
    const Mat3& U = odometry_u[t];
    for (int i = 0; i < 3; ++i) {
      const double lambda = noise.lambda(i);
      const Mat3 Q = U * (lambda * L.odometry[t].parts[static_cast<std::size_t>(Noise::partOf(i))]) * U.transpose();
      s.odo_num[static_cast<std::size_t>(i)] += e.dot(Q * e);
      s.odo_den[static_cast<std::size_t>(i)] += (Q * R).trace();
    }
  }
  for (std::size_t j = 0; j < s.poses.size(); ++j) {
    s.pose_cov[j] = pose_column[j] < 0 ? Mat3::Zero() : M.pose[static_cast<std::size_t>(pose_column[j])];
  }
  for (const auto& [id, col] : beacon_column) {
    s.beacon_cov[id] = col < 0 ? Mat2::Zero() : Mat2(M.other.block<2, 2>(col - 3 * np, col - 3 * np));
  }
  // σ of the calibration states (NaN for what is held fixed); a block with one entry held has a
  // one-column tangent space (the estimated entry).
  auto sigmaAt = [&](int col) { return col < 0 ? kNaN : std::sqrt(M.other(col - 3 * np, col - 3 * np)); };
  s.cal_sigma.clear();
  for (const auto& [key, col] : cal_column) {
    std::array<double, 2> sd{kNaN, kNaN};
    if (col >= 0) {
      if (o.estimate_range_scale && o.estimate_range_offset) {
        sd = {sigmaAt(col), sigmaAt(col + 1)};
      } else if (o.estimate_range_scale) {
        sd[0] = sigmaAt(col);
      } else {
        sd[1] = sigmaAt(col);
      }
    }
    s.cal_sigma[key] = sd;
  }
  s.drift_sigma = sigmaAt(drift_column);
  s.k_sigma = sigmaAt(k_column);
}

/// Poses of the timeline integrated from the start by the odometry alone.
std::vector<Pose2> deadReckoning(const FrameLog& frames, const EstimatorInit& init) {
  std::vector<Pose2> out;
  out.reserve(frames.size() + 1);
  Pose2 p = init.initial_pose;
  out.push_back(p);
  for (const Frame& f : frames) {
    if (f.has_odometry) p = ArcMotion::apply(p, f.odometry);
    out.push_back(p);
  }
  return out;
}

}  // namespace

// ------------------------------------------------------------------------- the estimator ----

namespace smoother_detail {
void checkObservable(const EstimatorSpec& spec, const std::string& label) {
  const SmootherOptions& o = spec.smoother;
  if (!spec.beacons_known && o.distanceScale(false) && o.estimate_range_scale)
    throw std::invalid_argument(label + ": smoother.estimate_distance_scale and smoother.estimate_range_scale cannot both be "
                                "true with unknown beacons: only their ratio is observable (a map scaled with both explains "
                                "the same data); set one of them false, or give the beacons (--beacons-known)");
}
}  // namespace smoother_detail

Smoother::Smoother(const EstimatorSpec& spec) : spec_(spec), name_(spec.label.empty() ? spec.name : spec.label) {
  checkObservable(spec_, name_);
}
Smoother::~Smoother() = default;

void Smoother::reset(const EstimatorInit& init) {
  init_ = init;
  frames_.clear();
  guess_poses_.clear();
  report_ = {};
  final_.reset();
  guess_.reset();
  if (spec_.smoother.init == SmootherInit::kFilter) {
    EstimatorSpec inner = spec_;
    inner.name = spec_.smoother.initFilter(!init.known_beacons.empty());
    inner.label = name_;
    // The smoother fits the calibration itself: its first guess is the plain filter (and a
    // self-calibrating one would run a smoother of its own).
    inner.slam.bias.self_calibrate = AutoSwitch::kOff;
    inner.slam.slam.passes = 1;  // a first guess: the online pass is enough
    guess_ = makeEstimator(inner);
    guess_->reset(init);
  }
}

StepResult Smoother::process(const Frame& frame) {
  frames_.push_back(frame);
  StepResult result;
  if (guess_) {
    result = guess_->process(frame);
    guess_poses_.push_back(guess_->estimate().pose);
  }
  // What the batch will use is decided at the end (report()); online the counts are the guess's.
  return result;
}

Estimate Smoother::estimate() const {
  if (final_) return *final_;
  if (guess_) return guess_->estimate();
  Estimate e;
  e.time_s = frames_.empty() ? init_.time_s : frames_.back().time_s;
  e.pose = deadReckoning(frames_, init_).back();
  return e;
}

BeliefSnapshot Smoother::snapshot() const {
  BeliefSnapshot s;
  if (guess_) s = guess_->snapshot();
  s.estimator = name_;
  s.estimate = estimate();
  if (final_) {
    s.particles.clear();
    s.beacons.clear();
    for (const auto& b : final_->beacons) s.beacons.push_back({b.id, {}, {Gaussian2{b.mean, b.cov, 1.0}}});
  }
  return s;
}

std::optional<std::vector<RevisedPose>> Smoother::finish() {
  const SmootherOptions& o = spec_.smoother;
  const double t0 = nowMs();
  const Layout L = layoutOf(frames_, init_, spec_);
  const bool beacons_known = !init_.known_beacons.empty();

  // The two first guesses: poses per pose of the timeline, and beacon positions.
  std::vector<Pose2> filter_poses;
  std::map<BeaconId, Vec2> filter_beacons;
  std::map<CalibrationKey, RangeCalibration> filter_cal;
  if (guess_) {
    auto revised = guess_->finish();
    if (revised && revised->size() == frames_.size() + 1) {
      for (const RevisedPose& p : *revised) filter_poses.push_back(p.pose);
    } else {
      filter_poses.push_back(init_.initial_pose);
      filter_poses.insert(filter_poses.end(), guess_poses_.begin(), guess_poses_.end());
    }
    for (const BeaconEstimate& b : guess_->estimate().beacons) filter_beacons[b.id] = b.mean;
    // A filter that estimated range calibrations hands them over.
    if (const auto* slam = dynamic_cast<const EkfSlam*>(guess_.get())) filter_cal = slam->calibrations();
  }
  const std::vector<Pose2> dr_poses = deadReckoning(frames_, init_);
  // Beacons from a probability grid of their ranges over the dead-reckoned path (for the
  // dead-reckoning guess, and for beacons the filter never placed); made when first asked for.
  std::optional<std::map<BeaconId, Vec2>> grid_beacons_made;
  auto gridBeacons = [&]() -> const std::map<BeaconId, Vec2>& {
    if (grid_beacons_made) return *grid_beacons_made;
    grid_beacons_made.emplace();
    // The dead-reckoned path drifts: a grid σ of a metre or more keeps the rings overlapping, and
    // cells of half that are fine enough for a first guess (and 16 times fewer than 0.25 m cells).
    const double sigma = std::max(1.0, spec_.ekf.range_sigma_m);
    SlamOptions grid_options = spec_.slam.slam;
    grid_options.grid_resolution_m = std::max(grid_options.grid_resolution_m, 0.5 * sigma);
    std::map<BeaconId, std::unique_ptr<BeaconGrid>> grids;
    for (const RangeTerm& t : L.ranges) {
      const Pose2& a = dr_poses[L.pose_of_unknown[static_cast<std::size_t>(t.anchor)]];
      double px = a.x, py = a.y, th = a.theta;
      composePieces(t.pieces, 0.0, 1.0, px, py, th);
      const double c = RangeModel::corrected(t.z, spec_.ekf.range);
      auto& g = grids[t.beacon];
      if (!g) {
        g = std::make_unique<BeaconGrid>(grid_options, Vec2(px, py), c, sigma);
      } else {
        g->addRange(Vec2(px, py), c, sigma);
      }
    }
    for (const auto& [id, g] : grids) {
      if (auto peak = g->dominantPeak()) {
        (*grid_beacons_made)[id] = peak->mean;
        continue;
      }
      const auto samples = g->samples(1u << 20);
      if (samples.empty()) continue;
      const auto best = std::max_element(samples.begin(), samples.end(), [](const WeightedPoint& x, const WeightedPoint& y) {
        return x.weight < y.weight;
      });
      (*grid_beacons_made)[id] = best->p;
    }
    return *grid_beacons_made;
  };

  auto makeGuess = [&](bool from_filter) {
    Solution s;
    const std::vector<Pose2>& poses = from_filter && !filter_poses.empty() ? filter_poses : dr_poses;
    s.poses.resize(L.times.size());
    // Headings unwrapped along the path, so the odometry residuals start near zero.
    double previous = 0.0;
    for (std::size_t k = 0; k < L.unknown_of_pose.size(); ++k) {
      const int j = L.unknown_of_pose[k];
      if (j < 0) continue;
      const Pose2& p = poses[k];
      double th = p.theta;
      if (j > 0) th = previous + wrapAngle(th - previous);
      previous = th;
      s.poses[static_cast<std::size_t>(j)] = {p.x, p.y, th};
    }
    s.poses[0] = {init_.initial_pose.x, init_.initial_pose.y, init_.initial_pose.theta};
    for (const KnownBeacon& b : init_.known_beacons) s.beacons[b.id] = {b.position.x(), b.position.y()};
    for (const BeaconId id : L.ranged) {
      if (s.beacons.contains(id)) continue;
      const auto f = filter_beacons.find(id);
      if (from_filter && f != filter_beacons.end()) {
        s.beacons[id] = {f->second.x(), f->second.y()};
      } else if (const auto g = gridBeacons().find(id); g != gridBeacons().end()) {
        s.beacons[id] = {g->second.x(), g->second.y()};
      } else if (f != filter_beacons.end()) {
        s.beacons[id] = {f->second.x(), f->second.y()};
      }
    }
    // Beacons only beacon-to-beacon ranges reach are placed by neither guess: left out.
    for (const CalibrationKey& key : L.keys) {
      const auto c = filter_cal.find(key);
      const RangeCalibration v = c != filter_cal.end() ? c->second : spec_.ekf.range;
      s.cal[key] = {v.scale, v.offset_m};
    }
    s.fixed_cal = {spec_.ekf.range.scale, spec_.ekf.range.offset_m};
    return s;
  };

  Noise noise{spec_.ekf.range_sigma_m, o.outlier_weight, o.outlier_range_m > 0.0 ? o.outlier_range_m : std::max(1.0, L.max_range_m)};
  const bool first_from_filter = o.init == SmootherInit::kFilter && guess_;
  const bool fit_range = o.estimate_range_noise && o.robust_loss == RobustLoss::kMixture;
  // The distance part only against given beacons: with unknown beacons the odometry's distance is
  // the map's only reference of scale (fitted there, on a 20-beacon circle the distance factor ran
  // to 11 and the range scale to 0.94, the map 8 times worse). The turn and slip parts are fitted
  // either way: before the slip part existed the turn factor ran to 5 on Plaza1 with unknown
  // beacons (sideways steps explained as turns, the map rotating 3.4 m off), so the turn factor
  // was held too, at the α's default; with it the data give turn 0.5 and the rotation halves.
  const bool fit_odometry = o.estimate_odometry_noise && !L.odometry.empty();
  auto fitsPart = [&](int c) { return fit_odometry && (c != 0 || beacons_known) && (c != 2 || o.lateral_slip_per_m > 0.0); };
  auto fitNoise = [&](Solution& s) {
    int rounds = 0;
    for (;;) {
      // Marginals are needed only to fit the odometry's variance components.
      solve(s, L, init_, spec_, noise, beacons_known, fit_odometry);
      ++rounds;
      ++report_.solves;
      if (!(fit_range || fit_odometry) || rounds >= o.noise_rounds) break;
      bool settled = true;

      if (fit_range) {
        std::vector<double> robot_residuals(s.range_residuals_m.begin(),
                                            s.range_residuals_m.begin() +
                                                static_cast<std::ptrdiff_t>(std::min(s.range_residuals_m.size(), L.ranges.size())));
        const auto [sigma, share] = fitRangeNoise(robot_residuals, noise.sigma_m, noise.share, noise.outlier_range_m);
        settled = settled && std::abs(sigma / noise.sigma_m - 1.0) < 0.02 && std::abs(share - noise.share) < 0.01;
        noise.sigma_m = sigma;
        noise.share = share;
      }
      if (fit_odometry && s.cov_ok) {
        for (int i = 0; i < 3; ++i) {
          const double num = s.odo_num[static_cast<std::size_t>(i)], den = s.odo_den[static_cast<std::size_t>(i)];
          if (!fitsPart(i) || !(den > 0.0) || !(num >= 0.0)) continue;
          // den is the part's redundancy (its share of the degrees of freedom). Where it is small the
          // ratio is a χ² with few degrees of freedom and the iteration runs away (a factor going to
          // 0 also shrinks its redundancy); the configured α's count as kPriorDof degrees of
          // freedom at λ = 1 (an inverse-gamma prior), so the data decide once den ≫ kPriorDof.
          constexpr double kPriorDof = 20.0;
          double& lambda = noise.lambda(i);
          if (i == 2 && !noise.slip_tested && o.test_slip) {
            // The slip part is a hypothesis: the first solve runs with the nominal slip so that a
            // sideways step can show itself in the residuals, and the part stays only when the data
            // alone ask for clearly more than the nominal: num/den, the estimate with no prior, above
            // 1 by three of its standard deviations √(2/den) (a χ² ratio). Simulated drives (no
            // slip) give 0.5–1.1 (redundancy 2–35) and drop it, so their solution is the α-model's;
            // Plaza1 gives 4.7–4.9 (redundancy 210). Kept on every drive with the prior at 1, the
            // simulated drives held λ_s ≈ 0.7 and lost accuracy (default scenario 0.014 → 0.021 m).
            // The answer hangs on the range σ the first solve starts from: Plaza1 with unknown
            // beacons keeps the part from the default 0.1 m and drops it from a stated 0.4 m or more
            // (the turn part then takes the sideways steps; the path 0.18 against 3.4 m off, rotated
            // about the start, the fitted σ 0.53 either way). Asked at the settled noise instead,
            // Plaza1 gives 1.08 (redundancy 58), the simulated drives 0.57–0.69 (36–136): nothing
            // tells them apart here, so the test stays where it was and `rolab calibrate` writes its
            // decision into a profile (test_slip false, or lateral_slip_per_m 0).
            noise.slip_tested = true;
            if (num / den < 1.0 + 3.0 * std::sqrt(2.0 / den)) {
              lambda = 0.0;
              settled = false;
              continue;
            }
          }
          if (i == 2 && lambda == 0.0) continue;
          const double next = std::clamp((lambda * num + kPriorDof) / (den + kPriorDof), 1e-4, i == 2 ? kSlipMaxFactor : 1e4);
          settled = settled && std::abs(next / lambda - 1.0) < 0.02;
          lambda = next;
        }
      }
      if (settled) break;
    }
  };
  // Data snooping of the odometry (Baarda's w-test, iterated): after the noise has settled, an
  // odometry term whose squared w-statistic eᵀe / tr(R) (its whitened residual against its
  // redundancy, R = I − J H⁻¹ Jᵀ of the marginals; for a term whose redundancy lies in one
  // direction, as an odometry term's mostly does, w² of that direction) exceeds the critical value
  // k² is an outlier of the α-model: a wheel spin, a knock, a logging glitch. Its covariance is
  // multiplied by w² (so that it would sit at 1 in the same solution) and the problem solved again,
  // at most kSnoopRounds times; the α-model keeps every other step. k = 3.29 is the classical
  // w-test's (two-sided α₀ = 0.001). Plaza1: 186 of 9 657 terms (147 unknown), known 0.224 → 0.196 m,
  // unknown 0.542 → 0.352 m path, 0.696 → 0.381 m beacons; the simulated drives of the README table
  // flag none. After the noise fit, so that what is systematic (an odometry scale error) is in the
  // variance factors and not flagged. Tried and measured worse on Plaza1: fitting the noise again
  // after the snooping (0.195 / 0.450 m: the factors fall back, distance 8.0 → 1.2, and the smaller
  // jumps below the test then bend the path), and snooping inside every round of the fit with the
  // flagged terms left out of the variance components (0.214 / 0.534 m).
  auto solveWithNoise = [&](Solution& s) {
    fitNoise(s);
    constexpr int kSnoopRounds = 3;
    if (!fit_odometry || !o.odometry_snooping || !s.cov_ok) return;
    const double k2 = o.snooping_critical * o.snooping_critical;
    if (noise.odo_mult.empty()) noise.odo_mult.assign(L.odometry.size(), 1.0);
    for (int it = 0; it < kSnoopRounds && s.odo_stat.size() == L.odometry.size(); ++it) {
      int flagged = 0;
      for (std::size_t t = 0; t < L.odometry.size(); ++t) {
        if (s.odo_stat[t] > k2) {
          noise.odo_mult[t] *= s.odo_stat[t];
          ++flagged;
        }
      }
      if (flagged == 0) break;
      solve(s, L, init_, spec_, noise, beacons_known, true);
      ++report_.solves;
    }
  };
  Solution best = makeGuess(first_from_filter);
  const Noise noise0 = noise;
  solveWithNoise(best);
  report_.initial_cost = best.initial_cost;
  report_.init_used = first_from_filter ? "filter" : "dead-reckoning";
  if (best.cost > o.restart_cost_ratio * best.expected_cost && (guess_ || first_from_filter)) {
    const Noise noise_first = noise;
    noise = noise0;
    Solution other = makeGuess(!first_from_filter);
    solveWithNoise(other);
    report_.restarted = true;
    if (other.cost < best.cost) {
      best = std::move(other);
      report_.init_used = first_from_filter ? "dead-reckoning" : "filter";
    } else {
      noise = noise_first;
    }
  }
  // A beacon most of whose ranges the solution calls outliers sits in a wrong mode (a mirror image
  // across a straight stretch of path, typically, that a filter committed to early): placed again
  // at the peak of a grid of its ranges from the smoothed path, and the problem solved again; kept
  // when fewer ranges are outliers.
  for (int pass = 0; pass < 2 && o.robust_loss != RobustLoss::kNone; ++pass) {
    std::vector<BeaconId> suspects;
    for (const auto& [id, counts] : best.beacon_outliers) {
      const bool known = std::any_of(init_.known_beacons.begin(), init_.known_beacons.end(),
                                     [&](const KnownBeacon& b) { return b.id == id; });
      if (!known && counts.second >= 10 && counts.first > kMisplacedShare * counts.second) suspects.push_back(id);
    }
    if (suspects.empty()) break;
    Solution moved = best;
    const double sigma = std::max(noise.sigma_m, 0.05);
    SlamOptions grid_options = spec_.slam.slam;
    grid_options.grid_resolution_m = std::max(grid_options.grid_resolution_m, 0.5 * sigma);
    for (const BeaconId id : suspects) {
      // The beacon's ranges from the smoothed path. The grid is laid out around the longest one:
      // it holds every place that range allows, so the beacon too, whatever the others are — laid
      // around the first range, a false short one (MRPT's outliers are U[0, 2) m) gave a grid of a
      // few metres that could not hold the beacon (vs_mrpt_20_outliers seed 2: 5.7 m off, kept).
      std::vector<std::pair<Vec2, double>> rays;
      for (const RangeTerm& t : L.ranges) {
        if (t.beacon != id) continue;
        const auto& a = best.poses[static_cast<std::size_t>(t.anchor)];
        double px = a[0], py = a[1], th = a[2];
        composePieces(t.pieces, best.drift, best.k, px, py, th);
        const auto& cal = t.key ? best.cal.at(*t.key) : best.fixed_cal;
        rays.emplace_back(Vec2(px, py), cal[0] * t.z + cal[1]);
      }
      if (rays.empty()) continue;
      const auto longest = std::max_element(rays.begin(), rays.end(),
                                            [](const auto& x, const auto& y) { return x.second < y.second; });
      auto grid = std::make_unique<BeaconGrid>(grid_options, longest->first, longest->second, sigma);
      for (auto it = rays.begin(); it != rays.end(); ++it)
        if (it != longest) grid->addRange(it->first, it->second, sigma);
      const auto samples = grid->samples(1u << 22);
      if (samples.empty()) continue;
      const auto peak = std::max_element(samples.begin(), samples.end(),
                                         [](const WeightedPoint& x, const WeightedPoint& y) { return x.weight < y.weight; });
      moved.beacons[id] = {peak->p.x(), peak->p.y()};
    }
    const Noise before = noise;
    solveWithNoise(moved);  // fits `noise` to the moved solution
    ++report_.beacons_replaced_passes;
    // Costs under different fitted noise do not compare; the number of ranges each solution has
    // to call outliers does.
    if (!(moved.outliers < best.outliers)) {
      noise = before;
      break;
    }
    best = std::move(moved);
    report_.beacons_replaced += static_cast<int>(suspects.size());
  }
  // The range calibration by model selection. On simulated data with no range bias the states cost
  // accuracy and consistency (benign_loc: final-map ANEES 1.30, beacon RMS 0.119 m with them,
  // 1.86 / 0.084 m without; blanco_replica 4.58 / 0.099 against 2.16 / 0.084), while Plaza1's 7 %
  // scale needs them (2.5 m without). So they stay only where they pay for themselves.
  EstimatorSpec chosen = spec_;
  // A state whose own marginal z² = ((value − prior mean)/σ)² is ten times the BIC threshold is kept
  // without the extra solve: the likelihood-ratio statistic of the whole set is about its joint
  // Wald statistic, which no single state's z² exceeds (Plaza1: scale z² ≈ 3 900 against 16; the
  // solve it saves took 40 iterations, a quarter of the batch).
  double wald_max = 0.0;
  for (const auto& [key, v] : best.cal) {
    const auto sd = best.cal_sigma.find(key);
    if (sd == best.cal_sigma.end()) continue;
    const double z_s = (v[0] - spec_.ekf.range.scale) / sd->second[0], z_o = (v[1] - spec_.ekf.range.offset_m) / sd->second[1];
    if (o.estimate_range_scale && std::isfinite(z_s)) wald_max = std::max(wald_max, z_s * z_s);
    if (o.estimate_range_offset && std::isfinite(z_o)) wald_max = std::max(wald_max, z_o * z_o);
  }
  const int n_cal_states = static_cast<int>(best.cal.size()) * ((o.estimate_range_scale ? 1 : 0) + (o.estimate_range_offset ? 1 : 0));
  const double cal_threshold =
      n_cal_states * std::log(static_cast<double>(std::max<std::size_t>(2, best.range_residuals_m.size())));
  report_.calibration_wald_max = wald_max;
  if (o.select_range_calibration && n_cal_states > 0) {
    report_.calibration_cost_threshold = cal_threshold;
    report_.calibration_kept = 1.0;
    if (!(wald_max > 10.0 * cal_threshold)) {
      EstimatorSpec plain_spec = spec_;
      plain_spec.smoother.estimate_range_scale = plain_spec.smoother.estimate_range_offset = false;
      Solution plain = best;
      for (auto& [key, v] : plain.cal) v = {spec_.ekf.range.scale, spec_.ekf.range.offset_m};
      solve(plain, L, init_, plain_spec, noise, beacons_known, false);
      ++report_.solves;
      report_.calibration_cost_gain = plain.cost - best.cost;
      if (report_.calibration_cost_gain < cal_threshold) {
        best = std::move(plain);
        chosen = plain_spec;
        report_.calibration_kept = 0.0;
      }
    }
  }
  // The heading drift and the distance scale by the same rule, one state each: dropped (held at its
  // neutral value) and solved again, the simpler solution kept when its 2·cost is higher by less
  // than ln(n) (k = 1, n = every range and odometry term). With unknown beacons a drift that the
  // data do not ask for still turns the map a little about the start (Plaza1: 4e-5 ± 1e-4 rad/s,
  // kept: 0.646 m path; dropped: 0.534 m, before the snooping), while a real one is plain (the
  // simulated 5 mrad/s drift: a gain of thousands).
  auto selectState = [&](auto drop, double& gain, double& threshold, double& kept) {
    EstimatorSpec without = chosen;
    Solution plain = best;
    drop(without.smoother, plain);
    solve(plain, L, init_, without, noise, beacons_known, false);
    ++report_.solves;
    gain = plain.cost - best.cost;
    threshold = std::log(static_cast<double>(std::max<std::size_t>(2, best.range_residuals_m.size() + L.odometry.size())));
    kept = gain < threshold ? 0.0 : 1.0;
    if (kept == 0.0) {
      best = std::move(plain);
      chosen = without;
    }
  };
  if (o.select_heading_drift && chosen.smoother.estimate_heading_drift) {
    selectState([](SmootherOptions& w, Solution& p) { w.estimate_heading_drift = false, p.drift = 0.0; }, report_.drift_cost_gain,
                report_.drift_cost_threshold, report_.drift_kept);
  }
  // The distance scale (given beacons: "auto") by the same rule: the default scenario with a 3 %
  // odometry scale error, known beacons, 0.024 m path with the distance variance stretched to absorb
  // it (factor 25), 0.014 m with the state (0.9705 for 1/1.03); a drive with none drops it.
  if (o.select_heading_drift && chosen.smoother.distanceScale(beacons_known) && !isOn(o.estimate_distance_scale)) {
    selectState([](SmootherOptions& w, Solution& p) { w.estimate_distance_scale = AutoSwitch::kOff, p.k = 1.0; },
                report_.distance_scale_cost_gain, report_.distance_scale_cost_threshold, report_.distance_scale_kept);
  }
  const SmootherOptions& oc = chosen.smoother;
  report_.solve_ms = nowMs() - t0;
  if (o.covariance) {
    // The marginals at the kept solution, under the noise fitted last (the problem is built again
    // with it and evaluated, not minimized: the fit moved σ by less than its settling test).
    const double t1 = nowMs();
    solve(best, L, init_, chosen, noise, beacons_known, true, false);
    report_.covariance_ms = nowMs() - t1;
  }

  // Report.
  report_.poses = static_cast<int>(best.poses.size());
  report_.beacons = 0;
  for (const auto& [id, v] : best.beacons) {
    if (!std::any_of(init_.known_beacons.begin(), init_.known_beacons.end(), [&](const KnownBeacon& b) { return b.id == id; }))
      ++report_.beacons;
  }
  report_.range_terms = static_cast<int>(best.range_residuals_m.size());
  report_.outlier_ranges = best.outliers;
  report_.ignored_ranges = L.ignored + static_cast<int>(L.ranges.size() + L.beacon_ranges.size()) - report_.range_terms;
  report_.iterations = best.iterations;
  report_.converged = best.converged;
  report_.final_cost = best.cost;
  report_.expected_cost = best.expected_cost;
  report_.range_sigma_m = noise.sigma_m;
  report_.outlier_share = noise.share;
  report_.odometry_lambda_d = noise.lambda_d;
  report_.odometry_lambda_theta = noise.lambda_theta;
  report_.odometry_lambda_slip = noise.lambda_slip;
  report_.odometry_outlier_terms = static_cast<int>(std::count_if(noise.odo_mult.begin(), noise.odo_mult.end(), [](double m) { return m > 1.0; }));
  if (best.cov_ok) {
    report_.odometry_redundancy_d = best.odo_den[0];
    report_.odometry_redundancy_theta = best.odo_den[1];
    report_.odometry_redundancy_slip = best.odo_den[2];
  }
  report_.covariance_ok = best.cov_ok;
  report_.message = best.message;
  for (const auto& [key, v] : best.cal) {
    const auto sd = best.cal_sigma.find(key);
    const std::array<double, 2> sigma = sd != best.cal_sigma.end() ? sd->second : std::array<double, 2>{kNaN, kNaN};
    if (oc.estimate_range_scale) {
      report_.calibration.emplace_back("range_scale" + keyName(key), v[0]);
      report_.calibration_sigma.emplace_back("range_scale" + keyName(key), sigma[0]);
    }
    if (oc.estimate_range_offset) {
      report_.calibration.emplace_back("range_offset_m" + keyName(key), v[1]);
      report_.calibration_sigma.emplace_back("range_offset_m" + keyName(key), sigma[1]);
    }
  }
  if (oc.estimate_heading_drift) {
    report_.calibration.emplace_back("heading_drift_radps", best.drift);
    report_.calibration_sigma.emplace_back("heading_drift_radps", best.drift_sigma);
  }
  if (oc.distanceScale(beacons_known)) {
    report_.calibration.emplace_back("distance_scale", best.k);
    report_.calibration_sigma.emplace_back("distance_scale", best.k_sigma);
  }

  // The revised trajectory: one pose per pose of the timeline; between keyframes composed from
  // the keyframe before by the odometry (covariance: the keyframe's plus the odometry's since).
  std::vector<RevisedPose> out;
  out.reserve(L.unknown_of_pose.size());
  for (std::size_t k = 0; k < L.unknown_of_pose.size(); ++k) {
    const double t = k == 0 ? init_.time_s : frames_[k - 1].time_s;
    const int j = L.unknown_of_pose[k];
    RevisedPose rp;
    rp.time_s = t;
    const bool have_cov = best.cov_ok && !best.pose_cov.empty();
    if (j >= 0) {
      const auto& p = best.poses[static_cast<std::size_t>(j)];
      rp.pose = Pose2(p[0], p[1], p[2]);
      rp.pose_cov = have_cov ? best.pose_cov[static_cast<std::size_t>(j)] : Mat3::Constant(kNaN);
    } else {
      const int a = L.anchor_of_pose[k];
      const auto& p = best.poses[static_cast<std::size_t>(a)];
      double x = p[0], y = p[1], th = p[2];
      composePieces(L.pieces_from_anchor[k], best.drift, best.k, x, y, th);
      rp.pose = Pose2(x, y, th);
      Mat3 R = Mat3::Identity();
      R.topLeftCorner<2, 2>() = Eigen::Rotation2Dd(p[2]).toRotationMatrix();
      rp.pose_cov = have_cov ? Mat3(best.pose_cov[static_cast<std::size_t>(a)] + R * L.cov_from_anchor[k] * R.transpose())
                             : Mat3::Constant(kNaN);
    }
    out.push_back(rp);
  }
  Estimate e;
  e.time_s = out.back().time_s;
  e.pose = out.back().pose;
  e.pose_cov = out.back().pose_cov;
  for (const auto& [id, v] : best.beacons) {
    const auto c = best.beacon_cov.find(id);
    e.beacons.push_back({id, Vec2(v[0], v[1]), c != best.beacon_cov.end() ? c->second : Mat2::Constant(kNaN)});
  }
  final_ = e;
  frames_.clear();
  frames_.shrink_to_fit();
  return out;
}

EstimatorReport Smoother::report() const {
  EstimatorReport r;
  const SmootherReport& s = report_;
  auto put = [&](const std::string& key, double v) { r.details.emplace_back(key, v); };
  put("poses", s.poses);
  put("beacons_estimated", s.beacons);
  put("range_terms", s.range_terms);
  put("outlier_ranges", s.outlier_ranges);
  put("iterations", s.iterations);
  put("solves", s.solves);
  put("converged", s.converged ? 1.0 : 0.0);
  put("restarted", s.restarted ? 1.0 : 0.0);
  put("range_calibration_kept", s.calibration_kept);
  put("range_calibration_cost_gain", s.calibration_cost_gain);
  put("range_calibration_wald_max", s.calibration_wald_max);
  put("heading_drift_kept", s.drift_kept);
  put("heading_drift_cost_gain", s.drift_cost_gain);
  put("heading_drift_cost_threshold", s.drift_cost_threshold);
  put("distance_scale_kept", s.distance_scale_kept);
  put("distance_scale_cost_gain", s.distance_scale_cost_gain);
  put("distance_scale_cost_threshold", s.distance_scale_cost_threshold);
  put("range_calibration_cost_threshold", s.calibration_cost_threshold);
  put("beacons_replaced", s.beacons_replaced);
  put("init_dead_reckoning", s.init_used == "dead-reckoning" ? 1.0 : 0.0);
  put("initial_cost", s.initial_cost);
  put("final_cost", s.final_cost);
  put("expected_cost", s.expected_cost);
  put("cost_ratio", s.expected_cost > 0.0 ? s.final_cost / s.expected_cost : kNaN);
  put("range_sigma_m", s.range_sigma_m);
  put("outlier_share", s.outlier_share);
  put("odometry_variance_factor_distance", s.odometry_lambda_d);
  put("odometry_variance_factor_turn", s.odometry_lambda_theta);
  put("odometry_variance_factor_slip", s.odometry_lambda_slip);
  put("odometry_outlier_terms", s.odometry_outlier_terms);
  put("odometry_redundancy_distance", s.odometry_redundancy_d);
  put("odometry_redundancy_turn", s.odometry_redundancy_theta);
  put("odometry_redundancy_slip", s.odometry_redundancy_slip);
  put("solve_ms", s.solve_ms);
  put("covariance_ms", s.covariance_ms);
  for (const auto& [key, v] : s.calibration) put(key, v);
  for (const auto& [key, v] : s.calibration_sigma) put(key + "_sigma", v);
  if (s.solves > 0 && !s.converged) r.diagnostics.push_back("the smoother stopped before convergence: " + s.message);
  if (spec_.smoother.covariance && s.solves > 0 && !s.covariance_ok)
    r.diagnostics.push_back("the smoother's information matrix is singular: no marginal covariances (pose and beacon NEES are null)");
  if (s.solves > 0 && s.final_cost > spec_.smoother.restart_cost_ratio * s.expected_cost) {
    std::string msg;
    appendFormat(msg, "the smoother's cost is %.1f times its expectation under the model: the noise model does not fit the data", s.final_cost / s.expected_cost);
    r.diagnostics.push_back(msg);
  }
  if (s.solves > 0 && s.odometry_lambda_slip >= kSlipMaxFactor) {
    std::string msg;
    appendFormat(msg,
                 "the odometry's sideways slip is fitted at its bound (%.2f m per metre driven): something else does not "
                 "fit the data (ranges with outliers and no robust loss? an uncalibrated range scale?)",
                 spec_.smoother.lateral_slip_per_m * std::sqrt(s.odometry_lambda_slip));
    r.diagnostics.push_back(msg);
  }
  if (s.solves > 0) {
    EstimatorReport::RangeCounts c;
    c.used = s.range_terms - s.outlier_ranges;
    c.rejected = s.outlier_ranges;
    c.ignored = s.ignored_ranges;
    c.nis_sum = kNaN;
    r.ranges = c;
  }
  return r;
}

}  // namespace rolab
