// The mission loop's path handling (sim/trail.h): the cut at the edge of the known space against
// a map whose free and unknown voxels are known by construction, and the breadcrumb retrace against
// hand-computed answers with a scripted stand-in for D*+.
#include "sim/trail.h"

#include <gtest/gtest.h>

#include <cmath>

#include "mapping/occupancy_map.h"

namespace cb::sim {
namespace {

// Free voxels along x from the origin up to x = 5 m (one ray, misses cleared up to the range).
mapping::MapOptions CorridorOptions() {
  mapping::MapOptions o;
  o.resolution_m = 0.5;
  o.insert_range_m = 5.0;
  return o;
}
struct Corridor {
  mapping::OccupancyMap map{CorridorOptions()};
  Corridor() {
    PointScan s;
    s.T_world_sensor.translation() = Vec3(0.1, 0.1, 0.1);
    s.max_range_m = 30.0f;
    s.points_world.push_back(Eigen::Vector3f(30.1f, 0.1f, 0.1f));
    s.points_sensor.push_back(Eigen::Vector3f(30.0f, 0.0f, 0.0f));
    s.hit.push_back(PointScan::kMiss);
    map.Integrate(s);
  }
};

TEST(CutAtUnknown, StopsAtTheLastKnownSampleBeforeUnknownSpace) {
  const Corridor corridor;
  const mapping::OccupancyMap& map = corridor.map;
  // Where the free run ends, by direct lookup along the ray.
  double end_x = 0.1;
  while (map.State(Vec3(end_x + 0.01, 0.1, 0.1)) == mapping::VoxelState::kFree) end_x += 0.01;
  ASSERT_GT(end_x, 3.0);
  // An L-shaped path: along the corridor, then up into unknown space.
  std::vector<Vec3> path = {Vec3(0.1, 0.1, 0.1), Vec3(2.1, 0.1, 0.1), Vec3(2.1, 0.1, 3.1)};
  const Vec3 edge = CutAtUnknown(map, &path);
  ASSERT_TRUE(edge.allFinite());
  ASSERT_EQ(path.size(), 3u);
  EXPECT_EQ(path[1], Vec3(2.1, 0.1, 0.1));
  EXPECT_EQ(path.back(), edge);
  // Every point kept is known, and the next sample up (a quarter voxel on) is unknown.
  for (double z = 0.1; z <= edge.z() + 1e-9; z += 0.01)
    EXPECT_NE(map.State(Vec3(2.1, 0.1, z)), mapping::VoxelState::kUnknown) << z;
  EXPECT_EQ(map.State(edge + Vec3(0, 0, 0.125 + 1e-6)), mapping::VoxelState::kUnknown);
  // A path that stays in the corridor is left alone.
  std::vector<Vec3> inside = {Vec3(0.1, 0.1, 0.1), Vec3(end_x - 0.3, 0.1, 0.1)};
  EXPECT_FALSE(CutAtUnknown(map, &inside).allFinite());
  EXPECT_EQ(inside.size(), 2u);
  // A detour through unknown space with known space on both sides: flown through when the
  // unknown stretch is at most two voxels (1 m here) of path, cut before it when longer. The
  // corridor's free voxels are z in [0, 0.5); the detours rise above it and come back.
  std::vector<Vec3> short_hop = {Vec3(1.1, 0.1, 0.1), Vec3(1.1, 0.1, 0.7), Vec3(1.35, 0.1, 0.7),
                                 Vec3(1.35, 0.1, 0.1), Vec3(2.1, 0.1, 0.1)};  // ~0.65 m unknown
  EXPECT_FALSE(CutAtUnknown(map, &short_hop).allFinite());
  EXPECT_EQ(short_hop.size(), 5u);
  std::vector<Vec3> long_hop = {Vec3(1.1, 0.1, 0.1), Vec3(1.1, 0.1, 0.9), Vec3(1.6, 0.1, 0.9),
                                Vec3(1.6, 0.1, 0.1), Vec3(2.1, 0.1, 0.1)};  // ~1.3 m unknown
  const Vec3 hop_edge = CutAtUnknown(map, &long_hop);
  ASSERT_TRUE(hop_edge.allFinite());
  EXPECT_EQ(long_hop.size(), 2u);  // the start, then the edge on the first (rising) segment
  EXPECT_NEAR(hop_edge.x(), 1.1, 1e-9);
  EXPECT_LT(hop_edge.z(), 0.5);
  // Along the corridor past its end: cut within a quarter voxel of the end of the free run.
  std::vector<Vec3> beyond = {Vec3(0.1, 0.1, 0.1), Vec3(9.1, 0.1, 0.1)};
  const Vec3 e2 = CutAtUnknown(map, &beyond);
  ASSERT_TRUE(e2.allFinite());
  EXPECT_LE(e2.x(), end_x + 1e-9);
  EXPECT_GT(e2.x(), end_x - 0.125 - 1e-9);
}

planning::PlanResult Found(const Vec3& from) {
  planning::PlanResult r;
  r.status = planning::PlanResult::kFound;
  r.waypoints = {from, Vec3(100, 0, 0)};
  return r;
}
planning::PlanResult Isolated() {
  planning::PlanResult r;
  r.status = planning::PlanResult::kUnreachable;
  r.start_isolated = true;
  return r;
}

TEST(Trail, RetraceGoesBackToTheLatestBreadcrumbOutsideThePocketAndCutsLoops) {
  const Corridor corridor;
  const mapping::OccupancyMap& map = corridor.map;
  Trail trail;
  // Out along x to 3 m, into a "pocket" beyond x = 2 m, a loop back to 2.2 m and out to 3 m again.
  for (double x = 0.1; x <= 3.0; x += 0.05) trail.Add(Vec3(x, 0.1, 0.1));
  for (double x = 3.0; x >= 2.2; x -= 0.05) trail.Add(Vec3(x, 0.1, 0.2));
  for (double x = 2.2; x <= 3.0; x += 0.05) trail.Add(Vec3(x, 0.1, 0.1));
  for (size_t i = 1; i < trail.points.size(); ++i)
    ASSERT_GE((trail.points[i] - trail.points[i - 1]).norm(), Trail::kSpacingM - 1e-9);
  int calls = 0;
  auto plan_from = [&](const Vec3& b) {
    ++calls;
    return b.x() < 2.0 ? Found(b) : Isolated();  // the pocket is x >= 2 m
  };
  planning::PlanResult plan;
  std::vector<Vec3> retrace;
  const Vec3 here(3.05, 0.1, 0.1);
  ASSERT_TRUE(trail.Retrace(map, here, plan_from, 200, &plan, &retrace));
  EXPECT_TRUE(plan.found());
  EXPECT_EQ(retrace.front(), here);
  // It ends at the newest breadcrumb below 2 m: the first one met going back.
  Vec3 newest_out = Vec3::Constant(-1);
  for (const Vec3& p : trail.points)
    if (p.x() < 2.0) newest_out = p;
  EXPECT_EQ(retrace.back(), newest_out);
  // The loop is cut: x never increases again going back, and each cell appears once.
  for (size_t i = 2; i < retrace.size(); ++i) EXPECT_LE(retrace[i].x(), retrace[i - 1].x() + 1e-9) << i;
  // One plan per change of cell along the walk back (counted here by brute force), not one per
  // breadcrumb.
  int changes = 0;
  uint64_t last = ~0ull;
  for (size_t i = trail.points.size(); i-- > 0;) {
    octomap::OcTreeKey k;
    ASSERT_TRUE(map.Key(trail.points[i], &k));
    if (exploration::PackKey(k) != last) ++changes, last = exploration::PackKey(k);
    if (trail.points[i].x() < 2.0) break;
  }
  EXPECT_EQ(calls, changes);
  EXPECT_LT(calls, static_cast<int>(trail.points.size()));
  // Each retraced point lies in a different cell, and consecutive ones in neighbouring cells.
  for (size_t i = 1; i < retrace.size(); ++i) {
    octomap::OcTreeKey a, b;
    ASSERT_TRUE(map.Key(retrace[i - 1], &a) && map.Key(retrace[i], &b));
    for (int j = 0; j < 3; ++j) EXPECT_LE(std::abs(int(a[j]) - int(b[j])), 1) << i;
    for (size_t k = 1; k < i; ++k) {
      octomap::OcTreeKey c;
      ASSERT_TRUE(map.Key(retrace[k], &c));
      EXPECT_FALSE(c == b) << "cell met twice at " << k << " and " << i;
    }
  }
  // A failure that is not "isolated too" ends the retrace at once.
  calls = 0;
  auto unreachable = [&](const Vec3&) {
    ++calls;
    planning::PlanResult r;
    r.status = planning::PlanResult::kUnreachable;
    return r;
  };
  EXPECT_FALSE(trail.Retrace(map, here, unreachable, 200, &plan, &retrace));
  EXPECT_EQ(calls, 1);
  // The try budget bounds the walk.
  calls = 0;
  auto never = [&](const Vec3&) {
    ++calls;
    return Isolated();
  };
  EXPECT_FALSE(trail.Retrace(map, here, never, 3, &plan, &retrace));
  EXPECT_EQ(calls, 3);
}

}  // namespace
}  // namespace cb::sim
