// The mission loop's path handling (sim/trail.h): the cut at the edge of the known space against
// a map whose free and unknown voxels are known by construction, and the breadcrumb retrace against
// hand-computed answers with a scripted stand-in for D*+.
#include "sim/trail.h"
#include "sim/known_space.h"
#include "planning/dstar_queries.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <set>

#include "../planning/grid_world.h"
#include "core/rng.h"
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

// Voxel boxes within r of q by brute force: the closest point of each box in a wide cube, clamped
// coordinate by coordinate.
std::set<uint64_t> BallByClamping(const mapping::OccupancyMap& map, const Vec3& q, double r) {
  std::set<uint64_t> out;
  const double res = map.resolution_m();
  octomap::OcTreeKey c;
  EXPECT_TRUE(map.Key(q, &c));
  const int n = static_cast<int>(std::ceil(r / res)) + 2;
  for (int dz = -n; dz <= n; ++dz)
    for (int dy = -n; dy <= n; ++dy)
      for (int dx = -n; dx <= n; ++dx) {
        const octomap::OcTreeKey k(c[0] + dx, c[1] + dy, c[2] + dz);
        const Vec3 lo = map.Center(k) - Vec3::Constant(0.5 * res), hi = lo + Vec3::Constant(res);
        const Vec3 closest = q.cwiseMax(lo).cwiseMin(hi);
        if ((closest - q).norm() < r) out.insert(mapping::PackKey(k));
      }
  return out;
}

TEST(KnownReach, BallVoxelsAreTheVoxelsWhoseBoxIsWithinTheRadius) {
  for (double res : {0.3, 0.5, 0.7}) {
    mapping::MapOptions o;
    o.resolution_m = res;
    const mapping::OccupancyMap map(o);
    Rng rng(7);
    for (int i = 0; i < 50; ++i) {
      const Vec3 q(rng.Uniform(-3, 3), rng.Uniform(-3, 3), rng.Uniform(-3, 3));
      const double r = rng.Uniform(0.05, 1.2);
      std::set<uint64_t> got;
      ForEachVoxelInBall(map, q, r, [&](const octomap::OcTreeKey& k) { got.insert(mapping::PackKey(k)); });
      EXPECT_EQ(got, BallByClamping(map, q, r)) << "res " << res << " q " << q.transpose() << " r " << r;
    }
  }
}

// Free space carved by a fan of rays from `origin`: `n` directions spread evenly over elevations
// within +-max_elevation_deg (a LiDAR's vertical view), misses cleared up to the insertion range.
std::unique_ptr<mapping::OccupancyMap> Fan(const Vec3& origin, double max_elevation_deg, double range_m,
                                           int n = 4000) {
  mapping::MapOptions o;
  o.resolution_m = 0.5;
  o.insert_range_m = range_m;
  auto map = std::make_unique<mapping::OccupancyMap>(o);
  PointScan s;
  s.T_world_sensor.translation() = origin;
  s.max_range_m = 30.0f;
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  const double zmax = std::sin(max_elevation_deg * M_PI / 180.0);
  for (int i = 0; i < n; ++i) {
    const double z = -zmax + 2.0 * zmax * (i + 0.5) / n, rho = std::sqrt(1.0 - z * z), a = golden * i;
    const Vec3 d(rho * std::cos(a), rho * std::sin(a), z);
    s.points_world.push_back((origin + 30.0 * d).cast<float>());
    s.points_sensor.push_back((30.0 * d).cast<float>());
    s.hit.push_back(PointScan::kMiss);
  }
  map->Integrate(s);
  return map;
}

// The rule by brute force: q's voxel known or flown, and no voxel of the brute-force ball unknown
// and not flown with either its nearest point steeper than the view's half angle from q or an
// occupied voxel among the 26 around it.
bool BreaksRule(const mapping::OccupancyMap& map, const AssumedFree* flown, const Vec3& q, const Reach& reach) {
  const double res = map.resolution_m();
  auto unknown = [&](const octomap::OcTreeKey& k) {
    return map.State(k) == mapping::VoxelState::kUnknown && !(flown && flown->Contains(k));
  };
  octomap::OcTreeKey c;
  EXPECT_TRUE(map.Key(q, &c));
  if (unknown(c)) return true;
  if (reach.radius_m <= 0.0) return false;
  for (uint64_t code : BallByClamping(map, q, reach.radius_m)) {
    const octomap::OcTreeKey k = mapping::UnpackKey(code);
    if (!unknown(k)) continue;
    const Vec3 centre = map.Center(k);
    const Vec3 nearest = q.cwiseMax(centre - Vec3::Constant(0.5 * res)).cwiseMin(centre + Vec3::Constant(0.5 * res));
    const double elevation = std::atan2(std::abs(nearest.z() - q.z()), (nearest - q).head<2>().norm());
    if (elevation > reach.vertical_half_fov_rad) return true;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          if ((dx || dy || dz) && map.State(centre + res * Vec3(dx, dy, dz)) == mapping::VoxelState::kOccupied)
            return true;
  }
  return false;
}

