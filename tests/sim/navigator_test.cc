// The navigator's policy on maps built by hand from single rays (stage_rig.h): the start escape,
// the goal shift and the per-scan climb check. The oracles are the voxel geometry worked out here
// (box-to-box gaps to the rock voxel, the unseen-surface cells read off the map's voxel states, the
// body's top against the voxel faces), not the output of D*+ or of an earlier run.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "sim/known_space.h"
#include "sim/navigator.h"
#include "stage_rig.h"

namespace cb::sim {
namespace {

using testing::At;
using testing::MapRig;
using testing::Ray;
constexpr double kRes = MapRig::kRes;
constexpr double kRadius = 0.4;  // Navigator::Options and DStarPlusOptions defaults: vehicle.radius_m
const Vec3 kStart(0.25, 0.25, 0.25);
// The rock voxel beside the start voxel (+y): [0, 0.5] x [0.5, 1] x [0, 0.5].
const Vec3 kRock(0.25, 0.75, 0.25);

// The distance between two voxels' boxes (edge kRes) given their centres: D*+'s clearance is
// box to box.
double BoxGap(const Vec3& a, const Vec3& b) {
  const Vec3 d = ((a - b).cwiseAbs().array() - kRes).max(0.0).matrix();
  return d.norm();
}

// The corridor along +x from the start (one clearing ray), and the rock voxel beside its first
// voxel (a return half a metre up y from the start, cast twice).
struct CorridorWithRock : MapRig {
  explicit CorridorWithRock(bool rock = true) {
    Cast({{kStart, Vec3(30.0, 0.0, 0.0), PointScan::kMiss}});
    if (rock) Cast({{kStart, kRock - kStart, PointScan::kReturn}, {kStart, kRock - kStart, PointScan::kReturn}});
  }
};

TEST(NavigatorMap, TheRockVoxelBesideTheCorridor) {
  const CorridorWithRock c;
  const mapping::OccupancyMap& m = c.map.map();
  EXPECT_EQ(m.State(kRock), mapping::VoxelState::kOccupied);
  for (double x = 0.25; x < 4.5; x += kRes) EXPECT_EQ(m.State(Vec3(x, 0.25, 0.25)), mapping::VoxelState::kFree) << x;
  EXPECT_EQ(m.State(Vec3(0.25, -0.25, 0.25)), mapping::VoxelState::kUnknown);
}

// The start escape: D*+ calls the start cell blocked (it touches the rock voxel), so the path is
// planned from the nearest passable cell within kEscapeM and flown to it first. Oracle: the
// nearest cell centre whose box keeps kRadius from the rock's box (unknown cells are passable),
// by enumeration around the start.
TEST(NavigatorEscape, ABlockedStartPlansFromTheNearestPassableCell) {
  Vec3 nearest = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  double best = std::numeric_limits<double>::infinity();
  for (int i = -4; i <= 4; ++i)
    for (int j = -4; j <= 4; ++j)
      for (int k = -4; k <= 4; ++k) {
        const Vec3 cell = kStart + kRes * Vec3(i, j, k);
        const double d = (cell - kStart).norm();
        if (BoxGap(cell, kRock) >= kRadius && d < best - 1e-9) best = d, nearest = cell;
      }
  ASSERT_LE(best, Navigator::kEscapeM);
  ASSERT_GT(best, 0.0);                         // the start cell itself is blocked
  EXPECT_EQ(nearest, Vec3(0.25, -0.25, 0.25));  // the one cell half a voxel away on the far side

  CorridorWithRock c;
  Navigator::Options o;
  o.known_space_only = false;  // the escape cell is unknown space
  Navigator nav(o, &c.dsp, &c.map, &c.profiler, kStart);
  nav.SetGoal(Vec3(4.25, 0.25, 0.25), false, false, 0.0);
  nav.PlanIfNeeded(0.0, At(kStart));
  ASSERT_TRUE(nav.has_goal());
  EXPECT_EQ(nav.counters().escapes, 1);
  const std::vector<Vec3>& path = nav.reference().path;
  ASSERT_GE(path.size(), 3u);
  EXPECT_EQ(path[0], kStart);  // flown to the escape cell first
  EXPECT_NEAR((path[1] - nearest).norm(), 0.0, 1e-9);
  EXPECT_NEAR((path.back() - Vec3(4.25, 0.25, 0.25)).norm(), 0.0, 1e-9);

  // Without the rock the start is passable: no escape, the path starts at the start's cell.
  CorridorWithRock free(false);
  Navigator plain(o, &free.dsp, &free.map, &free.profiler, kStart);
  plain.SetGoal(Vec3(4.25, 0.25, 0.25), false, false, 0.0);
  plain.PlanIfNeeded(0.0, At(kStart));
  EXPECT_EQ(plain.counters().escapes, 0);
  ASSERT_FALSE(plain.reference().path.empty());
  EXPECT_NEAR((plain.reference().path.front() - kStart).norm(), 0.0, 1e-9);
}

// The goal shift (path_planner.unseen_surfaces): a goal in a cell D*+ keeps clear (it touches the
// rock voxel) is flown to the nearest known free cell within mission.goal_shift_m that keeps kRadius from
// the rock and from every unseen surface. Oracle: the unseen-surface cells read off the map (a
// free cell over or under an unknown voxel that has the rock among its 26 neighbours), then the
// nearest corridor cell clear of them and of the rock, by enumeration.
TEST(NavigatorGoalShift, AGoalBesideRockMovesToTheNearestClearKnownCell) {
  CorridorWithRock c;
  const mapping::OccupancyMap& m = c.map.map();
  const Vec3 goal(0.75, 0.25, 0.25);
  ASSERT_LT(BoxGap(goal, kRock), kRadius);
  auto beside_rock = [&](const Vec3& q) {
    for (int i = -1; i <= 1; ++i)
      for (int j = -1; j <= 1; ++j)
        for (int k = -1; k <= 1; ++k)
          if ((i | j | k) != 0 && m.State(q + kRes * Vec3(i, j, k)) == mapping::VoxelState::kOccupied) return true;
    return false;
  };
  std::vector<Vec3> corridor, suspects;
  for (double x = 0.25; m.State(Vec3(x, 0.25, 0.25)) == mapping::VoxelState::kFree; x += kRes) {
    const Vec3 cell(x, 0.25, 0.25);
    corridor.push_back(cell);
    for (const double dz : {-kRes, kRes}) {
      const Vec3 q = cell + Vec3(0, 0, dz);
      if (m.State(q) == mapping::VoxelState::kUnknown && beside_rock(q)) {
        suspects.push_back(cell);
        break;
      }
    }
  }
  EXPECT_EQ(suspects, (std::vector<Vec3>{Vec3(0.25, 0.25, 0.25), Vec3(0.75, 0.25, 0.25)}));
  Vec3 shifted = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  double best = std::numeric_limits<double>::infinity();
  for (const Vec3& cell : corridor) {
    bool clear = BoxGap(cell, kRock) >= kRadius;
    for (const Vec3& s : suspects) clear = clear && BoxGap(cell, s) >= kRadius;
    const double d = (cell - goal).norm();
    if (clear && d <= Navigator::Options{}.goal_shift_m && d < best - 1e-9) best = d, shifted = cell;
  }
  EXPECT_EQ(shifted, Vec3(1.75, 0.25, 0.25));

  const Vec3 start(3.25, 0.25, 0.25);  // clear of the rock and of both unseen surfaces
  Navigator nav(Navigator::Options{}, &c.dsp, &c.map, &c.profiler, start);
  nav.SetGoal(goal, false, false, 0.0);
  nav.PlanIfNeeded(0.0, At(start));
  ASSERT_TRUE(nav.has_goal());
  EXPECT_EQ(nav.counters().goal_shifts, 1);
  ASSERT_FALSE(nav.reference().path.empty());
  EXPECT_NEAR((nav.reference().path.back() - shifted).norm(), 0.0, 1e-9);
  EXPECT_TRUE(nav.Reached(shifted, 0.01));  // arrival is judged at the shifted goal too
  EXPECT_EQ(nav.goal(), goal);              // the planner's goal itself is kept

  // mission.goal_shift_m = 0: no shift; the goal's cell is within kRadius of the rock (the box gap
  // above), so D*+ calls it blocked and the goal is given up.
  CorridorWithRock off;
  Navigator::Options no_shift;
  no_shift.goal_shift_m = 0.0;
  Navigator plain(no_shift, &off.dsp, &off.map, &off.profiler, start);
  plain.SetGoal(goal, false, false, 0.0);
  plain.PlanIfNeeded(0.0, At(start));
  EXPECT_EQ(plain.counters().goal_shifts, 0);
  EXPECT_FALSE(plain.has_goal());
  EXPECT_EQ(plain.counters().unreachable_goals, 1);

  // Homing keeps its goal: a way home into the rock's margin is not shifted.
  CorridorWithRock h;
  Navigator home(Navigator::Options{}, &h.dsp, &h.map, &h.profiler, start);
  h.dsp.SetHome(goal);
  home.SetGoal(goal, true, false, 0.0);
  home.PlanIfNeeded(0.0, At(start));
  EXPECT_EQ(home.counters().goal_shifts, 0);
}

// The trail retrace (mission.retrace): the vehicle has flown the corridor to x = 4.75 when a
// rock voxel is mapped beside it at x = 2.25; with unknown space impassable, D*+ then closes the
// corridor cells whose box is closer than kRadius to the rock's box (x = 1.75, 2.25, 2.75: gap 0),
// so the vehicle's cell is cut off from the goal at the start. Oracle: those gaps, worked out
// from the voxel boxes; the trail is the flown line. With the retrace the path first flies back
// along the trail through the closed cells, then on to the goal; without it the goal is given up.
TEST(NavigatorRetrace, ACutOffVehicleFliesBackAlongItsTrailOnlyWithTheRetrace) {
  const Vec3 rock(2.25, 0.75, 0.25), here(4.75, 0.25, 0.25), goal(0.25, 0.25, 0.25);
  for (const double x : {1.75, 2.25, 2.75}) ASSERT_LT(BoxGap(Vec3(x, 0.25, 0.25), rock), kRadius) << x;
  for (const double x : {1.25, 3.25}) ASSERT_GE(BoxGap(Vec3(x, 0.25, 0.25), rock), kRadius) << x;
  planning::DStarPlusOptions closed;
  closed.unknown_passable = false;
  for (const bool retrace : {true, false}) {
    MapRig c(closed);
    c.Cast({{kStart, Vec3(30.0, 0.0, 0.0), PointScan::kMiss}});
    const Ray hit{Vec3(2.25, 0.25, 0.25), Vec3(0.0, 0.5, 0.0), PointScan::kReturn};
    c.Cast({hit, hit});
    ASSERT_EQ(c.map.map().State(rock), mapping::VoxelState::kOccupied);
    Navigator::Options o;
    o.retrace = retrace;
    Navigator nav(o, &c.dsp, &c.map, &c.profiler, kStart);
    for (int j = 0; j <= 90; ++j) nav.AddToTrail(kStart + (here - kStart) * (j / 90.0));  // the flown line
    nav.SetGoal(goal, false, false, 0.0);
    nav.PlanIfNeeded(0.0, At(here));
    if (retrace) {
      ASSERT_TRUE(nav.has_goal());
      EXPECT_EQ(nav.counters().retraces, 1);
      const std::vector<Vec3>& path = nav.reference().path;
      ASSERT_GE(path.size(), 2u);
      EXPECT_NEAR((path.front() - here).norm(), 0.0, 1e-9);
      EXPECT_NEAR((path.back() - goal).norm(), 0.0, 1e-9);
      // Back through the closed cells, as flown: x falls along the path, y and z stay the corridor's.
      for (size_t i = 1; i < path.size(); ++i) EXPECT_LE(path[i].x(), path[i - 1].x() + 1e-9) << i;
      for (const Vec3& q : path) EXPECT_NEAR(q.y(), 0.25, 0.25 + 1e-9);
    } else {
      EXPECT_FALSE(nav.has_goal());
      EXPECT_EQ(nav.counters().retraces, 0);
      EXPECT_EQ(nav.counters().unreachable_goals, 1);
    }
  }
}

// The per-scan climb check (OnScanFinished, ClimbMeetsSuspectedRock): a vertical shaft free from
// z = 0 to 5 m, with rock mapped beside the unknown voxel atop it ([5, 5.5] in z, the column
// x in [0.5, 1]). The vehicle has a path up to z = 3.25 that the check at planning time passed.
// Oracle: the body's top (kRadius above the centre) over the next 0.5 s of straight motion,
// sampled every 0.1 s, against the face z = 5 where the suspected rock begins; only a motion
// steeper than the sensor's vertical half field of view (15 deg) and faster than 0.2 m/s counts.
struct RockyShaft : MapRig {
  RockyShaft() {
    Cast({{Vec3(0.1, 0.1, 0.1), Vec3(0.0, 0.0, 30.0), PointScan::kMiss}});
    const Ray hit{Vec3(0.6, 0.1, 0.1), Vec3(0.0, 0.0, 5.0), PointScan::kReturn};
    Cast({hit, hit, hit});
  }
};

TEST(NavigatorClimbCheck, AClimbIntoUnknownSpaceBesideRockStopsTheVehicleWhereItIs) {
  struct Case {
    double z0;
    Vec3 v;
  };
  const double vfov = Navigator::Options{}.vertical_half_fov_rad;
  auto oracle = [&](const Case& c) {
    const bool steep = std::abs(c.v.z()) > std::sin(vfov) * c.v.norm();
    if (!steep || std::abs(c.v.z()) <= Navigator::kMinClimbMps || c.v.z() <= 0.0) return false;
    double top = 0.0;
    for (int i = 0; i <= 5; ++i) top = std::max(top, c.z0 + kRadius + 0.1 * i * c.v.z());
    return top >= 5.0;
  };
  const std::vector<Case> cases = {
      {4.2, Vec3(0, 0, 1.0)},    // the top reaches 5.1 m within 0.5 s: stop
      {4.0, Vec3(0, 0, 1.0)},    // at most 4.9 m: fly on
      {4.5, Vec3(0, 0, 0.15)},   // steep but slower than 0.2 m/s: not checked
      {4.5, Vec3(2.0, 0, 0.5)},  // climbing, shallower than 15 deg: not checked
      {4.5, Vec3(0.3, 0, 0.6)},  // steep and fast, the top reaches 5.2 m: stop
  };
  for (const Case& c : cases) {
    RockyShaft shaft;
    const mapping::OccupancyMap& m = shaft.map.map();
    ASSERT_EQ(m.State(Vec3(0.75, 0.25, 5.25)), mapping::VoxelState::kOccupied);
    ASSERT_EQ(m.State(Vec3(0.25, 0.25, 5.25)), mapping::VoxelState::kUnknown);
    ASSERT_EQ(m.State(Vec3(0.25, 0.25, 4.75)), mapping::VoxelState::kFree);
    const Vec3 start(0.25, 0.25, 0.75);
    Navigator nav(Navigator::Options{}, &shaft.dsp, &shaft.map, &shaft.profiler, start);
    nav.SetGoal(Vec3(0.25, 0.25, 3.25), false, false, 0.0);
    nav.PlanIfNeeded(0.0, At(start));
    ASSERT_FALSE(nav.blind_edge().allFinite()) << "the path up to 3.25 m is clear at planning time";
    vehicle::State s = At(Vec3(0.25, 0.25, c.z0));
    s.v = c.v;
    nav.OnScanFinished(0.1, s, m);
    const bool stopped = nav.blind_edge().allFinite();
    EXPECT_EQ(stopped, oracle(c)) << "z0 " << c.z0 << ", v " << c.v.transpose();
    if (stopped) {
      EXPECT_EQ(nav.blind_edge(), s.p);
      EXPECT_EQ(nav.reference().path, std::vector<Vec3>{s.p});
    } else {
      EXPECT_GE(nav.reference().path.size(), 2u);
    }
  }
}

}  // namespace
}  // namespace cb::sim
