#pragma once
/// @file polyline_distance.h
/// @brief Distances from many points to one polyline (the cross-track error of trajectory_metrics.h),
/// each equal bit for bit to distanceToPolyline(p, path), without visiting every segment per point.
///
/// The segments are held in a tree of bounding boxes over runs of consecutive segments; a query
/// descends nearer boxes first and skips a box only when it lies farther from p than the best
/// segment found so far by a margin far above rounding (1e-7 of the coordinates' magnitude), so the
/// minimum is taken over the same per-segment values distanceToPolyline computes. A path or point
/// with a non-finite coordinate is measured by distanceToPolyline itself. For a path of n points a
/// query visits O(log n) boxes when few segments pass near p (a trajectory: the usual case), and
/// at most every segment otherwise.
#include <cstdint>
#include <vector>

#include "core/types.h"

namespace rolab::eval {

class PolylineDistance {
 public:
  explicit PolylineDistance(std::vector<Vec2> path);
  /// distanceToPolyline(p, path), bit for bit.
  double operator()(const Vec2& p) const;

 private:
  struct Node {
    Vec2 box_min = Vec2::Zero();  ///< [m] bounding box of the node's segments
    Vec2 box_max = Vec2::Zero();
    std::uint32_t first = 0;      ///< segments first .. last - 1 (segment i joins path[i], path[i + 1])
    std::uint32_t last = 0;
    std::int32_t left = -1;       ///< child nodes, -1 for a leaf
    std::int32_t right = -1;
  };
  std::int32_t build(std::uint32_t first, std::uint32_t last);
  void visit(std::int32_t node, const Vec2& p, double margin, double& best2) const;

  std::vector<Vec2> path_;
  std::vector<Node> nodes_;
  bool finite_ = true;  ///< every path coordinate is finite
  double scale_ = 0.0;  ///< [m] largest coordinate magnitude of the path
};

}  // namespace rolab::eval