// Checks a cut against the brute-force rule: every sample kept keeps it, the next one breaks it.
void ExpectCutByTheRule(const mapping::OccupancyMap& map, const AssumedFree* flown, const std::vector<Vec3>& original,
                        const std::vector<Vec3>& cut, const Vec3& edge, const Reach& r) {
  ASSERT_TRUE(edge.allFinite());
  EXPECT_EQ(cut.back(), edge);
  const double step = 0.25 * map.resolution_m();
  bool past = false;
  for (size_t i = 1; i < original.size() && !past; ++i) {
    const Vec3 a = original[i - 1], b = original[i];
    const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / step)));
    for (int j = 1; j <= n; ++j) {
      const Vec3 q = a + (b - a) * (double(j) / n);
      if (past) break;
      if ((q - edge).norm() < 1e-9) {
        past = true;
        const Vec3 next = j < n ? Vec3(a + (b - a) * (double(j + 1) / n)) : original[std::min(i + 1, original.size() - 1)];
        EXPECT_TRUE(BreaksRule(map, flown, next, r)) << next.transpose();
        break;
      }
      EXPECT_FALSE(BreaksRule(map, flown, q, r)) << q.transpose();
    }
  }
  EXPECT_TRUE(past || edge == original.front());
}

const Reach kReach{0.5, 15.0 * M_PI / 180.0};

TEST(KnownReach, APathStopsWhereItWouldLeaveKnownSpace) {
  // A sphere of free space of radius 4 m around the origin, no rock: a path out of it is cut where
  // the body would first reach unknown space above or below it, or its centre would leave the
  // known space.
  const Vec3 o(0.1, 0.2, 0.3);
  const auto fan = Fan(o, 90.0, 4.0, 20000);
  const mapping::OccupancyMap& map = *fan;
  const std::vector<Vec3> original = {o, o + Vec3(2.0, 0.0, 0.0), o + Vec3(2.0, 6.0, 0.0)};
  std::vector<Vec3> path = original;
  const Vec3 edge = CutAtUnknownReach(map, nullptr, &path, kReach);
  ExpectCutByTheRule(map, nullptr, original, path, edge, kReach);
  EXPECT_GT((edge - original[1]).norm(), 2.0);
  // Only the first horizon_m of path are examined.
  std::vector<Vec3> near_only = original;
  EXPECT_FALSE(CutAtUnknownReach(map, nullptr, &near_only, kReach, 2.5).allFinite());
  EXPECT_EQ(near_only, original);
}

TEST(KnownReach, ALevelPathInTheSensorsViewIsNotCutNearTheStart) {
  // A VLP-16's view (+-15 deg) from a hover: unknown space above and below the body, taken for
  // free within start_clear_m as the navigator does at the start; a level path is then kept to
  // the end of the view's range, a climb is cut where it leaves the start's space.
  const Vec3 o(0.1, 0.2, 0.3);
  const auto fan = Fan(o, 15.0, 8.0);
  const mapping::OccupancyMap& map = *fan;
  AssumedFree start;
  start.AddCylinder(map, o, 1.5, kReach.radius_m);
  std::vector<Vec3> level = {o, o + Vec3(12.0, 0.0, 0.0)};
  const std::vector<Vec3> level0 = level;
  const Vec3 far = CutAtUnknownReach(map, &start, &level, kReach);
  ExpectCutByTheRule(map, &start, level0, level, far, kReach);
  EXPECT_GT(far.x() - o.x(), 5.0);
  const std::vector<Vec3> climb = {o, o + Vec3(0.0, 0.0, 3.0)};
  std::vector<Vec3> up = climb;
  const Vec3 top = CutAtUnknownReach(map, &start, &up, kReach);
  ExpectCutByTheRule(map, &start, climb, up, top, kReach);
  EXPECT_LT(top.z() - o.z(), 1.5);
  // Nothing taken for free: the hover itself breaks the rule (the voxels above it are unseen).
  std::vector<Vec3> unflown = level0;
  EXPECT_EQ(CutAtUnknownReach(map, nullptr, &unflown, kReach), o);
  EXPECT_EQ(unflown.size(), 1u);
}

