// The mission loop's stages, each alone (sim/mission_loop.h): the navigator's blind-edge rules and
// its progress timeout on a hand-built map, the schedule's step counts, the plant's distance, yaw
// rate, stuck and collision measurements, the map stage's three update modes and its listener, and
// the goal stage's latency and end. The oracles are the maps and worlds built here (voxel faces,
// box walls), closed-form motion and hand-counted steps; nothing is compared with the output of an
// earlier run.
#include <gtest/gtest.h>

#include <octomap/OcTree.h>

#include <cmath>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "core/point_scan.h"
#include "core/timer.h"
#include "exploration/planner_registry.h"
#include "exploration/waypoint_planner.h"
#include "mapping/analytic_scan.h"
#include "mapping/occupancy_map.h"
#include "planning/dstar_plus.h"
#include "sim/goal_stage.h"
#include "sim/map_stage.h"
#include "sim/navigator.h"
#include "sim/plant.h"
#include "sim/recorder.h"
#include "sim/schedule.h"
#include "sim_test_util.h"
#include "stage_rig.h"
#include "world/embree_scene.h"
#include "world/ground_truth.h"
#include "world/world.h"

namespace cb::sim {
namespace {

// ---- Navigator: the blind-edge rules ---------------------------------------------------------

// A corridor one voxel wide along +x, the only known space: one clearing ray (a miss) from the
// centre of voxel (0, 0, 0), cast through a serial MapStage, which also feeds the D*+ grid. Misses
// clear free space up to the insertion range (5 m), so the free voxels are the row y, z in
// [0, 0.5) from x = 0 to x = 5 or 5.5 (whether the voxel holding the ray's end, x = 5.25, is
// cleared is the ray caster's convention); all else is unknown and nothing is occupied (no wall
// margin, no unseen surface). The exploration planner the map stage needs is a waypoint planner.
constexpr double kRes = testing::MapRig::kRes;
const Vec3 kStart(0.25, 0.25, 0.25);
using testing::At;
using testing::AWaypointPlanner;

struct Corridor : testing::MapRig {
  double end_x = 0.0;  // the centre x of the corridor's last free voxel

