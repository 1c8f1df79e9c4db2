#include "eval/polyline_distance.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "eval/trajectory_metrics.h"

namespace rolab::eval {

namespace {

constexpr std::uint32_t kLeafSegments = 8;  // below this a leaf's loop is cheaper than more boxes

double boxDistance2(const Vec2& p, const Vec2& lo, const Vec2& hi) {
  const double dx = std::max({lo.x() - p.x(), 0.0, p.x() - hi.x()});
  const double dy = std::max({lo.y() - p.y(), 0.0, p.y() - hi.y()});
  return dx * dx + dy * dy;
}

// A box is skipped only when even its nearest point is farther than the best segment so far plus
// the margin: the rounding of a segment's computed distance (about 1e-16 of the coordinates) can
// then never make a skipped segment the minimum, so the result is the exhaustive loop's.
bool fartherThanBest(double box2, double best2, double margin) { return std::sqrt(box2) > std::sqrt(best2) + margin; }

}  // namespace

PolylineDistance::PolylineDistance(std::vector<Vec2> path) : path_(std::move(path)) {
  for (const Vec2& q : path_) {
    if (!q.allFinite()) finite_ = false;
    else scale_ = std::max(scale_, q.cwiseAbs().maxCoeff());
  }
  if (path_.size() < 2 || !finite_ || path_.size() - 1 > std::numeric_limits<std::uint32_t>::max()) {
    finite_ = false;  // measured by distanceToPolyline
    return;
  }
  nodes_.reserve(2 * (path_.size() / kLeafSegments + 1));
  build(0, static_cast<std::uint32_t>(path_.size() - 1));
}

std::int32_t PolylineDistance::build(std::uint32_t first, std::uint32_t last) {
  Node node;
  node.box_min = node.box_max = path_[first];
  for (std::uint32_t i = first + 1; i <= last; ++i) {
    node.box_min = node.box_min.cwiseMin(path_[i]);
    node.box_max = node.box_max.cwiseMax(path_[i]);
  }
  node.first = first;
  node.last = last;
  const auto index = static_cast<std::int32_t>(nodes_.size());
  nodes_.push_back(node);
  if (last - first > kLeafSegments) {
    const std::uint32_t mid = first + (last - first) / 2;
    const std::int32_t left = build(first, mid);
    const std::int32_t right = build(mid, last);
    nodes_[index].left = left;
    nodes_[index].right = right;
  }
  return index;
}

void PolylineDistance::visit(std::int32_t node, const Vec2& p, double margin, double& best2) const {
  const Node& n = nodes_[node];
  if (n.left < 0) {
    // The expression of distanceToPolyline, segment by segment (the same bits per segment).
    for (std::uint32_t i = n.first; i < n.last; ++i) {
      const Vec2 a = path_[i], ab = path_[i + 1] - a;
      const double L2 = ab.squaredNorm();
      const double u = L2 > 0.0 ? std::clamp((p - a).dot(ab) / L2, 0.0, 1.0) : 0.0;
      best2 = std::min(best2, (a + u * ab - p).squaredNorm());
    }
    return;
  }
  const Node& l = nodes_[n.left];
  const Node& r = nodes_[n.right];
  double near2 = boxDistance2(p, l.box_min, l.box_max), far2 = boxDistance2(p, r.box_min, r.box_max);
  std::int32_t near = n.left, far = n.right;
  if (far2 < near2) {
    std::swap(near2, far2);
    std::swap(near, far);
  }
  if (!fartherThanBest(near2, best2, margin)) visit(near, p, margin, best2);
  if (!fartherThanBest(far2, best2, margin)) visit(far, p, margin, best2);
}

double PolylineDistance::operator()(const Vec2& p) const {
  if (!finite_ || !p.allFinite()) return distanceToPolyline(p, path_);
  double best2 = std::numeric_limits<double>::infinity();
  visit(0, p, 1e-7 * (1.0 + scale_ + p.cwiseAbs().maxCoeff()), best2);
  return std::sqrt(best2);
}

}  // namespace rolab::eval
