#include "eval/trajectory_metrics.h"

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "core/align2d.h"
#include "eval/polyline_distance.h"

namespace rolab::eval {

double distanceToPolyline(const Vec2& p, const std::vector<Vec2>& path) {
  if (path.empty()) return 0.0;
  if (path.size() == 1) return (p - path[0]).norm();
  double best2 = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const Vec2 a = path[i], ab = path[i + 1] - a;
    const double L2 = ab.squaredNorm();
    const double u = L2 > 0.0 ? std::clamp((p - a).dot(ab) / L2, 0.0, 1.0) : 0.0;
    best2 = std::min(best2, (a + u * ab - p).squaredNorm());
  }
  return std::sqrt(best2);
}

void associate(const std::vector<TimedPose>& estimate, const std::vector<TimedPose>& truth,
               std::vector<Vec2>* est_xy, std::vector<Vec2>* true_xy, double max_gap_s) {
  est_xy->clear();
  true_xy->clear();
  if (truth.empty()) return;
  constexpr double kSameTime_s = 1e-6;
  std::size_t j = 0;  // both streams are in time order: one forward sweep
  for (const auto& e : estimate) {
    while (j + 1 < truth.size() && truth[j + 1].time_s <= e.time_s + kSameTime_s) ++j;
    const TimedPose& a = truth[j];
    Vec2 p;
    if (std::abs(a.time_s - e.time_s) <= kSameTime_s) {
      p = a.pose.translation();
    } else if (j + 1 < truth.size() && a.time_s < e.time_s) {
      const TimedPose& b = truth[j + 1];
      if (e.time_s - a.time_s > max_gap_s || b.time_s - e.time_s > max_gap_s) continue;
      const double u = (e.time_s - a.time_s) / (b.time_s - a.time_s);
      p = (1.0 - u) * a.pose.translation() + u * b.pose.translation();
    } else {
      continue;  // outside the truth's time span
    }
    est_xy->push_back(e.pose.translation());
    true_xy->push_back(p);
  }
}

PathMetrics pathMetrics(const std::vector<TimedPose>& estimate, const std::vector<TimedPose>& truth,
                        double max_gap_s) {
  PathMetrics m;
  std::vector<Vec2> est, ref;
  associate(estimate, truth, &est, &ref, max_gap_s);
  m.pairs = est.size();
  if (est.size() < 2) return m;
  const Rigid2d T = fitRigid2d(est, ref);
  double se = 0.0, sa = 0.0;
  for (std::size_t i = 0; i < est.size(); ++i) {
    se += (est[i] - ref[i]).squaredNorm();
    sa += (T.apply(est[i]) - ref[i]).squaredNorm();
  }
  const double n = static_cast<double>(est.size());
  m.ate_rmse_m = std::sqrt(se / n);
  m.ate_rmse_aligned_m = std::sqrt(sa / n);
  m.final_error_m = (est.back() - ref.back()).norm();

  std::vector<Vec2> path;
  path.reserve(truth.size());
  for (const auto& t : truth) path.push_back(t.pose.translation());
  // distanceToPolyline for every estimate, without visiting every truth segment for each.
  const PolylineDistance to_path(std::move(path));
  double sum = 0.0, sum2 = 0.0;
  for (const auto& p : est) {
    const double d = to_path(p);
    sum += d;
    sum2 += d * d;
  }
  m.xte_mean_m = sum / n;
  m.xte_std_m = std::sqrt(std::max(0.0, sum2 / n - m.xte_mean_m * m.xte_mean_m));
  return m;
}

double affineAlignedRmse(const std::vector<Vec2>& a, const std::vector<Vec2>& b) {
  const std::size_t n = std::min(a.size(), b.size());
  if (n < 3) return std::numeric_limits<double>::quiet_NaN();
  Eigen::MatrixXd M(n, 3);
  Eigen::MatrixXd B(n, 2);
  for (std::size_t i = 0; i < n; ++i) {
    M.row(static_cast<Eigen::Index>(i)) << a[i].x(), a[i].y(), 1.0;
    B.row(static_cast<Eigen::Index>(i)) << b[i].x(), b[i].y();
  }
  // Collinear (or coincident) a: rank < 3, no unique affine map. The rank test is relative to the
  // spread of the points so that it does not depend on the map's units or size.
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(M);
  if (qr.rank() < 3) return std::numeric_limits<double>::quiet_NaN();
  const Eigen::MatrixXd X = qr.solve(B);
  const Eigen::MatrixXd R = M * X - B;
  return std::sqrt(R.rowwise().squaredNorm().sum() / static_cast<double>(n));
}

}  // namespace rolab::eval
