// PolylineDistance against distanceToPolyline, bit for bit: random walks like trajectories,
// points near and far, zero-length segments, coordinates from millimetres to 1e6 m, and the
// non-finite cases it hands back to distanceToPolyline.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "eval/polyline_distance.h"
#include "eval/trajectory_metrics.h"

namespace rolab::eval {
namespace {

std::uint64_t bits(double v) { return std::bit_cast<std::uint64_t>(v); }

// A robot-like path: n points, steps of about `step` with a wandering heading, some stops
// (repeated points: zero-length segments), around `origin`.
std::vector<Vec2> randomWalk(std::mt19937_64& rng, int n, double step, const Vec2& origin) {
  std::normal_distribution<double> turn(0.0, 0.3);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<Vec2> path{origin};
  double heading = 0.0;
  for (int i = 1; i < n; ++i) {
    heading += turn(rng);
    const double d = unit(rng) < 0.1 ? 0.0 : step * (0.5 + unit(rng));
    path.push_back(path.back() + d * Vec2(std::cos(heading), std::sin(heading)));
  }
  return path;
}

void expectSameAsExhaustive(const std::vector<Vec2>& path, const std::vector<Vec2>& points) {
  const PolylineDistance fast(path);
  for (const Vec2& p : points) {
    const double want = distanceToPolyline(p, path), got = fast(p);
    ASSERT_EQ(bits(got), bits(want)) << "p = (" << p.x() << ", " << p.y() << "): " << got << " vs " << want;
  }
}

TEST(PolylineDistance, EqualsTheExhaustiveLoopBitForBitOnRandomWalks) {
  std::mt19937_64 rng(20);
  for (const double scale : {1e-3, 1.0, 100.0, 1e6}) {
    for (const int n : {2, 3, 9, 10, 17, 200, 3000}) {
      const Vec2 origin(scale * 3.0, -scale * 2.0);
      const std::vector<Vec2> path = randomWalk(rng, n, scale * 0.1, origin);
      std::vector<Vec2> points;
      std::normal_distribution<double> near(0.0, scale * 0.05);
      std::uniform_real_distribution<double> anywhere(-scale * 20.0, scale * 20.0);
      for (std::size_t i = 0; i < path.size(); i += 3) points.push_back(path[i] + Vec2(near(rng), near(rng)));
      for (int i = 0; i < 200; ++i) points.push_back(origin + Vec2(anywhere(rng), anywhere(rng)));
      for (std::size_t i = 0; i + 1 < path.size(); i += 7) {
        points.push_back(path[i]);                          // on a vertex
        points.push_back(0.5 * (path[i] + path[i + 1]));   // on a segment
      }
      SCOPED_TRACE(testing::Message() << "scale " << scale << ", " << n << " points");
      expectSameAsExhaustive(path, points);
    }
  }
}

TEST(PolylineDistance, ManySegmentsAtTheSameDistance) {
  // A circle sampled densely and its centre: every segment is nearly equally far.
  std::vector<Vec2> circle;
  for (int i = 0; i <= 4000; ++i) circle.push_back(5.0 * Vec2(std::cos(i * 1e-3 * std::numbers::pi), std::sin(i * 1e-3 * std::numbers::pi)));
  expectSameAsExhaustive(circle, {Vec2(0, 0), Vec2(1e-9, -1e-9), Vec2(0.5, 0.25), Vec2(30, 30)});
  // Back and forth over the same line, and every point the same.
  std::vector<Vec2> zigzag, still(50, Vec2(1.5, -2.0));
  for (int i = 0; i < 300; ++i) zigzag.push_back(Vec2(i % 2 == 0 ? 0.0 : 10.0, 0.0));
  expectSameAsExhaustive(zigzag, {Vec2(5, 1), Vec2(-1, 0), Vec2(10, 0), Vec2(3.3, -7)});
  expectSameAsExhaustive(still, {Vec2(1.5, -2.0), Vec2(4.5, 2.0)});
}

TEST(PolylineDistance, EmptySinglePointAndNonFiniteCasesAreDistanceToPolylines) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(PolylineDistance({})(Vec2(3, 4)), 0.0);
  EXPECT_EQ(PolylineDistance({Vec2(0, 0)})(Vec2(3, 4)), 5.0);
  const std::vector<Vec2> holed{{0, 0}, {1, 0}, {nan, 2}, {3, 0}, {4, inf}, {5, 0}};
  expectSameAsExhaustive(holed, {Vec2(0.5, 1), Vec2(3, 3), Vec2(9, 9)});
  const std::vector<Vec2> path{{0, 0}, {10, 0}, {10, 10}};
  const PolylineDistance fast(path);
  EXPECT_EQ(fast(Vec2(5, 2)), 2.0);
  EXPECT_TRUE(std::isnan(fast(Vec2(nan, 1))) == std::isnan(distanceToPolyline(Vec2(nan, 1), path)));
  EXPECT_EQ(bits(fast(Vec2(inf, 1))), bits(distanceToPolyline(Vec2(inf, 1), path)));
}

}  // namespace
}  // namespace rolab::eval