  Corridor() {
    Cast({{kStart, Vec3(30.0, 0.0, 0.0), PointScan::kMiss}});
    // The free run, by direct lookup of the voxels' centres.
    const mapping::OccupancyMap& m = map.map();
    for (double x = kStart.x(); m.State(Vec3(x, 0.25, 0.25)) == mapping::VoxelState::kFree; x += kRes) end_x = x;
  }
};

Navigator::Options BlindOptions() {
  Navigator::Options o;
  o.known_space_only = true;
  o.blind_timeout_s = 2.0;
  o.blind_repeat_m = 1.0;
  return o;
}

// A goal 3 m sideways (+y) of the corridor voxel at x: the cheapest D*+ path follows the corridor
// to x (1 per metre) and leaves it straight up the y axis there (the least length through
// unknown cells, 10000 per metre), so it stops at the face y = 0.5 of the corridor voxel at x.
// The cut keeps the last sample known: within a quarter voxel (0.125 m) before that face.
Vec3 SidewaysGoal(double x) { return Vec3(x, 3.25, 0.25); }
void ExpectEdgeBeside(const Vec3& edge, double x) {
  ASSERT_TRUE(edge.allFinite());
  EXPECT_NEAR(edge.x(), x, 1e-9);
  EXPECT_NEAR(edge.z(), 0.25, 1e-9);
  EXPECT_GE(edge.y(), 0.5 - 0.125 - 1e-9);
  EXPECT_LT(edge.y(), 0.5);
}

// The mission loop's order at a step (blind-edge rules, then the path plan); true when the goal
// was given up in either.
bool NavigatorStep(Navigator& nav, double t, const vehicle::State& s) {
  nav.SuperviseBlindEdge(t, s);
  bool dropped = nav.TakeGoalDropped();
  nav.PlanIfNeeded(t, s);
  dropped = nav.TakeGoalDropped() || dropped;
  return dropped;
}

// Rule (a) on a fresh navigator: flies the corridor to the edge of the goal sideways of its end,
// waits there and gives the goal up. Steps of 0.25 s (exact in binary). Returns when it was
// given up (-1: never within 10 s).
double GiveUpAtTheCorridorEnd(const Corridor& c, Navigator& nav) {
  nav.SetGoal(SidewaysGoal(c.end_x), /*homing=*/false, false, 0.0);
  double dropped_at = -1.0;
  Vec3 last = kStart;
  for (int k = 0; k <= 40 && dropped_at < 0.0; ++k) {
    const double t = 0.25 * k;
    // Until t = 1 s the vehicle flies the corridor (its trail), more than 1 m from the edge; from
    // t = 1 s it is at the edge.
    const double x = std::min(c.end_x, kStart.x() + (c.end_x - kStart.x()) * t);
    const Vec3 p = t < 1.0 ? Vec3(x, 0.25, 0.25) : Vec3(c.end_x, 0.4, 0.25);
    for (int j = 1; j <= 50; ++j) nav.AddToTrail(last + (p - last) * (j / 50.0));  // the flown line
    last = p;
    if (NavigatorStep(nav, t, At(p))) dropped_at = t;
  }
  return dropped_at;
}

TEST(NavigatorBlindEdge, TheCorridorIsTheOnlyKnownSpace) {
  const Corridor c;
  // The clearing ray ends 5 m from its origin, at x = 5.25 in the voxel [5, 5.5): whether that
  // last voxel is cleared is the ray caster's convention, so the run ends at its centre or the
  // one before.
  EXPECT_GE(c.end_x, 4.75 - 1e-9);
  EXPECT_LE(c.end_x, 5.25 + 1e-9);
  const mapping::OccupancyMap& m = c.map.map();
  EXPECT_EQ(m.State(Vec3(c.end_x + kRes, 0.25, 0.25)), mapping::VoxelState::kUnknown);
  for (const Vec3& off : {Vec3(0, kRes, 0), Vec3(0, -kRes, 0), Vec3(0, 0, kRes), Vec3(0, 0, -kRes)})
    for (double x = kStart.x(); x <= c.end_x; x += kRes)
      EXPECT_EQ(m.State(Vec3(x, 0.25, 0.25) + off), mapping::VoxelState::kUnknown) << x;
  EXPECT_FALSE(c.map.pending());
}

// (a) A goal whose path stops at unknown space: the path is cut at the edge, the vehicle at the
// edge waits blind_timeout_s and then the goal is given up, the edge recorded as dead.
TEST(NavigatorBlindEdge, AtTheEdgeTheVehicleWaitsTheTimeoutThenGivesTheGoalUp) {
  Corridor c;
  Navigator nav(BlindOptions(), &c.dsp, &c.map, &c.profiler, kStart);
  // The path is planned at t = 0 and stops at the edge beside the corridor's last voxel.
  nav.SetGoal(SidewaysGoal(c.end_x), false, false, 0.0);
  EXPECT_FALSE(NavigatorStep(nav, 0.0, At(kStart)));
  ExpectEdgeBeside(nav.blind_edge(), c.end_x);
  ASSERT_FALSE(nav.reference().path.empty());
  EXPECT_EQ(nav.reference().path.back(), nav.blind_edge());  // the path flown ends there
  EXPECT_TRUE(nav.has_goal());

  Navigator flown(BlindOptions(), &c.dsp, &c.map, &c.profiler, kStart);
  // The vehicle reaches the edge (within 1 m) at t = 1 s; 2 s of waiting end at t = 3 s, and the
  // first step after that, t = 3.25 s, gives the goal up.
  EXPECT_DOUBLE_EQ(GiveUpAtTheCorridorEnd(c, flown), 3.25);
  const NavigatorCounters& n = flown.counters();
  EXPECT_EQ(n.blind_stops, 1);
  EXPECT_EQ(n.unreachable_goals, 1);
  EXPECT_EQ(n.blind_repeats, 0);
  EXPECT_EQ(n.retraces, 0);  // no breadcrumb of the corridor has a path clear of unknown space
  ASSERT_EQ(flown.dead_edges().size(), 1u);
  ExpectEdgeBeside(flown.dead_edges()[0], c.end_x);
  ASSERT_EQ(n.blind_stop_events.size(), 1u);
  EXPECT_DOUBLE_EQ(n.blind_stop_events[0]["t_s"].get<double>(), 3.25);
  EXPECT_FALSE(n.blind_stop_events[0]["repeat"].get<bool>());
  EXPECT_FALSE(n.blind_stop_events[0]["homing"].get<bool>());
  EXPECT_FALSE(flown.has_goal());
  EXPECT_TRUE(flown.TakeGoalUnreachable());  // told to the planner once
  EXPECT_FALSE(flown.TakeGoalUnreachable());
  // The drop was taken by the step that gave the goal up.
  EXPECT_FALSE(flown.TakeGoalDropped());
  ASSERT_EQ(flown.reference().path.size(), 1u);  // holds position
  EXPECT_EQ(flown.reference().path[0], Vec3(c.end_x, 0.4, 0.25));
  EXPECT_FALSE(flown.blind_edge().allFinite());
}

TEST(NavigatorBlindEdge, TheWaitStartsOnlyWithinAMetreOfTheEdge) {
  Corridor c;
  Navigator nav(BlindOptions(), &c.dsp, &c.map, &c.profiler, kStart);
  nav.SetGoal(SidewaysGoal(c.end_x), false, false, 0.0);
  // 1.5 m short of the edge (along the corridor) for 10 s: never given up.
  const Vec3 short_of_edge(c.end_x - 1.5, 0.25, 0.25);
  for (int k = 0; k <= 40; ++k) ASSERT_FALSE(NavigatorStep(nav, 0.25 * k, At(short_of_edge))) << k;
  EXPECT_EQ(nav.counters().blind_stops, 0);
  EXPECT_TRUE(nav.has_goal());
  // Then about 0.5 m from it, from t = 10.25 s: given up at the first step more than 2 s later,
  // 12.5 s.
  const Vec3 near_edge(c.end_x - 0.5, 0.25, 0.25);
  double dropped_at = -1.0;
  for (int k = 41; k <= 60 && dropped_at < 0.0; ++k)
    if (NavigatorStep(nav, 0.25 * k, At(near_edge))) dropped_at = 0.25 * k;
  EXPECT_DOUBLE_EQ(dropped_at, 12.5);
  EXPECT_EQ(nav.counters().blind_stops, 1);
}

// The wait belongs to the edge: a re-plan whose path stops at the same edge (within 1 m) keeps
// it; a new goal whose path stops at an edge more than 1 m away starts it again, from when the
// vehicle comes within 1 m of that edge.
TEST(NavigatorBlindEdge, AReplanToTheSameEdgeKeepsTheWaitANewEdgeStartsItAgain) {
  Corridor c;
  Navigator nav(BlindOptions(), &c.dsp, &c.map, &c.profiler, kStart);
  nav.SetGoal(SidewaysGoal(c.end_x), false, false, 0.0);
  ASSERT_FALSE(NavigatorStep(nav, 0.0, At(kStart)));
  const Vec3 at_edge(c.end_x, 0.4, 0.25);
  // At the edge from t = 1 s; a planning call at t = 2 s re-plans the path from there.
  for (int k = 4; k <= 7; ++k) ASSERT_FALSE(NavigatorStep(nav, 0.25 * k, At(at_edge))) << k;
  nav.RequestReplanAfterPlanning();
  ASSERT_FALSE(NavigatorStep(nav, 2.0, At(at_edge)));
  ExpectEdgeBeside(nav.blind_edge(), c.end_x);
  // Still the wait from t = 1 s: given up at 3.25 s.
  double dropped_at = -1.0;
  for (int k = 9; k <= 20 && dropped_at < 0.0; ++k)
    if (NavigatorStep(nav, 0.25 * k, At(at_edge))) dropped_at = 0.25 * k;
  EXPECT_DOUBLE_EQ(dropped_at, 3.25);

  // A fresh navigator waiting at the same edge from t = 1 s gets, at t = 2 s, a goal sideways of
  // the voxel 1.5 m back: its edge is 1.5 m away, the wait there starts when the vehicle arrives,
  // at t = 4 s, and the goal is given up at the first step more than 2 s later, 6.25 s.
  Corridor c2;
  Navigator moved(BlindOptions(), &c2.dsp, &c2.map, &c2.profiler, kStart);
  moved.SetGoal(SidewaysGoal(c2.end_x), false, false, 0.0);
  ASSERT_FALSE(NavigatorStep(moved, 0.0, At(kStart)));
  for (int k = 4; k <= 7; ++k) ASSERT_FALSE(NavigatorStep(moved, 0.25 * k, At(at_edge))) << k;
  moved.SetGoal(SidewaysGoal(c2.end_x - 1.5), false, false, 0.0);
  ASSERT_FALSE(NavigatorStep(moved, 2.0, At(at_edge)));
  ExpectEdgeBeside(moved.blind_edge(), c2.end_x - 1.5);
  const Vec3 at_new_edge(c2.end_x - 1.5, 0.4, 0.25);
  dropped_at = -1.0;
  for (int k = 9; k <= 40 && dropped_at < 0.0; ++k)
    if (NavigatorStep(moved, 0.25 * k, At(k < 16 ? at_edge : at_new_edge))) dropped_at = 0.25 * k;
  EXPECT_DOUBLE_EQ(dropped_at, 6.25);
  EXPECT_EQ(moved.counters().blind_stops, 1);
  ASSERT_EQ(moved.dead_edges().size(), 1u);
  ExpectEdgeBeside(moved.dead_edges()[0], c2.end_x - 1.5);
}

// (b) A later goal whose path stops within blind_repeat_m of the dead edge is given up at once,
// where it is planned (the vehicle at the start, far from the edge); one stopping beyond
// blind_repeat_m is planned and flown as usual.
TEST(NavigatorBlindEdge, ALaterGoalStoppingNearTheDeadEdgeIsGivenUpAtOnce) {
  Corridor c;
  Navigator nav(BlindOptions(), &c.dsp, &c.map, &c.profiler, kStart);
  ASSERT_DOUBLE_EQ(GiveUpAtTheCorridorEnd(c, nav), 3.25);
  const Vec3 dead = nav.dead_edges().at(0);
  // Sideways of the voxel 0.5 m back: its edge is 0.5 m from the dead one (same y, same z).
  nav.SetGoal(SidewaysGoal(c.end_x - 0.5), false, false, 0.0);
  EXPECT_TRUE(NavigatorStep(nav, 5.0, At(kStart)));
  const NavigatorCounters& n = nav.counters();
  EXPECT_EQ(n.blind_stops, 2);
  EXPECT_EQ(n.blind_repeats, 1);
  EXPECT_EQ(n.unreachable_goals, 2);
  EXPECT_EQ(nav.dead_edges().size(), 1u);  // a repeat adds no dead edge
  ASSERT_EQ(n.blind_stop_events.size(), 2u);
  EXPECT_TRUE(n.blind_stop_events[1]["repeat"].get<bool>());
  EXPECT_DOUBLE_EQ(n.blind_stop_events[1]["t_s"].get<double>(), 5.0);
  const std::vector<double> e = n.blind_stop_events[1]["edge"].get<std::vector<double>>();
  ExpectEdgeBeside(Vec3(e[0], e[1], e[2]), c.end_x - 0.5);
  EXPECT_NEAR((Vec3(e[0], e[1], e[2]) - dead).norm(), 0.5, 1e-9);
  EXPECT_FALSE(nav.has_goal());
  EXPECT_TRUE(nav.TakeGoalUnreachable());

  // Sideways of the voxel 1.5 m back: its edge is 1.5 m from the dead one, beyond 1 m.
  nav.SetGoal(SidewaysGoal(c.end_x - 1.5), false, false, 0.0);
  EXPECT_FALSE(NavigatorStep(nav, 5.25, At(kStart)));
  EXPECT_TRUE(nav.has_goal());
  ExpectEdgeBeside(nav.blind_edge(), c.end_x - 1.5);
  EXPECT_NEAR((nav.blind_edge() - dead).norm(), 1.5, 1e-9);
  EXPECT_EQ(nav.reference().path.back(), nav.blind_edge());
  EXPECT_EQ(n.blind_stops, 2);
  EXPECT_EQ(n.blind_repeats, 1);
  EXPECT_EQ(n.unreachable_goals, 2);
}

// blind_repeat_m is the radius of the rule: the same 1.5 m edge counts as a repeat with 2 m.
TEST(NavigatorBlindEdge, TheRepeatRadiusIsBlindRepeatM) {
  Corridor c;
  Navigator::Options o = BlindOptions();
  o.blind_repeat_m = 2.0;
  Navigator nav(o, &c.dsp, &c.map, &c.profiler, kStart);
  ASSERT_DOUBLE_EQ(GiveUpAtTheCorridorEnd(c, nav), 3.25);
  nav.SetGoal(SidewaysGoal(c.end_x - 1.5), false, false, 0.0);
  EXPECT_TRUE(NavigatorStep(nav, 5.0, At(kStart)));
  EXPECT_EQ(nav.counters().blind_repeats, 1);
  // 0 switches the rule off: a later goal at the dead edge itself is flown to and waited at.
  Corridor c0;
  o.blind_repeat_m = 0.0;
  Navigator off(o, &c0.dsp, &c0.map, &c0.profiler, kStart);
  ASSERT_DOUBLE_EQ(GiveUpAtTheCorridorEnd(c0, off), 3.25);
  off.SetGoal(SidewaysGoal(c0.end_x), false, false, 0.0);
  EXPECT_FALSE(NavigatorStep(off, 5.0, At(kStart)));
  ExpectEdgeBeside(off.blind_edge(), c0.end_x);
  EXPECT_EQ(off.counters().blind_repeats, 0);
}

// (c) Homing is exempt: the way home stopping at the dead edge is flown to and waited at, and
// given up after the timeout without a new dead edge.
TEST(NavigatorBlindEdge, HomingIsExemptFromTheDeadEdgeRule) {
  Corridor c;
  Navigator nav(BlindOptions(), &c.dsp, &c.map, &c.profiler, kStart);
  ASSERT_DOUBLE_EQ(GiveUpAtTheCorridorEnd(c, nav), 3.25);
  // Home (as the path planner knows it) lies where the non-homing goal above was given up at
  // once: sideways of the voxel 0.5 m back, its path stopping 0.5 m from the dead edge.
  const Vec3 home = SidewaysGoal(c.end_x - 0.5);
  c.dsp.SetHome(home);
  nav.SetGoal(home, /*homing=*/true, false, 0.0);
  EXPECT_FALSE(NavigatorStep(nav, 5.0, At(kStart)));
  EXPECT_TRUE(nav.has_goal());
  EXPECT_TRUE(nav.going_home());
  ExpectEdgeBeside(nav.blind_edge(), c.end_x - 0.5);
  EXPECT_EQ(nav.counters().blind_stops, 1);
  EXPECT_EQ(nav.counters().blind_repeats, 0);
  // At the edge from t = 6 s: the wait ends at 8 s, the way home is given up at 8.25 s, and its
  // edge is not recorded as dead.
  const Vec3 at_edge(c.end_x - 0.5, 0.4, 0.25);
  double dropped_at = -1.0;
  for (int k = 24; k <= 60 && dropped_at < 0.0; ++k)
    if (NavigatorStep(nav, 0.25 * k, At(at_edge))) dropped_at = 0.25 * k;
  EXPECT_DOUBLE_EQ(dropped_at, 8.25);
  const NavigatorCounters& n = nav.counters();
  EXPECT_EQ(n.blind_stops, 2);
  EXPECT_EQ(n.blind_repeats, 0);
  ASSERT_EQ(n.blind_stop_events.size(), 2u);
  EXPECT_TRUE(n.blind_stop_events[1]["homing"].get<bool>());
  EXPECT_FALSE(n.blind_stop_events[1]["repeat"].get<bool>());
  EXPECT_EQ(nav.dead_edges().size(), 1u);
  EXPECT_FALSE(nav.going_home());
}

// (d) One retrace per goal and edge. The corridor with a rock voxel mapped beside it at x = 2.25
// (+y): D*+ closes the corridor cells whose box is closer than the radius to the rock's box, so the
// path from the corridor's far end back to the start runs around the rock through unknown space
// and stops where it leaves the corridor. The vehicle waits there; the retrace flies back along the
// trail past the closed cells to the first breadcrumb from which the path stays in known space.
// If the same goal's path stops at that edge again (here: the goal set afresh with the vehicle at
// the edge), the vehicle waits there once more and then gives the goal up instead of retracing
// again. Another goal at the same edge gets its own retrace.
TEST(NavigatorBlindEdge, ARetraceIsTriedOncePerGoalAndEdge) {
  Corridor c;
  const testing::Ray hit{Vec3(2.25, 0.25, 0.25), Vec3(0.0, 0.5, 0.0), PointScan::kReturn};
  c.Cast({hit, hit});
  ASSERT_EQ(c.map.map().State(Vec3(2.25, 0.75, 0.25)), mapping::VoxelState::kOccupied);
  Navigator nav(BlindOptions(), &c.dsp, &c.map, &c.profiler, kStart);
  const Vec3 far_end(c.end_x, 0.25, 0.25);
  for (int j = 0; j <= 100; ++j) nav.AddToTrail(kStart + (far_end - kStart) * (j / 100.0));  // flown out
  nav.SetGoal(kStart, false, false, 0.0);
  ASSERT_FALSE(NavigatorStep(nav, 0.0, At(far_end)));
  const Vec3 edge = nav.blind_edge();
  ASSERT_TRUE(edge.allFinite());
  EXPECT_GT(edge.x(), 2.75) << "the path leaves the corridor beyond the closed cells";
  EXPECT_EQ(nav.reference().path.back(), edge);
  for (int j = 1; j <= 50; ++j) nav.AddToTrail(far_end + (edge - far_end) * (j / 50.0));  // flown to the edge
  // At the edge from t = 0.25 s: the wait ends at 2.25 s and the step after it retraces.
  double t = 0.25;
  for (; t <= 3.0 && nav.counters().retraces == 0; t += 0.25) ASSERT_FALSE(NavigatorStep(nav, t, At(edge))) << t;
  EXPECT_DOUBLE_EQ(t, 2.75);
  ASSERT_EQ(nav.counters().retraces, 1);
  ASSERT_TRUE(nav.has_goal());
  EXPECT_FALSE(nav.blind_edge().allFinite());
  const std::vector<Vec3>& path = nav.reference().path;
  EXPECT_EQ(path.front(), edge);
  EXPECT_NEAR((path.back() - kStart).norm(), 0.0, 1e-9);
  // Back along the corridor through the closed cells: from the trail's last breadcrumb (before
  // the edge) x falls; y and z stay the corridor's.
  for (size_t i = 2; i < path.size(); ++i) EXPECT_LE(path[i].x(), path[i - 1].x() + 1e-9) << i;
  for (const Vec3& q : path) EXPECT_NEAR(q.y(), 0.25, 0.25 + 1e-9);

  // The same goal set afresh at the edge: its path stops there again, the wait starts at 3.25 s
  // and at 5.5 s, its first step more than 2 s later, the goal is given up, the edge recorded as
  // dead.
  nav.SetGoal(SidewaysGoal(1.25), false, false, 0.0);
  nav.SetGoal(kStart, false, false, 0.0);
  ASSERT_FALSE(NavigatorStep(nav, 3.0, At(edge)));
  ASSERT_TRUE(nav.blind_edge().allFinite());
  EXPECT_LE((nav.blind_edge() - edge).norm(), Navigator::kSameEdgeM);
  for (t = 3.25; t <= 8.0 && !NavigatorStep(nav, t, At(edge)); t += 0.25) {
  }
  EXPECT_DOUBLE_EQ(t, 5.5);
  const NavigatorCounters& n = nav.counters();
  EXPECT_EQ(n.retraces, 1);
  EXPECT_EQ(n.blind_stops, 1);
  EXPECT_EQ(n.blind_repeats, 0);
  ASSERT_EQ(nav.dead_edges().size(), 1u);
  EXPECT_LE((nav.dead_edges()[0] - edge).norm(), Navigator::kSameEdgeM);
  EXPECT_FALSE(nav.has_goal());

  // Another goal (in the start's voxel) stops at the now dead edge with the vehicle there: its
  // first path is flown back along the trail; set afresh, it is given up at once as a repeat.
  const Vec3 other(0.25, 0.25, 0.2);
  nav.SetGoal(other, false, false, 0.0);
  EXPECT_FALSE(NavigatorStep(nav, 5.75, At(edge)));
  EXPECT_EQ(n.retraces, 2);
  EXPECT_TRUE(nav.has_goal());
  nav.SetGoal(SidewaysGoal(1.25), false, false, 0.0);
  nav.SetGoal(other, false, false, 0.0);
  EXPECT_TRUE(NavigatorStep(nav, 6.0, At(edge)));
  EXPECT_EQ(n.retraces, 2);
  EXPECT_EQ(n.blind_stops, 2);
  EXPECT_EQ(n.blind_repeats, 1);
}

// mission.blind_probe_surfaces at take-off: the vehicle hovers in a free voxel whose neighbour
// above is free and the one above that unknown (a ray along -y at z = 0.75 clears the row
// z in [0.5, 1)); a second corridor two voxels tall, z in [1.5, 2.5), holds the goal 1.5 m
// straight above the start. Oracle by hand, the vertical climb with the body's top 0.4 m above its
// centre: without the probe the unknown run is the centre's [1, 1.5) and the top's [1, 1.5),
// together 0.9 m of climb (centre z from 0.6 to 1.5), within the two-voxel gap, and the top ends in
// the free [2, 2.5), so the path is not cut. With the probe, every
// sample's top lies in a free voxel under an unknown one or in unknown space, so the path is cut
// where the vehicle is. No scan from the hover changes that and the trail is empty (no way back, no
// other viewpoint): after the wait the goal is flown without the probe rather than given up.
TEST(NavigatorBlindEdge, AtTakeOffTheSurfaceProbeIsWaivedRatherThanTheGoalGivenUp) {
  testing::MapRig rig;
  rig.Cast({{Vec3(0.25, 0.25, 0.25), Vec3(30.0, 0.0, 0.0)},
            {Vec3(0.25, 0.25, 0.75), Vec3(0.0, -30.0, 0.0)},
            {Vec3(0.25, 0.25, 1.75), Vec3(30.0, 0.0, 0.0)},
            {Vec3(0.25, 0.25, 2.25), Vec3(30.0, 0.0, 0.0)}});
  const mapping::OccupancyMap& m = rig.map.map();
  ASSERT_EQ(m.State(Vec3(0.25, 0.25, 0.75)), mapping::VoxelState::kFree);
  ASSERT_EQ(m.State(Vec3(0.25, 0.25, 1.25)), mapping::VoxelState::kUnknown);
  ASSERT_EQ(m.State(Vec3(0.25, 0.25, 2.25)), mapping::VoxelState::kFree);
  ASSERT_EQ(m.State(Vec3(0.25, 0.25, 2.75)), mapping::VoxelState::kUnknown);
  const Vec3 goal(0.25, 0.25, 1.75);
  for (const bool probe : {false, true}) {
    SCOPED_TRACE(probe ? "probe" : "no probe");
    Navigator::Options o = BlindOptions();
    o.blind_probe_surfaces = probe;
    Navigator nav(o, &rig.dsp, &rig.map, &rig.profiler, kStart);
    nav.SetGoal(goal, false, false, 0.0);
    ASSERT_FALSE(NavigatorStep(nav, 0.0, At(kStart)));
    if (!probe) {
      EXPECT_FALSE(nav.blind_edge().allFinite());
      EXPECT_NEAR((nav.reference().path.back() - goal).norm(), 0.0, 1e-9);
      continue;
    }
    ASSERT_TRUE(nav.blind_edge().allFinite());
    EXPECT_NEAR((nav.blind_edge() - kStart).norm(), 0.0, 1e-9) << "cut where the vehicle is";
    // The wait starts at 0.25 s (the first step with the edge set) and ends 2 s later; the step at
    // 2.5 s waives the probe and re-plans (the loop leaves with t one step on).
    double t = 0.25;
    for (; t <= 4.0 && nav.counters().surface_waivers == 0; t += 0.25)
      ASSERT_FALSE(NavigatorStep(nav, t, At(kStart))) << t;
    EXPECT_DOUBLE_EQ(t, 2.75);
    const NavigatorCounters& n = nav.counters();
    EXPECT_EQ(n.surface_waivers, 1);
    EXPECT_EQ(n.blind_stops, 0);
    EXPECT_EQ(n.unreachable_goals, 0);
    EXPECT_TRUE(nav.has_goal());
    EXPECT_TRUE(nav.dead_edges().empty());
    EXPECT_FALSE(nav.blind_edge().allFinite());
    EXPECT_NEAR((nav.reference().path.back() - goal).norm(), 0.0, 1e-9);
    // A new goal probes again: the path from the start is cut there once more.
    nav.SetGoal(goal + Vec3(0.0, 0.0, -1e-3), false, false, 0.0);
    ASSERT_FALSE(NavigatorStep(nav, t, At(kStart)));
    EXPECT_NEAR((nav.blind_edge() - kStart).norm(), 0.0, 1e-9);
  }
  // The same wait for a vehicle that has flown back to the start along the corridor from x = 2.25:
  // it has seen from elsewhere, so the goal is given up as at any blind edge (every breadcrumb's
  // path climbs the same blind column, so no retrace either).
  Navigator::Options o = BlindOptions();
  o.blind_probe_surfaces = true;
  Navigator flown(o, &rig.dsp, &rig.map, &rig.profiler, kStart);
  const Vec3 far(2.25, 0.25, 0.25);
  for (int j = 0; j <= 40; ++j) flown.AddToTrail(far + (kStart - far) * (j / 40.0));
  flown.SetGoal(goal, false, false, 0.0);
  double t = 0.0;
  for (; t <= 4.0 && !NavigatorStep(flown, t, At(kStart)); t += 0.25) {
  }
  EXPECT_DOUBLE_EQ(t, 2.5);
  EXPECT_EQ(flown.counters().surface_waivers, 0);
  EXPECT_EQ(flown.counters().blind_stops, 1);
  EXPECT_EQ(flown.counters().retraces, 0);
  EXPECT_FALSE(flown.has_goal());
}

// ---- Navigator: the progress timeout -----------------------------------------------------------

// The livelock built on purpose: the goal sideways of the corridor's end is found at every plan,
// through unknown space, and its path stops at the edge beside the corridor's end; the vehicle
// turns back and forth between the corridor voxels x = 1.25 and 1.75, more than 1 m short of the
// edge, so the blind-edge wait never starts. Oracle: the D*+ path from the vehicle's voxel follows
// the corridor to the goal's x and leaves it straight up y (SidewaysGoal), so its length is
// (x_goal - x) + 3 m, by hand: 0.5 m shorter at x = 1.75 than at x = 1.25, never the 1 m that
// counts as progress. The first plan (t = 0, x = 1.25) is the mark; a plan every second (a
// planning call each second); the goal is given up at the first plan more than
// progress_timeout_s after the mark.
Navigator::Options ProgressOptions(double timeout_s) {
  Navigator::Options o = BlindOptions();
  o.progress_timeout_s = timeout_s;
  return o;
}
double PathBesideTheCorridor(double x_goal, double x) { return (x_goal - x) + 3.0; }
Vec3 TurningBetween(int second) { return Vec3(second % 2 == 0 ? 1.25 : 1.75, 0.25, 0.25); }

// Steps of 1 s from `from_s` to `to_s` with a planning call at each; the vehicle where `at` says.
// Returns when the goal was given up (-1: never).
template <class At_>
double FlyPlanningEachSecond(Navigator& nav, int from_s, int to_s, At_ at) {
  for (int k = from_s; k <= to_s; ++k) {
    nav.RequestReplanAfterPlanning();
    if (NavigatorStep(nav, k, At(at(k)))) return k;
  }
  return -1.0;
}

TEST(NavigatorProgress, AVehicleTurningShortOfTheEdgeGivesTheGoalUpAfterTheTimeout) {
  Corridor c;
  Navigator nav(ProgressOptions(10.0), &c.dsp, &c.map, &c.profiler, kStart);
  const Vec3 goal = SidewaysGoal(c.end_x);
  nav.SetGoal(goal, false, false, 0.0);
  // A path is found at every plan, cut at the edge beside the corridor's end.
  ASSERT_FALSE(NavigatorStep(nav, 0.0, At(TurningBetween(0))));
  ExpectEdgeBeside(nav.blind_edge(), c.end_x);
  EXPECT_DOUBLE_EQ(FlyPlanningEachSecond(nav, 1, 40, TurningBetween), 11.0);
  const NavigatorCounters& n = nav.counters();
  EXPECT_EQ(n.progress_timeouts, 1);
  EXPECT_EQ(n.unreachable_goals, 1);
  EXPECT_EQ(n.blind_stops, 0);  // never within 1 m of the edge
  EXPECT_FALSE(nav.has_goal());
  EXPECT_TRUE(nav.TakeGoalUnreachable());  // told to the planner
  EXPECT_EQ(nav.goal(), goal);             // as the goal given up (the planner's last_goal)
  ASSERT_EQ(n.progress_timeout_events.size(), 1u);
  const auto& e = n.progress_timeout_events[0];
  EXPECT_DOUBLE_EQ(e["t_s"].get<double>(), 11.0);
  EXPECT_DOUBLE_EQ(e["mark_t_s"].get<double>(), 0.0);
  EXPECT_NEAR(e["mark_path_m"].get<double>(), PathBesideTheCorridor(c.end_x, 1.25), 1e-9);
  EXPECT_NEAR(e["path_m"].get<double>(), PathBesideTheCorridor(c.end_x, 1.75), 1e-9);
  EXPECT_EQ(nav.reference().path.size(), 1u);  // holds position until the planner answers
}

// The mark belongs to the goal: a new goal (sideways of the voxel 0.5 m back) at t = 8 s is a new
// mark, so the livelock on it is given up at 19 s, not 11 s.
TEST(NavigatorProgress, ANewGoalIsANewMark) {
  Corridor c;
  Navigator nav(ProgressOptions(10.0), &c.dsp, &c.map, &c.profiler, kStart);
  nav.SetGoal(SidewaysGoal(c.end_x), false, false, 0.0);
  ASSERT_DOUBLE_EQ(FlyPlanningEachSecond(nav, 0, 7, TurningBetween), -1.0);
  nav.SetGoal(SidewaysGoal(c.end_x - 0.5), false, false, 0.0);
  EXPECT_DOUBLE_EQ(FlyPlanningEachSecond(nav, 8, 40, TurningBetween), 19.0);
  // The same goal sent again keeps the mark.
  Corridor c2;
  Navigator same(ProgressOptions(10.0), &c2.dsp, &c2.map, &c2.profiler, kStart);
  same.SetGoal(SidewaysGoal(c2.end_x), false, false, 0.0);
  ASSERT_DOUBLE_EQ(FlyPlanningEachSecond(same, 0, 7, TurningBetween), -1.0);
  same.SetGoal(SidewaysGoal(c2.end_x), false, false, 0.0);
  EXPECT_DOUBLE_EQ(FlyPlanningEachSecond(same, 8, 40, TurningBetween), 11.0);
}

// Where it must not fire: a vehicle coming nearer at 0.2 m/s (1 m of path every 5 s, under the
// 10 s timeout) up to 1.5 m short of the edge; one waiting at a goal it has reached (a path no
// longer than the goal tolerance); homing; and the rule switched off (0).
TEST(NavigatorProgress, ProgressArrivalHomingAndOffNeverGiveUp) {
  {
    Corridor c;
    Navigator nav(ProgressOptions(10.0), &c.dsp, &c.map, &c.profiler, kStart);
    nav.SetGoal(SidewaysGoal(c.end_x), false, false, 0.0);
    const double stop_x = c.end_x - 1.5;
    EXPECT_DOUBLE_EQ(
        FlyPlanningEachSecond(nav, 0, 15, [&](int k) { return Vec3(std::min(0.25 + 0.2 * k, stop_x), 0.25, 0.25); }),
        -1.0);
    EXPECT_EQ(nav.counters().progress_timeouts, 0);
  }
  {
    Corridor c;
    Navigator nav(ProgressOptions(10.0), &c.dsp, &c.map, &c.profiler, kStart);
    const Vec3 goal(2.25, 0.25, 0.25);  // a corridor voxel: the path from there is 0 m
    nav.SetGoal(goal, false, false, 0.0);
    EXPECT_DOUBLE_EQ(FlyPlanningEachSecond(nav, 0, 40, [&](int) { return goal; }), -1.0);
  }
  {
    Corridor c;
    Navigator nav(ProgressOptions(10.0), &c.dsp, &c.map, &c.profiler, kStart);
    const Vec3 home(4.25, 0.25, 0.25);  // a corridor voxel 2.5 to 3 m from the turning vehicle
    c.dsp.SetHome(home);
    nav.SetGoal(home, /*homing=*/true, false, 0.0);
    EXPECT_DOUBLE_EQ(FlyPlanningEachSecond(nav, 0, 40, TurningBetween), -1.0);
    EXPECT_TRUE(nav.going_home());
  }
  {
    Corridor c;
    Navigator nav(ProgressOptions(0.0), &c.dsp, &c.map, &c.profiler, kStart);
    nav.SetGoal(SidewaysGoal(c.end_x), false, false, 0.0);
    EXPECT_DOUBLE_EQ(FlyPlanningEachSecond(nav, 0, 100, TurningBetween), -1.0);
    EXPECT_EQ(nav.counters().progress_timeouts, 0);
  }
}

// ---- Schedule --------------------------------------------------------------------------------

TEST(Schedule, StepsPerRoundsToTheNearestWholeStepAndAtLeastOne) {
  EXPECT_EQ(StepsPer(0.1, 0.01), 10);
  EXPECT_EQ(StepsPer(1.0 / 3.0, 0.01), 33);    // 33.3
  EXPECT_EQ(StepsPer(1.0 / 15.0, 0.004), 17);  // 16.7
  EXPECT_EQ(StepsPer(0.625, 0.25), 3);         // 2.5 exactly: half away from zero
  EXPECT_EQ(StepsPer(0.375, 0.25), 2);         // 1.5 exactly
  EXPECT_EQ(StepsPer(0.001, 0.01), 1);         // 0.1 rounds to 0: at least one
  EXPECT_EQ(StepsPer(0.0, 0.01), 1);
}

TEST(Schedule, RatesOfAFewStepSizes) {
  // 100 Hz dynamics, a 10 Hz sensor, 20 Hz control, 10 Hz trajectory, 90 s.
  Schedule s = Schedule::Of(0.01, 10.0, 20.0, 10.0, 90.0);
  EXPECT_EQ(s.sensor_every, 10);
  EXPECT_EQ(s.control_every, 5);
  EXPECT_EQ(s.log_every, 100);
  EXPECT_EQ(s.traj_every, 10);
  EXPECT_EQ(s.total_steps, 9000);
  // 250 Hz dynamics: a 15 Hz sensor every 16.7 -> 17 steps, 50 Hz control every 5, 25 Hz
  // trajectory every 10, a row every 250 steps; 60 s are 15000 steps.
  s = Schedule::Of(0.004, 15.0, 50.0, 25.0, 60.0);
  EXPECT_EQ(s.sensor_every, 17);
  EXPECT_EQ(s.control_every, 5);
  EXPECT_EQ(s.log_every, 250);
  EXPECT_EQ(s.traj_every, 10);
  EXPECT_EQ(s.total_steps, 15000);
  // 4 Hz dynamics: a 10 Hz sensor and 20 Hz control run every step (at least one), a 1.5 Hz
  // trajectory every 2.67 -> 3 steps; 10.125 s are 40.5 -> 41 steps (half away from zero).
  s = Schedule::Of(0.25, 10.0, 20.0, 1.5, 10.125);
  EXPECT_EQ(s.sensor_every, 1);
  EXPECT_EQ(s.control_every, 1);
  EXPECT_EQ(s.log_every, 4);
  EXPECT_EQ(s.traj_every, 3);
  EXPECT_EQ(s.total_steps, 41);
  // Time is k * dt, not a running sum (9000 additions of 0.01 drift off 90 s by rounding);
  // Due is every n-th step from step 0.
  EXPECT_EQ(s.TimeOf(41), 10.25);
  EXPECT_EQ(Schedule::Of(0.01, 10, 20, 10, 90).TimeOf(9000), 90.0);
  EXPECT_TRUE(Schedule::Due(0, 3));
  EXPECT_FALSE(Schedule::Due(1, 3));
  EXPECT_FALSE(Schedule::Due(2, 3));
  EXPECT_TRUE(Schedule::Due(3, 3));
}

// ---- Plant -----------------------------------------------------------------------------------

// A closed box room as the true rock.
struct BoxRoom {
  Vec3 lo, hi;
  world::EmbreeScene scene;
  BoxRoom(const Vec3& l, const Vec3& h) : lo(l), hi(h), scene(testing::Room(l, h)) {}
  // The distance from an inside point to the nearest wall, in closed form.
  double Clearance(const Vec3& p) const { return std::min((p - lo).minCoeff(), (hi - p).minCoeff()); }
};

vehicle::Command Thrust(double t_mps2) {
  vehicle::Command c = vehicle::Command::Hover();
  c.thrust_mps2 = t_mps2;
  return c;
}

// Level, from rest, thrust g + a: v̇z = a − Az·vz, so the climb is
// z(t) − z0 = (a/Az)·t − (a/Az²)·(1 − e^(−Az·t)), and vz(t) = (a/Az)·(1 − e^(−Az·t)).
double ClimbOf(double a, double drag, double t) {
  return a / drag * t - a / (drag * drag) * (1.0 - std::exp(-drag * t));
}

TEST(Plant, AContactIsRecordedOnceAndPushOutKeepsTheBodyOutOfTheRock) {
  // Climbing at full thrust into the ceiling z = 30 of a box room from z = 28: the contact is a
  // ceiling (the normal from the rock to the body points down), recorded once with its depth and
  // length. Pushed out, the body never gets closer than its radius less one step's travel, and
  // stays under the ceiling; without the push-out it passes through.
  const BoxRoom room(Vec3(-10, -10, 0), Vec3(10, 10, 30));
  vehicle::VehicleOptions vo;
  const double dt = 0.01;
  for (bool push : {true, false}) {
    Plant plant(vo, At(Vec3(0, 0, 28)), room.scene, 100.0, push);
    int began = 0;
    double top = 0.0;
    for (int k = 0; k < 600; ++k) {
      const Plant::StepResult r = plant.Step(Thrust(2.0 * kGravity), k * dt, dt);
      began += r.contact_began;
      top = std::max(top, plant.state().p.z());
    }
    if (push) {
      EXPECT_EQ(began, 1);
      ASSERT_EQ(plant.contacts().size(), 1u);
      const Contact& c = plant.contacts()[0];
      EXPECT_EQ(c.surface, "ceiling");
      EXPECT_NEAR(c.normal.z(), -1.0, 1e-6);
      EXPECT_NEAR(c.rock.z(), 30.0, 1e-4);
      EXPECT_LT(c.clearance_m, vo.radius_m);
      EXPECT_LE(c.min_clearance_m, c.clearance_m);
      EXPECT_NEAR(c.duration_s, plant.collisions() * dt, 1e-9);
      EXPECT_LE(top, 30.0 - vo.radius_m + 0.1);  // one step of travel past the push-out point at most
      EXPECT_LE(plant.state().p.z(), 30.0 - vo.radius_m + 1e-9);
    } else {
      EXPECT_GT(top, 30.0);  // flown through the ceiling
    }
  }
  EXPECT_STREQ(SurfaceKind(Vec3(0, 0, 1)), "floor");
  EXPECT_STREQ(SurfaceKind(Vec3(1, 0, 0)), "wall");
  EXPECT_STREQ(SurfaceKind(Vec3(0, 0.6, -0.8)), "ceiling");
}

TEST(Plant, DistanceIsTheSumOfTheStepLengths) {
  const BoxRoom room(Vec3(-10, -10, 0), Vec3(10, 10, 30));
  vehicle::VehicleOptions vo;
  const double dt = 0.01;
  // Hovering from rest: the vehicle does not move.
  {
    Plant plant(vo, At(Vec3(0, 0, 5)), room.scene, 100.0);
    for (int k = 0; k < 200; ++k) plant.Step(vehicle::Command::Hover(), k * dt, dt);
    EXPECT_EQ(plant.distance_m(), 0.0);
    EXPECT_EQ(plant.state().p, Vec3(0, 0, 5));
  }
  // A constant thrust of g + 1 for 4 s: a straight climb of z(4) − z0 (closed form), which is
  // also the sum of the steps' lengths.
  Plant plant(vo, At(Vec3(0, 0, 5)), room.scene, 100.0);
  double sum = 0.0;
  Vec3 before = plant.state().p;
  for (int k = 0; k < 400; ++k) {
    plant.Step(Thrust(kGravity + 1.0), k * dt, dt);
    sum += (plant.state().p - before).norm();
    before = plant.state().p;
  }
  const double climb = ClimbOf(1.0, vo.drag_z_per_s, 4.0);
  EXPECT_NEAR(plant.state().p.z() - 5.0, climb, 1e-6);
  EXPECT_NEAR(plant.distance_m(), climb, 1e-6);
  EXPECT_NEAR(plant.distance_m(), sum, 1e-12);
  EXPECT_EQ(plant.collisions(), 0);
}

TEST(Plant, MeanYawRateOverTheStepsSinceTheLastCall) {
  const BoxRoom room(Vec3(-10, -10, 0), Vec3(10, 10, 30));
  vehicle::VehicleOptions vo;  // max_yaw_rate_rad_s = 1
  vehicle::State s = At(Vec3(0, 0, 5));
  s.yaw = 3.0;  // turning through +-pi on the way
  Plant plant(vo, s, room.scene, 100.0);
  EXPECT_EQ(plant.TakeMeanYawRate(), 0.0);  // no steps yet
  vehicle::Command turn = vehicle::Command::Hover();
  turn.yaw_rate_ref_rad_s = 0.5;
  for (int k = 0; k < 100; ++k) plant.Step(turn, k * 0.01, 0.01);
  EXPECT_NEAR(plant.TakeMeanYawRate(), 0.5, 1e-9);
  turn.yaw_rate_ref_rad_s = -2.0;  // clamped to 1 rad/s
  for (int k = 100; k < 150; ++k) plant.Step(turn, k * 0.01, 0.01);
  EXPECT_NEAR(plant.TakeMeanYawRate(), 1.0, 1e-9);
  EXPECT_EQ(plant.TakeMeanYawRate(), 0.0);
}

TEST(Plant, StuckAfterTheTimeoutWithoutProgressNotWithIt) {
  const BoxRoom room(Vec3(-10, -10, 0), Vec3(10, 10, 30));
  vehicle::VehicleOptions vo;
  // Hovering with a 0.5 s timeout and steps of 1/64 s: the step from t = 32/64 = 0.5 s has not
  // yet exceeded it; the next one, from 33/64 s, is stuck, and so is every one after.
  const double dt = 1.0 / 64.0;
  Plant hover(vo, At(Vec3(0, 0, 5)), room.scene, 0.5);
  int first_stuck = -1;
  for (int k = 0; k < 64; ++k) {
    const bool stuck = hover.Step(vehicle::Command::Hover(), k * dt, dt).stuck;
    if (stuck && first_stuck < 0) first_stuck = k;
    if (first_stuck >= 0) {
      EXPECT_TRUE(stuck) << k;
    }
  }
  EXPECT_EQ(first_stuck, 33);
  // Climbing at g + 1 with a 2 s timeout: the first 0.5 m take about 1.03 s (z(t) above), each
  // later 0.5 m less; never stuck in 6 s.
  ASSERT_GT(ClimbOf(1.0, vo.drag_z_per_s, 1.5), 0.5);
  Plant climb(vo, At(Vec3(0, 0, 5)), room.scene, 2.0);
  for (int k = 0; k < 600; ++k) ASSERT_FALSE(climb.Step(Thrust(kGravity + 1.0), k * 0.01, 0.01).stuck) << k;
  EXPECT_NEAR(climb.state().p.z(), 5.0 + ClimbOf(1.0, vo.drag_z_per_s, 6.0), 1e-6);
}

TEST(Plant, ACollisionIsFlaggedWithinTheRadiusOfAWall) {
  const BoxRoom room(Vec3(0, 0, 0), Vec3(6, 6, 6));
  vehicle::VehicleOptions vo;  // radius 0.4 m
  ASSERT_EQ(vo.radius_m, 0.4);
  // 0.3 m from the wall x = 0: in collision at the first step, clearance 0.3 m.
  {
    Plant plant(vo, At(Vec3(0.3, 3, 3)), room.scene, 100.0);
    const Plant::StepResult r = plant.Step(vehicle::Command::Hover(), 0.0, 0.01);
    EXPECT_TRUE(r.collision);
    EXPECT_NEAR(r.clearance_m, 0.3, 1e-5);
    EXPECT_EQ(plant.collisions(), 1);
  }
  // 0.5 m from it: clear.
  {
    Plant plant(vo, At(Vec3(0.5, 3, 3)), room.scene, 100.0);
    EXPECT_FALSE(plant.Step(vehicle::Command::Hover(), 0.0, 0.01).collision);
    EXPECT_EQ(plant.collisions(), 0);
    EXPECT_NEAR(plant.Clearance(), 0.5, 1e-5);
  }
  // Climbing at g + 1 from 1.4 m under the ceiling: the body reaches within 0.4 m of it when the
  // climb reaches 1 m, at t* (closed form, by Newton here); the first step ending after t* is the
  // first collision, and every step after it collides too.
  double t_star = 1.5;
  for (int i = 0; i < 50; ++i) {
    const double f = ClimbOf(1.0, vo.drag_z_per_s, t_star) - 1.0;
    const double df = (1.0 - std::exp(-vo.drag_z_per_s * t_star)) / vo.drag_z_per_s;  // vz(t*)
    t_star -= f / df;
  }
  const double dt = 0.01;
  const int first_expected = static_cast<int>(std::ceil(t_star / dt)) - 1;  // the step ending past t*
  // t* is not at a step's end, where the float mesh could tip the comparison either way.
  ASSERT_GT(t_star / dt - std::floor(t_star / dt), 1e-3);
  Plant plant(vo, At(Vec3(3, 3, 4.6)), room.scene, 100.0);
  int first = -1, flagged = 0;
  for (int k = 0; k < first_expected + 20; ++k) {
    const Plant::StepResult r = plant.Step(Thrust(kGravity + 1.0), k * dt, dt);
    const double truth = room.Clearance(plant.state().p);
    EXPECT_EQ(r.collision, truth < vo.radius_m) << k;
    if (r.collision) {
      ++flagged;
      if (first < 0) first = k;
      EXPECT_NEAR(r.clearance_m, truth, 1e-5) << k;
      EXPECT_LT(r.clearance_m, vo.radius_m);
    }
  }
  EXPECT_EQ(first, first_expected);
  EXPECT_EQ(flagged, 20);
  EXPECT_EQ(plant.collisions(), 20);
  EXPECT_NEAR(plant.min_clearance(), room.Clearance(plant.state().p), 1e-5);
}

// ---- MapStage --------------------------------------------------------------------------------

// Scans of a box room from three poses (analytic ray casting), through a map stage in each mode.
const Aabb kRoom{Vec3(0, 0, 0), Vec3(8, 6, 4)};

world::GroundTruth RoomTruth() {
  // The room voxelised at the map's resolution, every voxel reachable.
  world::GroundTruth gt;
  gt.resolution_m = kRes;
  gt.dims = Eigen::Vector3i(16, 12, 8);
  gt.cells = world::BrickedGrid::Uniform(gt.dims, world::GroundTruth::kReachable);
  gt.free_voxels = gt.reachable_voxels = 16 * 12 * 8;
  gt.volume_m3 = gt.reachable_voxels * kRes * kRes * kRes;
  return gt;
}

Iso3 SensorPose(const Vec3& p, double yaw) {
  Iso3 T = Iso3::Identity();
  T.linear() = RotationRPY(0.0, 0.0, yaw);
  T.translation() = p;
  return T;
}

struct RoomRun {
  std::vector<double> listener_t;       // the join time of each finished update
  std::vector<size_t> listener_scans;   // the scans in the map at each
  std::vector<int64_t> listener_known;  // known_reachable at each
  std::string tree;                     // the final tree, OctoMap's full format
  int64_t known_reachable = 0;
  int64_t known_by_lookup = 0;  // the room's voxels the final map knows, looked up
  size_t surface_voxels = 0;
  std::vector<double> costs;  // the D*+ cell costs over the room
  double map_wait_after_end = -1;
  int listener_calls_after_extra_join = -1;
  std::string tree_after_extra_join;
};

RoomRun FlyRoomScans(bool pipeline, bool parallel) {
  RoomRun out;
  Profiler profiler;
  const world::GroundTruth truth = RoomTruth();
  auto planner = AWaypointPlanner();
  planning::DStarPlus dsp{planning::DStarPlusOptions{}};
  mapping::MapOptions mo;
  mo.resolution_m = kRes;
  MapStage map({.pipeline = pipeline, .parallel_stages = parallel, .resolution_m = kRes}, mo, kRoom, truth,
               planner.get(), &dsp, &profiler);
  map.set_listener([&](double t, const MapUpdateTimes&) {
    out.listener_t.push_back(t);
    out.listener_scans.push_back(map.map().num_scans());
    out.listener_known.push_back(map.known_reachable());
  });
  mapping::analytic::LidarPattern pattern;
  pattern.azimuth_steps = 360;
  const std::vector<Vec3> dirs = mapping::analytic::RayDirections(pattern);
  const Vec3 poses[3] = {Vec3(2, 3, 2), Vec3(4.2, 2.5, 1.6), Vec3(6.1, 3.7, 2.4)};
  for (uint64_t i = 0; i < 3; ++i) {
    PointScan& scan = map.ScanBuffer(i);
    scan = mapping::analytic::ScanBox(kRoom, SensorPose(poses[i], 0.4 * i), dirs, pattern.max_range_m);
    map.Submit(scan, At(poses[i]), 1.0 + i);
    // Without the pipeline the update is finished before Submit returns.
    EXPECT_EQ(map.pending(), pipeline);
  }
  map.Join(3.5);
  EXPECT_FALSE(map.pending());
  std::ostringstream tree;
  map.map().tree().write(tree);
  out.tree = tree.str();
  out.known_reachable = map.known_reachable();
  out.surface_voxels = map.surface().num_voxels();
  for (double z = 0.25; z < 4; z += kRes)
    for (double y = 0.25; y < 6; y += kRes)
      for (double x = 0.25; x < 8; x += kRes) {
        out.costs.push_back(dsp.CellCostAt(Vec3(x, y, z)));
        out.known_by_lookup += map.map().State(Vec3(x, y, z)) != mapping::VoxelState::kUnknown;
      }
  // Nothing pending: a join does nothing (no listener call, no wait, the same map).
  out.map_wait_after_end = profiler.stages.map_wait;
  map.Join(4.0);
  out.listener_calls_after_extra_join = static_cast<int>(out.listener_t.size());
  std::ostringstream again;
  map.map().tree().write(again);
  out.tree_after_extra_join = again.str();
  EXPECT_EQ(profiler.stages.map_wait, out.map_wait_after_end);
  return out;
}

TEST(MapStage, SerialParallelAndPipelinedGiveTheSameMap) {
  const RoomRun serial = FlyRoomScans(false, false);
  const RoomRun parallel = FlyRoomScans(false, true);
  const RoomRun pipelined = FlyRoomScans(true, true);
  const RoomRun pipelined_serial = FlyRoomScans(true, false);
  ASSERT_FALSE(serial.tree.empty());
  // The tally against its oracle: the voxels of the room (all reachable) the final map knows.
  EXPECT_EQ(serial.known_reachable, serial.known_by_lookup);
  EXPECT_GT(serial.known_by_lookup, 16 * 12 * 8 / 2);  // three scans from inside see most of the room
  for (const RoomRun* r : {&parallel, &pipelined, &pipelined_serial}) {
    EXPECT_EQ(r->tree, serial.tree);
    EXPECT_EQ(r->known_reachable, serial.known_reachable);
    EXPECT_EQ(r->surface_voxels, serial.surface_voxels);
    EXPECT_EQ(r->costs, serial.costs);
    EXPECT_EQ(r->listener_known, serial.listener_known);
  }
}

TEST(MapStage, TheListenerHearsEachFinishedUpdateOnceInOrder) {
  // Without the pipeline each update finishes within its own Submit, at the scan's time; with it,
  // at the next scan's Submit, the last at the final Join.
  const RoomRun serial = FlyRoomScans(false, false);
  const RoomRun parallel = FlyRoomScans(false, true);
  const RoomRun pipelined = FlyRoomScans(true, true);
  const RoomRun pipelined_serial = FlyRoomScans(true, false);
  for (const RoomRun* r : {&serial, &parallel}) {
    EXPECT_EQ(r->listener_t, (std::vector<double>{1.0, 2.0, 3.0}));
  }
  for (const RoomRun* r : {&pipelined, &pipelined_serial}) {
    EXPECT_EQ(r->listener_t, (std::vector<double>{2.0, 3.0, 3.5}));
  }
  for (const RoomRun* r : {&serial, &parallel, &pipelined, &pipelined_serial}) {
    EXPECT_EQ(r->listener_scans, (std::vector<size_t>{1, 2, 3}));
    // The tally only grows.
    ASSERT_EQ(r->listener_known.size(), 3u);
    EXPECT_LE(r->listener_known[0], r->listener_known[1]);
    EXPECT_LE(r->listener_known[1], r->listener_known[2]);
    // A join with nothing pending calls nobody and changes nothing.
    EXPECT_EQ(r->listener_calls_after_extra_join, 3);
    EXPECT_EQ(r->tree_after_extra_join, r->tree);
  }
}

// ---- Recorder --------------------------------------------------------------------------------

// The recorder beside a map stage of the room, as the loop wires them: finished updates reach the
// recorder's pending row through the listener.
struct RecorderRig {
  Scenario scenario;
  world::World world;
  world::GroundTruth truth = RoomTruth();
  Profiler profiler;
  Stopwatch wall;
  std::unique_ptr<exploration::ExplorationPlanner> planner = AWaypointPlanner();
  planning::DStarPlus dsp{planning::DStarPlusOptions{}};
  MapStage map;
  Recorder recorder;
  explicit RecorderRig(bool pipeline)
      : map({.pipeline = pipeline, .parallel_stages = pipeline, .resolution_m = kRes}, RoomMapOptions(), kRoom, truth,
            planner.get(), &dsp, &profiler),
        recorder(scenario, world, truth, map, *planner, &profiler, wall,
                 testing::FreshDir(pipeline ? "recorder_pipelined" : "recorder_serial"), {}) {
    scenario.mission.checkpoints_s = {1.0, 5.0};
    map.set_listener([this](double, const MapUpdateTimes& times) { recorder.OnMapFinished(times); });
  }
  static mapping::MapOptions RoomMapOptions() {
    mapping::MapOptions o;
    o.resolution_m = kRes;
    return o;
  }
  void Scan(uint64_t i, const Vec3& p, double t) {
    mapping::analytic::LidarPattern pattern;
    pattern.azimuth_steps = 360;
    PointScan& scan = map.ScanBuffer(i);
    scan = mapping::analytic::ScanBox(kRoom, SensorPose(p, 0.0), mapping::analytic::RayDirections(pattern),
                                      pattern.max_range_m);
    map.Submit(scan, At(p), t);
  }
};

// The map columns of a row, from the map and the truth as they are now (coverage: the mapped
// free volume over the reachable volume; coverage_known: the known reachable voxels over all).
void ExpectMapColumnsOfNow(const TimeseriesRow& r, const RecorderRig& rig) {
  const mapping::VolumeStats v = rig.map.map().TrackedVolumes();
  EXPECT_EQ(r.explored_volume_m3, v.explored_volume_m3);
  EXPECT_EQ(r.free_volume_m3, v.free_volume_m3);
  EXPECT_EQ(r.occupied_volume_m3, v.occupied_volume_m3);
  EXPECT_DOUBLE_EQ(r.coverage, v.free_volume_m3 / (16 * 12 * 8 * kRes * kRes * kRes));
  EXPECT_DOUBLE_EQ(r.coverage_known, static_cast<double>(rig.map.known_reachable()) / (16 * 12 * 8));
  EXPECT_EQ(r.surface_volume_m3, rig.map.surface().volume_m3());
}

// A row logged while its scan's update runs beside the flight (map_pipeline) waits, and is filled
// at the next join with the map of the scans up to the row: the row the serial loop logs. The
// checkpoint at 1 s is taken from that row; the one at 5 s, after the mission's end at 2 s, keeps
// the final row's values, marked not reached.
TEST(Recorder, APendingRowIsFilledAtTheJoinWithTheMapAtTheRow) {
  const BoxRoom room(kRoom.min, kRoom.max);
  vehicle::VehicleOptions vo;
  TimeseriesRow rows[2][2];
  for (const bool pipeline : {false, true}) {
    RecorderRig rig(pipeline);
    Plant plant(vo, At(Vec3(2, 3, 2)), room.scene, 100.0);
    rig.Scan(0, Vec3(2, 3, 2), 0.0);
    for (int k = 0; k < 100; ++k) plant.Step(vehicle::Command::Hover(), k * 0.01, 0.01);
    rig.recorder.LogRow(1.0, false, plant);
    EXPECT_EQ(rig.recorder.row_pending(), pipeline);
    EXPECT_EQ(rig.recorder.checkpoints().size(), pipeline ? 0u : 1u);
    if (!pipeline) ExpectMapColumnsOfNow(rig.recorder.series().back(), rig);
    // The next scan's Submit joins the pending update first: the row is filled before scan 1
    // enters the map.
    rig.Scan(1, Vec3(6, 2, 1.5), 1.5);
    EXPECT_FALSE(rig.recorder.row_pending());
    rows[pipeline][0] = rig.recorder.series().back();
    ASSERT_EQ(rig.recorder.checkpoints().size(), 1u);
    const nlohmann::json& c1 = rig.recorder.checkpoints()[0];
    EXPECT_EQ(c1["t_s"].get<double>(), 1.0);
    EXPECT_TRUE(c1["reached"].get<bool>());
    EXPECT_EQ(c1["explored_volume_m3"].get<double>(), rows[pipeline][0].explored_volume_m3);
    // The end at 2 s (after the final join, as the loop does): a last row then, the 5 s checkpoint
    // not reached, with that row's values.
    rig.map.Join(2.0);
    rig.recorder.Finish(2.0, plant);
    ASSERT_EQ(rig.recorder.series().size(), 2u);
    rows[pipeline][1] = rig.recorder.series().back();
    EXPECT_EQ(rows[pipeline][1].t_s, 2.0);
    ExpectMapColumnsOfNow(rows[pipeline][1], rig);
    ASSERT_EQ(rig.recorder.checkpoints().size(), 2u);
    const nlohmann::json& c5 = rig.recorder.checkpoints()[1];
    EXPECT_EQ(c5["t_s"].get<double>(), 5.0);
    EXPECT_FALSE(c5["reached"].get<bool>());
    EXPECT_EQ(c5["explored_volume_m3"].get<double>(), rows[pipeline][1].explored_volume_m3);
    EXPECT_EQ(rows[pipeline][0].distance_m, 0.0);  // hovering
  }
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(rows[1][i].explored_volume_m3, rows[0][i].explored_volume_m3) << i;
    EXPECT_EQ(rows[1][i].free_volume_m3, rows[0][i].free_volume_m3) << i;
    EXPECT_EQ(rows[1][i].coverage, rows[0][i].coverage) << i;
    EXPECT_EQ(rows[1][i].coverage_known, rows[0][i].coverage_known) << i;
    EXPECT_EQ(rows[1][i].surface_volume_m3, rows[0][i].surface_volume_m3) << i;
    EXPECT_EQ(rows[1][i].map_memory_mb, rows[0][i].map_memory_mb) << i;
  }
  // The second scan mapped more of the room.
  EXPECT_GT(rows[0][1].explored_volume_m3, rows[0][0].explored_volume_m3);
}

// ---- GoalStage -------------------------------------------------------------------------------

// A planner that answers a fixed script of decisions, one per call, and notes when it was called.
class ScriptedPlanner final : public exploration::ExplorationPlanner {
 public:
  explicit ScriptedPlanner(std::vector<exploration::Decision> script) : script_(std::move(script)) {}
  exploration::Decision Plan(const exploration::PlannerInput& in) override {
    calls.push_back(in.t_s);
    told_unreachable.push_back(in.goal_unreachable ? in.last_goal : Vec3::Constant(NAN));
    return next_ < script_.size() ? script_[next_++] : exploration::Decision{};
  }
  std::string name() const override { return "scripted"; }
  std::vector<double> calls;
  std::vector<Vec3> told_unreachable;  // per call: the goal given up (NaN: none)

