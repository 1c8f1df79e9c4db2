#include "estimator/relocalization.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "estimator/motion_model.h"

namespace rolab {

namespace {
constexpr double kMadScale = 1.482602218505602;  // σ of a Gaussian per median |e|

double mad(std::vector<double> abs_e) {
  if (abs_e.empty()) return std::numeric_limits<double>::quiet_NaN();
  const auto mid = abs_e.begin() + static_cast<std::ptrdiff_t>(abs_e.size() / 2);
  std::nth_element(abs_e.begin(), mid, abs_e.end());
  return kMadScale * *mid;
}
}  // namespace

Relocalizer::Relocalizer(const RelocalizationOptions& options, double range_sigma_m)
    : options_(options),
      trigger_m_(std::max(options.trigger_m, 3.0 * range_sigma_m)),
      last_filter_mad_(std::numeric_limits<double>::quiet_NaN()) {}

void Relocalizer::beginFrame(double t0_s, double t1_s, const Odometry& u, bool has_odometry) {
  if (!first_s_) first_s_ = t0_s;
  dr_start_ = dr_end_;
  if (has_odometry) dr_end_ = ArcMotion::apply(dr_start_, u);
  t0_ = t0_s;
  t1_ = t1_s;
}

void Relocalizer::addRange(double t_s, const Vec2& filter_position, const Vec2& beacon, double corrected_range_m) {
  if (!options_.enabled || !std::isfinite(corrected_range_m)) return;
  // Dead reckoning at t: the frame's two ends interpolated by time (the frame's motion is small
  // against the search's grid, and the check only needs the shape of the recent track).
  const double f = t1_ > t0_ ? std::clamp((t_s - t0_) / (t1_ - t0_), 0.0, 1.0) : 1.0;
  const Pose2 dr(dr_start_.x + f * (dr_end_.x - dr_start_.x), dr_start_.y + f * (dr_end_.y - dr_start_.y),
                 dr_start_.theta + f * wrapAngle(dr_end_.theta - dr_start_.theta));
  window_.push_back({t_s, dr, filter_position, beacon, corrected_range_m});
}

double Relocalizer::searchCost(const Pose2& start, const std::vector<Pose2>& rel, double tau2, std::size_t stride) const {
  double cost = 0.0;
  for (std::size_t k = 0; k < rel.size(); k += stride) {
    const Vec2 p = start.transformFrom(rel[k].translation());
    const double e = (p - window_[k].beacon).norm() - window_[k].range;
    cost += std::min(e * e, tau2);
  }
  return cost;
}

std::optional<Pose2> Relocalizer::check() {
  if (!options_.enabled) return std::nullopt;
  while (!window_.empty() && window_.front().t < t1_ - options_.window_s) window_.pop_front();
  if (t1_ - last_check_s_ < options_.check_every_s) return std::nullopt;
  const double since = std::min(t1_ - last_check_s_, options_.check_every_s);
  last_check_s_ = t1_;
  if (static_cast<int>(window_.size()) < options_.min_ranges) return std::nullopt;
  std::vector<double> abs_e;
  abs_e.reserve(window_.size());
  for (const Sample& s : window_) abs_e.push_back(std::abs((s.filter_xy - s.beacon).norm() - s.range));
  last_filter_mad_ = mad(abs_e);
  if (!(last_filter_mad_ > trigger_m_)) {
    backoff_s_ = 0.0;
    return std::nullopt;
  }
  inconsistent_s_ += since;
  // A search that found nothing better is not repeated at every check: the next waits a window,
  // then two, up to four (the cost of a run whose ranges never fit stays bounded).
  if (t1_ < next_search_s_) return std::nullopt;
  // Two beacons at least, or a ring's worth of positions explains one beacon equally well.
  bool two = false;
  for (const Sample& s : window_) two = two || (s.beacon - window_.front().beacon).norm() > 1e-9;
  if (!two) return std::nullopt;

  const Pose2 ref_inv = window_.front().dr.inverse();
  std::vector<Pose2> rel;
  rel.reserve(window_.size());
  Vec2 lo = window_.front().beacon, hi = lo;
  double reach = 0.0;
  for (const Sample& s : window_) {
    rel.push_back(ref_inv.compose(s.dr));
    lo = lo.cwiseMin(s.beacon);
    hi = hi.cwiseMax(s.beacon);
    reach = std::max(reach, s.range);
  }
  reach = std::min(reach, 200.0);  // a gross outlier must not make the search box huge
  lo -= Vec2::Constant(reach);
  hi += Vec2::Constant(reach);
  const double tau2 = trigger_m_ * trigger_m_;
  // At most kMaxCells positions per heading: a window with long (or absurd) ranges widens the box,
  // and the search must cost the same bounded time whatever the data (the grid coarsens instead;
  // the refinement then covers the coarser cell).
  constexpr double kMaxCells = 10000.0;
  const double area = (hi.x() - lo.x()) * (hi.y() - lo.y());
  const double g = std::max(options_.grid_m, std::sqrt(area / kMaxCells));
  const int nx = static_cast<int>(std::ceil((hi.x() - lo.x()) / g)) + 1;
  const int ny = static_cast<int>(std::ceil((hi.y() - lo.y()) / g)) + 1;
  const int nh = std::max(4, options_.headings);
  // The coarse search reads at most 32 ranges of the window, evenly spread; the refinement all.
  const std::size_t stride = std::max<std::size_t>(1, rel.size() / 32);
  Pose2 best;
  double best_cost = std::numeric_limits<double>::infinity();
  for (int h = 0; h < nh; ++h) {
    const double th = -M_PI + (h + 0.5) * 2.0 * M_PI / nh;
    for (int iy = 0; iy < ny; ++iy)
      for (int ix = 0; ix < nx; ++ix) {
        const Pose2 cand(lo.x() + ix * g, lo.y() + iy * g, th);
        const double c = searchCost(cand, rel, tau2, stride);
        if (c < best_cost) {
          best_cost = c;
          best = cand;
        }
      }
  }
  // Refine around the coarse best: ±1 cell and ±1 heading step on a grid 10× finer.
  const Pose2 coarse = best;
  best_cost = searchCost(coarse, rel, tau2, 1);
  const double dth = 2.0 * M_PI / nh;
  for (int h = -10; h <= 10; ++h)
    for (int iy = -10; iy <= 10; ++iy)
      for (int ix = -10; ix <= 10; ++ix) {
        const Pose2 cand(coarse.x + 0.1 * ix * g, coarse.y + 0.1 * iy * g, coarse.theta + 0.1 * h * dth);
        const double c = searchCost(cand, rel, tau2, 1);
        if (c < best_cost) {
          best_cost = c;
          best = cand;
        }
      }
  std::vector<double> abs_h;
  abs_h.reserve(window_.size());
  for (std::size_t k = 0; k < rel.size(); ++k)
    abs_h.push_back(std::abs((best.transformFrom(rel[k].translation()) - window_[k].beacon).norm() - window_[k].range));
  const double hyp_mad = mad(abs_h);
  if (!(hyp_mad < trigger_m_ && hyp_mad * options_.improvement < last_filter_mad_)) {
    backoff_s_ = std::min(backoff_s_ > 0.0 ? 2.0 * backoff_s_ : options_.window_s, 4.0 * options_.window_s);
    next_search_s_ = t1_ + backoff_s_;
    return std::nullopt;
  }
  backoff_s_ = 0.0;
  recoveries_.push_back(t1_);
  // The start pose carried through the window's dead reckoning to the frame's end.
  const Pose2 now = best.compose(ref_inv.compose(dr_end_));
  window_.clear();  // the filter's track before the restart is not the one to check next
  return now;
}

}  // namespace rolab
