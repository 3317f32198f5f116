// The mission loop's path handling (sim/trail.h): the cut at the edge of the known space against
// a map whose free and unknown voxels are known by construction, and the breadcrumb retrace against
// hand-computed answers with a scripted stand-in for D*+.
#include "sim/trail.h"
#include "sim/known_space.h"
#include "planning/dstar_queries.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "../planning/grid_world.h"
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
// A scan of one ray from `origin` along `offset` (sensor frame = world axes), ending on a
// surface (kReturn) or not (kMiss: misses clear free space up to the insertion range).
PointScan OneRay(const Vec3& origin, const Vec3& offset, uint8_t hit) {
  PointScan s;
  s.T_world_sensor.translation() = origin;
  s.max_range_m = 30.0f;
  s.points_world.push_back((origin + offset).cast<float>());
  s.points_sensor.push_back(offset.cast<float>());
  s.hit.push_back(hit);
  return s;
}

struct Corridor {
  mapping::OccupancyMap map{CorridorOptions()};
  Corridor() { map.Integrate(OneRay(Vec3(0.1, 0.1, 0.1), Vec3(30.0, 0.0, 0.0), PointScan::kMiss)); }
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
  // A level detour through unknown space with known space on both sides: flown through when the
  // unknown stretch is at most two voxels (1 m here) of path, cut before it when longer. The
  // corridor's free voxels are y in [0, 0.5); the detours leave it sideways and come back.
  std::vector<Vec3> short_hop = {Vec3(1.1, 0.1, 0.1), Vec3(1.1, 0.7, 0.1), Vec3(1.35, 0.7, 0.1), Vec3(1.35, 0.1, 0.1),
                                 Vec3(2.1, 0.1, 0.1)};  // ~0.65 m unknown
  EXPECT_FALSE(CutAtUnknown(map, &short_hop).allFinite());
  EXPECT_EQ(short_hop.size(), 5u);
  std::vector<Vec3> long_hop = {Vec3(1.1, 0.1, 0.1), Vec3(1.1, 0.9, 0.1), Vec3(1.6, 0.9, 0.1), Vec3(1.6, 0.1, 0.1),
                                Vec3(2.1, 0.1, 0.1)};  // ~1.3 m unknown
  const Vec3 hop_edge = CutAtUnknown(map, &long_hop);
  ASSERT_TRUE(hop_edge.allFinite());
  EXPECT_EQ(long_hop.size(), 2u);  // the start, then the edge on the first (sideways) segment
  EXPECT_NEAR(hop_edge.x(), 1.1, 1e-9);
  EXPECT_LT(hop_edge.y(), 0.5);
  // A level path along the corridor with a body radius: a level segment is not probed above and
  // below (the corridor is one voxel high, so both probes are unknown everywhere).
  std::vector<Vec3> level = {Vec3(0.1, 0.1, 0.1), Vec3(end_x - 0.3, 0.1, 0.1)};
  ASSERT_EQ(map.State(Vec3(1.0, 0.1, 0.5)), mapping::VoxelState::kUnknown);
  EXPECT_FALSE(CutAtUnknown(map, &level, 0.4).allFinite());
  // Along the corridor past its end: cut within a quarter voxel of the end of the free run.
  std::vector<Vec3> beyond = {Vec3(0.1, 0.1, 0.1), Vec3(9.1, 0.1, 0.1)};
  const Vec3 e2 = CutAtUnknown(map, &beyond);
  ASSERT_TRUE(e2.allFinite());
  EXPECT_LE(e2.x(), end_x + 1e-9);
  EXPECT_GT(e2.x(), end_x - 0.125 - 1e-9);
}