// A vertical shaft: free voxels straight up from the origin to z = 5 m (x, y in [0, 0.5)). With
// `rock`, a second ray up the column beside it (x in [0.5, 1)) ends on a hit at z = 5.1: that
// column is free up to z = 5 and occupied in [5, 5.5), beside the unknown voxels atop the shaft.
struct Shaft {
  mapping::OccupancyMap map{CorridorOptions()};
  explicit Shaft(bool rock = false) {
    map.Integrate(OneRay(Vec3(0.1, 0.1, 0.1), Vec3(0.0, 0.0, 30.0), PointScan::kMiss));
    if (!rock) return;
    const PointScan h = OneRay(Vec3(0.6, 0.1, 0.1), Vec3(0.0, 0.0, 5.0), PointScan::kReturn);
    for (int i = 0; i < 3; ++i) map.Integrate(h);  // three hits: occupied past the 0.5 threshold
  }
};

TEST(KnownReach, AClimbUpAShaftStopsBelowUnseenSpace) {
  const Shaft plain, rocky(true);
  ASSERT_EQ(rocky.map.State(Vec3(0.75, 0.25, 5.25)), mapping::VoxelState::kOccupied);
  const std::vector<Vec3> climb = {Vec3(0.1, 0.1, 0.1), Vec3(0.1, 0.1, 4.9)};
  // The shaft's walls above the body are unseen: a climb is cut at its start.
  std::vector<Vec3> up = climb;
  EXPECT_EQ(CutAtUnknownReach(plain.map, nullptr, &up, kReach), climb.front());
  // The centre only (no reach): the column is known, the climb is not cut.
  std::vector<Vec3> centre = climb;
  EXPECT_FALSE(CutAtUnknownReach(rocky.map, nullptr, &centre, Reach{0.0, kReach.vertical_half_fov_rad}).allFinite());
  // The space up to z = 3 taken for free: cut where the body would first reach beyond it.
  AssumedFree lower;
  lower.AddCylinder(rocky.map, Vec3(0.1, 0.1, 1.5), 0.6, 1.5);
  std::vector<Vec3> again = climb;
  const Vec3 edge = CutAtUnknownReach(rocky.map, &lower, &again, kReach);
  ExpectCutByTheRule(rocky.map, &lower, climb, again, edge, kReach);
  EXPECT_GT(edge.z(), 2.5);
  EXPECT_LT(edge.z(), 3.5);
}

TEST(KnownReach, AssumedFreeHoldsTheVoxelsMeetingItsCylinder) {
  mapping::MapOptions o;
  o.resolution_m = 0.3;
  const mapping::OccupancyMap map(o);
  AssumedFree free;
  const Vec3 p(0.05, 0.1, 0.2);
  free.AddCylinder(map, p, 1.5, 0.5);
  // Brute force: a voxel's box meets the cylinder when its nearest point in the horizontal lies
  // within the radius and its vertical extent overlaps (p.z - 0.5, p.z + 0.5).
  octomap::OcTreeKey c;
  ASSERT_TRUE(map.Key(p, &c));
  size_t expected = 0;
  for (int dz = -4; dz <= 4; ++dz)
    for (int dy = -8; dy <= 8; ++dy)
      for (int dx = -8; dx <= 8; ++dx) {
        const octomap::OcTreeKey k(c[0] + dx, c[1] + dy, c[2] + dz);
        const Vec3 lo = map.Center(k) - Vec3::Constant(0.15), hi = lo + Vec3::Constant(0.3);
        const Vec3 nearest = p.cwiseMax(lo).cwiseMin(hi);
        const bool in = (nearest - p).head<2>().norm() < 1.5 && hi.z() > p.z() - 0.5 && lo.z() < p.z() + 0.5;
        EXPECT_EQ(free.Contains(k), in) << dx << " " << dy << " " << dz;
        expected += in;
      }
  EXPECT_EQ(free.size(), expected);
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
    if (mapping::PackKey(k) != last) ++changes, last = mapping::PackKey(k);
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
