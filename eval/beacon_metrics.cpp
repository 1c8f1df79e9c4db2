#include "eval/beacon_metrics.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>
#include <cstdio>

#include "core/align2d.h"
#include "core/format.h"
#include "eval/trajectory_metrics.h"

namespace rolab::eval {

BeaconMetrics beaconMetrics(const std::vector<BeaconEstimate>& estimated, const std::vector<KnownBeacon>& truth) {
  BeaconMetrics m;
  std::vector<Vec2> est, ref;
  double nees_sum = 0.0;
  for (const BeaconEstimate& b : estimated) {
    const KnownBeacon* t = nullptr;
    for (const KnownBeacon& k : truth) {
      if (k.id == b.id) t = &k;
    }
    if (t == nullptr) continue;
    BeaconError e;
    e.id = b.id;
    const Vec2 d = b.mean - t->position;
    e.error_m = d.norm();
    // Positive definite: both leading minors > 0 (a zero covariance means "surveyed", not "sure").
    if (b.cov(0, 0) > 0.0 && b.cov.determinant() > 0.0) {
      e.nees = d.dot(b.cov.ldlt().solve(d));
      nees_sum += e.nees;
      ++m.nees_count;
    }
    m.per_beacon.push_back(e);
    est.push_back(b.mean);
    ref.push_back(t->position);
  }
  m.matched = est.size();
  if (m.matched == 0) return m;
  const Rigid2d fit = fitRigid2d(est, ref);
  double se = 0.0, sa = 0.0;
  for (std::size_t i = 0; i < est.size(); ++i) {
    se += (est[i] - ref[i]).squaredNorm();
    sa += (fit.apply(est[i]) - ref[i]).squaredNorm();
  }
  const double n = static_cast<double>(m.matched);
  m.rmse_m = std::sqrt(se / n);
  m.rmse_aligned_m = std::sqrt(sa / n);
  if (m.nees_count > 0) m.nees_mean = nees_sum / static_cast<double>(m.nees_count);
  return m;
}

void BeaconErrorSeries::add(long step, double time_s, const std::vector<BeaconEstimate>& estimated,
                            const std::vector<KnownBeacon>& truth) {
  rows_.push_back({step, time_s, beaconMetrics(estimated, truth)});
}

namespace {
// Empty cell for a number that does not exist (no beacon mapped yet, no covariance).
std::string cell(double v) {
  if (!std::isfinite(v)) return "";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}
}  // namespace

void BeaconErrorSeries::reviseLast(const std::vector<BeaconEstimate>& estimated, const std::vector<KnownBeacon>& truth) {
  if (rows_.empty()) return;
  const Row last = rows_.back();
  rows_.pop_back();
  add(last.step, last.time_s, estimated, truth);
}

std::string BeaconErrorSeries::csv(const std::vector<KnownBeacon>& truth) const {
  std::string text = "step,time_s,mapped,rmse_m,rmse_aligned_m,nees_mean";
  for (const KnownBeacon& k : truth) {
    text += ",e_";
    text += std::to_string(k.id.value);
  }
  text += '\n';
  const auto column = [&text](double v) {
    text += ',';
    text += cell(v);
  };
  for (const Row& r : rows_) {
    appendFormat(text, "%ld,%.6f,%zu", r.step, r.time_s, r.metrics.matched);
    const double none = std::nan("");
    const bool any = r.metrics.matched > 0;
    column(any ? r.metrics.rmse_m : none);
    column(any ? r.metrics.rmse_aligned_m : none);
    column(r.metrics.nees_mean);
    for (const KnownBeacon& k : truth) {
      double e = none;
      for (const BeaconError& b : r.metrics.per_beacon) {
        if (b.id == k.id) e = b.error_m;
      }
      column(e);
    }
    text += '\n';
  }
  return text;
}

}  // namespace rolab::eval