// A vertical shaft: free voxels straight up from the origin to z = 5 m (x, y in [0, 0.5)). With
// `rock`, a second ray up the column beside it (x in [0.5, 1)) ends on a hit at z = 5.1: that
// column is free up to z = 5 and occupied in [5, 5.5), beside the unknown voxel atop the shaft.
struct Shaft {
  mapping::OccupancyMap map{CorridorOptions()};
  explicit Shaft(bool rock = false) {
    map.Integrate(OneRay(Vec3(0.1, 0.1, 0.1), Vec3(0.0, 0.0, 30.0), PointScan::kMiss));
    if (!rock) return;
    const PointScan h = OneRay(Vec3(0.6, 0.1, 0.1), Vec3(0.0, 0.0, 5.0), PointScan::kReturn);
    for (int i = 0; i < 3; ++i) map.Integrate(h);  // three hits: occupied past the 0.5 threshold
  }
};

TEST(CutAtUnknown, ProbeSurfacesKeepsTheBodyOutOfAFreeVoxelOverUnknownSpace) {
  // The shaft's lowest free voxel, [0, 0.5), has unknown space under it: the floor may lie
  // anywhere in it. Descending, the plain probe stops the body's lowest point inside it; with
  // probe_surfaces it stops in the voxel above, within one sample (a quarter voxel) of its face.
  const Shaft shaft;
  const mapping::OccupancyMap& map = shaft.map;
  ASSERT_EQ(map.State(Vec3(0.1, 0.1, 0.25)), mapping::VoxelState::kFree);
  ASSERT_EQ(map.State(Vec3(0.1, 0.1, -0.25)), mapping::VoxelState::kUnknown);
  const double reach = 0.4, inf = std::numeric_limits<double>::infinity(), vfov = 0.2617993877991494;
  const std::vector<Vec3> descent = {Vec3(0.1, 0.1, 4.0), Vec3(0.1, 0.1, 0.1)};
  std::vector<Vec3> plain = descent, probed = descent;
  const Vec3 low = CutAtUnknown(map, &plain, reach, vfov, inf, false);
  const Vec3 high = CutAtUnknown(map, &probed, reach, vfov, inf, true);
  ASSERT_TRUE(low.allFinite());
  ASSERT_TRUE(high.allFinite());
  EXPECT_LT(low.z() - reach, 0.5);  // the body's lowest point in the lowest free voxel
  EXPECT_GE(high.z() - reach, 0.5 - 1e-9);
  EXPECT_LT(high.z() - reach, 0.5 + 0.125 + 1e-9);
  // A level path along the corridor has no probe: the option changes nothing there.
  const Corridor corridor;
  const std::vector<Vec3> level = {Vec3(0.1, 0.1, 0.1), Vec3(20.0, 0.1, 0.1)};
  std::vector<Vec3> a = level, b = level;
  const Vec3 ea = CutAtUnknown(corridor.map, &a, reach, vfov, inf, false);
  const Vec3 eb = CutAtUnknown(corridor.map, &b, reach, vfov, inf, true);
  ASSERT_TRUE(ea.allFinite());
  EXPECT_EQ(ea, eb);
  EXPECT_EQ(a, b);
}