 private:
  std::vector<exploration::Decision> script_;
  size_t next_ = 0;
};

exploration::Decision GoalAt(const Vec3& g) {
  exploration::Decision d;
  d.kind = exploration::Decision::Kind::kGoal;
  d.goal = g;
  d.reason = "scripted goal";
  return d;
}
exploration::Decision Finished() {
  exploration::Decision d;
  d.kind = exploration::Decision::Kind::kFinished;
  d.reason = "scripted finish";
  return d;
}

// The goal stage with everything it talks to: an empty map stage, a navigator, a recorder.
struct GoalRig {
  Scenario scenario;
  world::World world;
  world::GroundTruth truth;
  Profiler profiler;
  Stopwatch wall;
  ScriptedPlanner planner;
  planning::DStarPlus dsp{planning::DStarPlusOptions{}};
  MapStage map;
  Navigator navigator;
  Recorder recorder;
  GoalStage goals;
  GoalRig(std::vector<exploration::Decision> script, const GoalStage::Options& o, const Vec3& home)
      : planner(std::move(script)),
        map({.pipeline = false, .parallel_stages = false, .resolution_m = kRes}, testing::MapRig::Options(), kRoom,
            truth, &planner, &dsp, &profiler),
        navigator(Navigator::Options{}, &dsp, &map, &profiler, home),
        recorder(scenario, world, truth, map, planner, &profiler, wall, testing::FreshDir("goal_stage"), {}),
        goals(o, &planner, &map, &navigator, &recorder, &profiler, home, kRoom) {}
};

// Steps of 1/16 s (exact in binary); the vehicle stays where it is. The first step at which the
// navigator has a goal, and the end.
TEST(GoalStage, AFixedLatencyDelaysTheDecisionByPlannerLatencyS) {
  for (const double latency : {0.25, 0.5}) {
    GoalStage::Options o;
    o.planner_latency_s = latency;
    o.measured_latency = false;
    o.replan_period_s = 1.0;
    const Vec3 home(1, 1, 1);
    GoalRig rig({GoalAt(Vec3(7, 5, 2))}, o, home);
    const double dt = 1.0 / 16.0;
    int first_goal = -1;
    MissionEnd end;
    for (int k = 0; k <= 12 && first_goal < 0; ++k) {
      ASSERT_FALSE(rig.goals.Tick(k * dt, At(home), &end));
      if (rig.navigator.has_goal()) first_goal = k;
    }
    EXPECT_EQ(first_goal, static_cast<int>(latency / dt)) << latency;  // 4 and 8 steps
    EXPECT_EQ(rig.navigator.goal(), Vec3(7, 5, 2));
    EXPECT_FALSE(rig.navigator.going_home());
    EXPECT_EQ(rig.planner.calls, std::vector<double>{0.0});  // one call, at t = 0
  }
}

TEST(GoalStage, AFinishedDecisionEndsTheMissionCompleted) {
  GoalStage::Options o;
  o.planner_latency_s = 0.25;
  o.replan_period_s = 1.0;
  const Vec3 home(1, 1, 1);
  GoalRig rig({GoalAt(Vec3(7, 5, 2)), Finished()}, o, home);
  // Called at 0 (no goal) and at 1 s (the replanning period); the finish takes effect at 1.25 s.
  const double dt = 1.0 / 16.0;
  MissionEnd end;
  double ended_at = -1.0;
  for (int k = 0; k <= 40 && ended_at < 0.0; ++k)
    if (rig.goals.Tick(k * dt, At(home), &end)) ended_at = k * dt;
  EXPECT_DOUBLE_EQ(ended_at, 1.25);
  EXPECT_EQ(rig.planner.calls, (std::vector<double>{0.0, 1.0}));
  EXPECT_EQ(end.status, EndStatus::kCompleted);
  EXPECT_EQ(end.reason, "scripted finish");
  EXPECT_DOUBLE_EQ(end.completion_time_s, 1.25);
  EXPECT_TRUE(end.homed);  // the vehicle never left home
  // Away from home: completed, not homed.
  GoalRig away({Finished()}, o, home);
  MissionEnd end2;
  EXPECT_FALSE(away.goals.Tick(0.0, At(Vec3(5, 4, 2)), &end2));
  EXPECT_TRUE(away.goals.Tick(0.25, At(Vec3(5, 4, 2)), &end2));
  EXPECT_EQ(end2.status, EndStatus::kCompleted);
  EXPECT_FALSE(end2.homed);
  EXPECT_DOUBLE_EQ(end2.completion_time_s, 0.25);
}

TEST(GoalStage, AGoalOutsideTheBoundsIsNotFlownAndThePlannerIsAskedAgain) {
  GoalStage::Options o;
  o.planner_latency_s = 0.25;
  o.replan_period_s = 1.0;
  const Vec3 home(1, 1, 1), outside = kRoom.max + Vec3(3, 0, 0), inside(7, 5, 2);
  ASSERT_FALSE(kRoom.Contains(outside));
  GoalRig rig({GoalAt(outside), GoalAt(inside)}, o, home);
  const double dt = 1.0 / 16.0;
  MissionEnd end;
  for (int k = 0; k <= 12; ++k) {
    ASSERT_FALSE(rig.goals.Tick(k * dt, At(home), &end));
    EXPECT_NE(rig.navigator.goal(), outside) << k;
  }
  // The refused goal took effect at 0.25 s; the planner was called again there, told it was
  // unreachable, and its next goal took effect after the latency.
  EXPECT_EQ(rig.planner.calls, (std::vector<double>{0.0, 0.25}));
  ASSERT_EQ(rig.planner.told_unreachable.size(), 2u);
  EXPECT_TRUE(rig.planner.told_unreachable[0].array().isNaN().all());
  EXPECT_EQ(rig.planner.told_unreachable[1], outside);
  EXPECT_TRUE(rig.navigator.has_goal());
  EXPECT_EQ(rig.navigator.goal(), inside);
}

}  // namespace
}  // namespace cb::sim