TEST(CutAtUnknown, AClimbStopsWhereTheBodyWouldReachUnknownSpaceAbove) {
  const Shaft shaft;
  const mapping::OccupancyMap& map = shaft.map;
  double top = 0.1;  // where the free column ends, by direct lookup
  while (map.State(Vec3(0.1, 0.1, top + 0.01)) == mapping::VoxelState::kFree) top += 0.01;
  ASSERT_GT(top, 4.5);
  // On a climb the probe reaches the body radius ahead (above).
  const double reach = 0.4;
  // The centre stays in the shaft all the way; the probe leaves it at top - reach.
  std::vector<Vec3> climb = {Vec3(0.1, 0.1, 0.1), Vec3(0.1, 0.1, top - 0.05)};
  std::vector<Vec3> centre_only = climb;
  EXPECT_FALSE(CutAtUnknown(map, &centre_only, 0.0).allFinite());
  const Vec3 edge = CutAtUnknown(map, &climb, 0.4);
  ASSERT_TRUE(edge.allFinite());
  EXPECT_LE(edge.z() + reach, top + 1e-9);
  EXPECT_GT(edge.z() + reach, top - 0.125 - 1e-9);
  EXPECT_EQ(map.State(edge + Vec3(0.0, 0.0, reach)), mapping::VoxelState::kFree);
  // Descending the shaft: the probe below leaves the known column at its floor, z = 0.
  std::vector<Vec3> descent = {Vec3(0.1, 0.1, top - 0.05), Vec3(0.1, 0.1, 0.1)};
  const Vec3 low = CutAtUnknown(map, &descent, 0.4);
  ASSERT_TRUE(low.allFinite());
  EXPECT_NE(map.State(low - Vec3(0.0, 0.0, reach)), mapping::VoxelState::kUnknown);
  EXPECT_EQ(map.State(low - Vec3(0.0, 0.0, reach + 0.125 + 1e-6)), mapping::VoxelState::kUnknown);
  // A climb into the unknown top with a way back down: up to z = 4.9, then down again. The probe
  // above is unknown for z > top - reach, about 0.3 m of path, within the two-voxel gap
  // allowance: flown through in the plain shaft. With mapped rock beside the unknown voxel above,
  // the probe's unknown voxel is taken for rock and the path is cut at the last clear sample.
  const std::vector<Vec3> up_and_down = {Vec3(0.1, 0.1, 4.0), Vec3(0.1, 0.1, 4.9), Vec3(0.1, 0.1, 3.8)};
  std::vector<Vec3> plain = up_and_down;
  EXPECT_FALSE(CutAtUnknown(map, &plain, 0.4).allFinite());
  const Shaft rocky(true);
  ASSERT_EQ(rocky.map.State(Vec3(0.75, 0.25, 5.25)), mapping::VoxelState::kOccupied);
  ASSERT_EQ(rocky.map.State(Vec3(0.25, 0.25, 5.25)), mapping::VoxelState::kUnknown);
  std::vector<Vec3> blocked = up_and_down;
  const Vec3 stop = CutAtUnknown(rocky.map, &blocked, 0.4);
  ASSERT_TRUE(stop.allFinite());
  ASSERT_EQ(blocked.size(), 2u);
  EXPECT_LE(stop.z() + reach, top + 1e-9);
  EXPECT_GT(stop.z() + reach, top - 0.125 - 1e-9);
  // Already under the rock (the probe unknown from the first sample on): stopped where it is.
  std::vector<Vec3> under = {Vec3(0.1, 0.1, 4.7), Vec3(0.1, 0.1, 4.9), Vec3(0.1, 0.1, 4.0)};
  std::vector<Vec3> under_plain = under;
  EXPECT_FALSE(CutAtUnknown(map, &under_plain, 0.4).allFinite());
  const Vec3 here = CutAtUnknown(rocky.map, &under, 0.4);
  ASSERT_TRUE(here.allFinite());
  EXPECT_EQ(under.size(), 1u);
  EXPECT_EQ(here, Vec3(0.1, 0.1, 4.7));
  // Only the first horizon_m of path is examined: the rock beyond 0.2 m of path is not seen.
  std::vector<Vec3> near_only = up_and_down;
  EXPECT_FALSE(CutAtUnknown(rocky.map, &near_only, 0.4, 15.0 * M_PI / 180.0, 0.2).allFinite());
  // A sensor that sees the whole vertical (half field of view 90 deg) has no blind cone: no
  // segment counts as steep, the body is not probed, the climb is not cut.
  std::vector<Vec3> all_round = {Vec3(0.1, 0.1, 0.1), Vec3(0.1, 0.1, top - 0.05)};
  EXPECT_FALSE(CutAtUnknown(map, &all_round, 0.4, M_PI / 2.0).allFinite());
}

TEST(ClimbMeetsSuspectedRock, TheBodyTopAheadInTimeAgainstTheRockyShaft) {
  const Shaft plain;
  const Shaft rocky(true);
  const double fov = 15.0 * M_PI / 180.0;
  // Climbing at 0.8 m/s from z = 4.3: the body top (0.4 m up) reaches the unknown voxel above
  // the shaft (z >= 5) after (5 - 4.7) / 0.8 = 0.375 s.
  const Vec3 p(0.1, 0.1, 4.3), up(0.0, 0.0, 0.8);
  EXPECT_TRUE(ClimbMeetsSuspectedRock(rocky.map, p, up, 0.4, fov, 0.2, 0.5));
  EXPECT_FALSE(ClimbMeetsSuspectedRock(rocky.map, p, up, 0.4, fov, 0.2, 0.3));  // not yet within 0.3 s
  EXPECT_FALSE(ClimbMeetsSuspectedRock(plain.map, p, up, 0.4, fov, 0.2, 0.5));  // unknown, no rock beside
  // Descending, level flight, a slow or shallow climb: the top of the body sweeps nothing new.
  EXPECT_FALSE(ClimbMeetsSuspectedRock(rocky.map, p, -up, 0.4, fov, 0.2, 0.5));
  EXPECT_FALSE(ClimbMeetsSuspectedRock(rocky.map, p, Vec3(0.8, 0.0, 0.0), 0.4, fov, 0.2, 0.5));
  EXPECT_FALSE(ClimbMeetsSuspectedRock(rocky.map, Vec3(0.1, 0.1, 4.55), Vec3(0.0, 0.0, 0.15), 0.4, fov, 0.2, 0.5));
  EXPECT_FALSE(ClimbMeetsSuspectedRock(rocky.map, p, Vec3(3.0, 0.0, 0.6), 0.4, fov, 0.2, 0.5));  // 11 deg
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

// A stand-in for D*+ in a pocket at x >= 2 m: isolated inside it, a path from outside; counts its
// calls.
auto PocketPlanner(int* calls) {
  return [calls](const Vec3& b) {
    ++*calls;
    return b.x() < 2.0 ? Found(b) : Isolated();
  };
}

// The oracle of the walk back along a trail, by brute force: from the newest breadcrumb to the
// first one with x below `out_x` (included), how often the cell changes and how many distinct
// cells are met.
struct CellsBack {
  int changes = 0;
  int distinct = 0;
};
CellsBack CountCellsBack(const mapping::OccupancyMap& map, const Trail& trail, double out_x) {
  CellsBack back;
  uint64_t last = ~0ull;
  std::vector<uint64_t> seen;
  for (size_t i = trail.points.size(); i-- > 0;) {
    octomap::OcTreeKey k;
    EXPECT_TRUE(map.Key(trail.points[i], &k)) << i;
    const uint64_t key = mapping::PackKey(k);
    if (key != last) ++back.changes, last = key;
    if (std::find(seen.begin(), seen.end(), key) == seen.end()) seen.push_back(key);
    if (trail.points[i].x() < out_x) break;
  }
  back.distinct = static_cast<int>(seen.size());
  return back;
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
  const auto plan_from = PocketPlanner(&calls);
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
  // One plan per distinct cell met along the walk back (counted here by brute force), not one per
  // breadcrumb nor one per change of cell: the loop crosses cells the walk has already tried.
  const CellsBack back = CountCellsBack(map, trail, 2.0);
  EXPECT_EQ(calls, back.distinct);
  EXPECT_LT(calls, back.changes);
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

// A vehicle that flew back and forth in a pocket many times: walking back, the trail changes cell
// far more often than the try budget, but it meets fewer distinct cells than the budget, and the
// retrace reaches the way out. Oracle: the distinct and changed cells counted by brute force.
TEST(Trail, RetraceBudgetCountsDistinctCellsNotRevisits) {
  const Corridor corridor;
  const mapping::OccupancyMap& map = corridor.map;
  Trail trail;
  for (double x = 0.1; x <= 2.5; x += 0.05) trail.Add(Vec3(x, 0.1, 0.1));
  for (int pass = 0; pass < 10; ++pass) {  // ten round trips over x in [2.5, 4.5]
    for (double x = 2.5; x <= 4.5; x += 0.05) trail.Add(Vec3(x, 0.1, 0.1));
    for (double x = 4.5; x >= 2.5; x -= 0.05) trail.Add(Vec3(x, 0.1, 0.1));
  }
  const CellsBack back = CountCellsBack(map, trail, 2.0);
  const int budget = 20;
  ASSERT_GT(back.changes, budget);
  ASSERT_LE(back.distinct, budget);
  int calls = 0;
  const auto plan_from = PocketPlanner(&calls);
  planning::PlanResult plan;
  std::vector<Vec3> retrace;
  ASSERT_TRUE(trail.Retrace(map, Vec3(2.5, 0.1, 0.1), plan_from, budget, &plan, &retrace));
  EXPECT_TRUE(plan.found());
  EXPECT_LT(retrace.back().x(), 2.0);
  EXPECT_EQ(calls, back.distinct);
}

// The goal shift of path_planner.unseen_surfaces: a goal over an unseen floor beside rock goes to
// the nearest cell that is passable, known free and out of every unseen surface's clearance ball.
// Oracle: the grid world's labels and its brute-force suspect rule (tests/planning/grid_world.h),
// every cell within the radius checked, not the planner's own flags.
TEST(NearestPassableCell, AGoalOverAnUnseenFloorMovesToTheNearestClearKnownCell) {
  using planning::test::GridWorld;
  GridWorld w(11, 11, 9, 0.5);
  for (auto& l : w.label) l = planning::test::kFree;
  w.Shell();
  for (int z = 1; z <= 2; ++z)
    for (int y = 1; y < 10; ++y)
      for (int x = 1; x < 10; ++x) w.At(x, y, z) = planning::test::kUnknown;
  w.At(3, 3, 1) = planning::test::kOcc;
  octomap::OcTree tree(w.res);
  const auto keys = w.WriteAll(tree);
  planning::DStarPlusOptions o;
  o.unseen_surfaces = true;
  planning::DStarPlus dsp(o);
  dsp.UpdateMap(tree, keys);
  const auto costs = w.Costs(o);
  // Clear, by the labels: passable, free, and no suspect cell whose box lies within the radius.
  auto clear = [&](int x, int y, int z) {
    if (!w.Inside(x, y, z) || w.At(x, y, z) != planning::test::kFree || !std::isfinite(costs[w.Index(x, y, z)]))
      return false;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          if (w.Suspect(x + dx, y + dy, z + dz)) return false;  // at 0.5 m and 0.4 m the ball is the 26
    return true;
  };
  const double radius = 1.5;
  for (const Vec3i& goal : {Vec3i(4, 4, 3), Vec3i(3, 2, 3), Vec3i(5, 5, 4)}) {
    ASSERT_TRUE(w.Suspect(goal.x(), goal.y(), goal.z()) || !clear(goal.x(), goal.y(), goal.z()));
    double nearest = std::numeric_limits<double>::infinity();
    for (int z = 0; z < w.nz; ++z)
      for (int y = 0; y < w.ny; ++y)
        for (int x = 0; x < w.nx; ++x) {
          const double d = (w.Center(x, y, z) - w.Center(goal.x(), goal.y(), goal.z())).norm();
          if (d <= radius && clear(x, y, z)) nearest = std::min(nearest, d);
        }
    ASSERT_TRUE(std::isfinite(nearest));
    Vec3 shifted = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
    ASSERT_TRUE(planning::NearestPassableCell(dsp, w.Center(goal.x(), goal.y(), goal.z()), radius, &shifted, &tree));
    const Vec3i c((shifted / w.res).array().floor().cast<int>());
    EXPECT_TRUE(clear(c.x(), c.y(), c.z())) << shifted.transpose();
    EXPECT_NEAR((shifted - w.Center(goal.x(), goal.y(), goal.z())).norm(), nearest, 1e-9);
    // Without the map any passable cell will do, known or not: one at least as near.
    Vec3 any = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
    ASSERT_TRUE(planning::NearestPassableCell(dsp, w.Center(goal.x(), goal.y(), goal.z()), radius, &any));
    EXPECT_LE((any - w.Center(goal.x(), goal.y(), goal.z())).norm(), nearest);
  }
}

}  // namespace
}  // namespace cb::sim
