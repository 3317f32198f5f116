// Tests of the baseline planners on hand-built maps whose right choice is known, with
// brute-force oracles over the candidates, plus short end-to-end missions on the small cave.
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "exploration/frontier_baselines.h"
#include "exploration/mbplanner.h"
#include "exploration/planner_registry.h"
#include "exploration/planner.h"
#include "mapping/analytic_scan.h"
#include "mapping/occupancy_map.h"

namespace cb::exploration {
namespace {

Iso3 At(const Vec3& p) {
  Iso3 T = Iso3::Identity();
  T.translation() = p;
  return T;
}

mapping::analytic::LidarPattern Sphere(double range_m) {
  mapping::analytic::LidarPattern p;
  p.channels = 90;
  p.min_elevation_deg = -89.0;
  p.max_elevation_deg = 89.0;
  p.azimuth_steps = 360;
  p.max_range_m = range_m;
  return p;
}

// A closed box room scanned from `from` with a dense sphere pattern: the map knows what the
// insertion range lets it see.
void ScanRoom(mapping::OccupancyMap& map, const Aabb& room, const Vec3& from) {
  const auto pat = Sphere(30.0);
  const auto dirs = mapping::analytic::RayDirections(pat);
  map.Integrate(mapping::analytic::ScanBox(room, At(from), dirs, pat.max_range_m));
}

mapping::MapOptions MapOpts() {
  mapping::MapOptions o;
  o.resolution_m = 0.5;
  o.insert_range_m = 10.0;
  return o;
}

uint64_t PackK(const octomap::OcTreeKey& k) { return uint64_t{k[0]} | (uint64_t{k[1]} << 16) | (uint64_t{k[2]} << 32); }

// ---- mbplanner -------------------------------------------------------------------------------

TEST(MbplannerGain, EmptyMapCountsEveryVoxelTheRaysCross) {
  // Oracle: march each ray in tiny steps over the whole gain range and collect the voxels; all
  // are unknown in an empty map. The rays run the whole gain_range_m (20 m) here, beyond the
  // map's 10 m insertion range.
  mapping::OccupancyMap map(MapOpts());
  MbplannerOptions o;
  o.gain_within_insert_range = false;
  MbPlanner planner(o, 1.0, 1);
  const Vec3 p(0.3, 0.2, 0.1);
  Aabb bounds{Vec3::Constant(-100), Vec3::Constant(100)};
  const ViewGain g = planner.Gain(map, bounds, p);
  std::set<uint64_t> oracle;
  size_t oracle_beyond = 0;  // voxels whose centre lies beyond the insertion range from p
  for (const Vec3& d : planner.gain_rays())
    for (double t = 0.0; t < o.gain_range_m - 0.5; t += 0.01) {
      octomap::OcTreeKey k;
      ASSERT_TRUE(map.Key(p + d * t, &k));
      if (oracle.insert(PackK(k)).second && (map.Center(k) - p).norm() > MapOpts().insert_range_m) ++oracle_beyond;
    }
  EXPECT_EQ(g.free, 0u);
  EXPECT_EQ(g.occupied, 0u);
  // DDA traversal includes voxels a ray only grazes and the far end differs by under a voxel:
  // the counts agree within a few percent.
  EXPECT_NEAR(static_cast<double>(g.unknown), static_cast<double>(oracle.size()), 0.06 * oracle.size());
  EXPECT_NEAR(static_cast<double>(g.unknown_beyond_insert), static_cast<double>(oracle_beyond), 0.06 * oracle_beyond);
  // Rays spread with distance, so most of a 20 m view's voxels lie beyond 10 m.
  EXPECT_GT(g.unknown_beyond_insert, g.unknown / 2);
  EXPECT_DOUBLE_EQ(g.gain, 50.0 * static_cast<double>(g.unknown));
  // 360 / 5 = 72 azimuths; elevations from -5 deg in 3 deg steps up to +5: -5, -2, 1, 4.
  EXPECT_EQ(planner.gain_rays().size(), 72u * 4u);
}

void ExpectSameCounts(const ViewGain& a, const ViewGain& b) {
  EXPECT_EQ(a.unknown, b.unknown);
  EXPECT_EQ(a.free, b.free);
  EXPECT_EQ(a.occupied, b.occupied);
}

TEST(MbplannerGain, WithinInsertRangeCountsWhatTheMapsRangeCounts) {
  // gain_within_insert_range (the default) ends the rays at min(gain_range_m, insert_range_m):
  // with a 20 m gain range over a 10 m map it counts exactly what a 10 m gain range counts, and
  // raising the map's range to 15 m lets the rays run 15 m.
  mapping::OccupancyMap map(MapOpts());
  const Aabb room{Vec3(0.25, 0.25, 0.25), Vec3(30.25, 30.25, 6.25)};
  ScanRoom(map, room, Vec3(6, 6, 3));  // known around (6, 6, 3), unknown beyond about 10 m
  Aabb bounds{Vec3::Constant(-100), Vec3::Constant(100)};
  const Vec3 p(8.3, 7.2, 3.1);
  MbplannerOptions clamp;
  ASSERT_TRUE(clamp.gain_within_insert_range);
  ASSERT_DOUBLE_EQ(clamp.gain_range_m, 20.0);
  MbplannerOptions ten;
  ten.gain_within_insert_range = false;
  ten.gain_range_m = 10.0;
  MbPlanner a(clamp, 1.0, 1), b(ten, 1.0, 1);
  const ViewGain ga = a.Gain(map, bounds, p), gb = b.Gain(map, bounds, p);
  ExpectSameCounts(ga, gb);
  EXPECT_DOUBLE_EQ(ga.gain, gb.gain);
  EXPECT_GT(ga.unknown, 0u);
  EXPECT_GT(ga.free, 0u);

  mapping::MapOptions wide = MapOpts();
  wide.insert_range_m = 15.0;
  mapping::OccupancyMap map15(wide);
  ScanRoom(map15, room, Vec3(6, 6, 3));
  ten.gain_range_m = 15.0;
  // Fresh planners: a planner caches voxel states per map update, for the one map it plans on.
  MbPlanner a15(clamp, 1.0, 1), c(ten, 1.0, 1);
  const ViewGain g15 = a15.Gain(map15, bounds, p), gc = c.Gain(map15, bounds, p);
  ExpectSameCounts(g15, gc);
  // Longer rays over the same room reach more voxels.
  EXPECT_GT(g15.unknown + g15.free + g15.occupied, ga.unknown + ga.free + ga.occupied);
}

TEST(MbplannerGain, ClosedKnownRoomHasNoUnknownAndRaysStopAtWalls) {
  mapping::OccupancyMap map(MapOpts());
  const Aabb room{Vec3(0.25, 0.25, 0.25), Vec3(8.25, 6.25, 4.25)};
  ScanRoom(map, room, Vec3(4, 3, 2));
  MbplannerOptions ours;  // the project's ending rule: nothing unknown in view nor archived
  ours.reposition = true;
  ours.zero_gain = "reposition";
  MbPlanner planner(ours, 1.0, 1);
  const ViewGain g = planner.Gain(map, room, Vec3(4, 3, 2));
  EXPECT_EQ(g.unknown, 0u);
  EXPECT_GT(g.free, 0u);
  EXPECT_GT(g.occupied, 0u);
  // Brute force: each voxel the gain counted lies inside the room (the walls stop the rays).
  EXPECT_LE(static_cast<double>(g.free + g.occupied), room.Volume() / 0.125 + 1e-9);
  EXPECT_DOUBLE_EQ(g.gain, static_cast<double>(g.free)) << g.unknown << " unknown";
}

struct Tunnel {
  // A straight box tunnel along x, scanned from x = 5: known to about x = 15 (insertion range),
  // unknown beyond; the west end (x = 0) is a wall. The right way is east.
  Aabb box{Vec3(0, 0, 0), Vec3(60, 5, 4)};
  Vec3 start{5.0, 2.5, 2.0};
  mapping::OccupancyMap map{MapOpts()};
  Tunnel() {
    ScanRoom(map, box, start);
    ScanRoom(map, box, start + Vec3(1.0, 0, 0));
  }
};

TEST(Mbplanner, TreeInvariants) {
  Tunnel t;
  MbplannerOptions o;
  MbPlanner planner(o, 1.0, 7);
  const auto tree = planner.BuildTree(t.map, t.box, t.start, Vec3::Zero(), kPi);
  ASSERT_GT(tree.size(), 10u);
  for (size_t i = 1; i < tree.size(); ++i) {
    const MbVertex& v = tree[i];
    ASSERT_GE(v.parent, 0);
    ASSERT_LT(v.parent, static_cast<int>(i));
    EXPECT_EQ(v.level, tree[v.parent].level + 1);
    EXPECT_LE(v.level, o.iterations);
    EXPECT_TRUE(planner.Traversable(t.map, t.box, v.p)) << i;
    EXPECT_LE(v.v.norm(), o.max_speed_mps + 1e-9);
    EXPECT_EQ(t.map.State(v.p), mapping::VoxelState::kFree);
    EXPECT_GE(t.map.DistanceToObstacle(v.p, o.safety_distance_m), o.safety_distance_m);
    EXPECT_GE(v.path_length_m, tree[v.parent].path_length_m + (v.p - tree[v.parent].p).norm() - 1e-9);
    for (size_t j = 0; j < i; ++j) EXPECT_GE((tree[j].p - v.p).norm(), o.min_vertex_separation_m);
    // Children counts are consistent.
  }
  std::vector<int> kids(tree.size(), 0);
  for (size_t i = 1; i < tree.size(); ++i) kids[tree[i].parent]++;
  for (size_t i = 0; i < tree.size(); ++i) EXPECT_EQ(kids[i], tree[i].children);
  EXPECT_LE(tree[0].children, o.samples);
}

TEST(Mbplanner, Deterministic) {
  Tunnel t;
  MbPlanner a(MbplannerOptions{}, 1.0, 3), b(MbplannerOptions{}, 1.0, 3);
  const auto ta = a.BuildTree(t.map, t.box, t.start, Vec3(0.5, 0, 0), 0.0);
  const auto tb = b.BuildTree(t.map, t.box, t.start, Vec3(0.5, 0, 0), 0.0);
  ASSERT_EQ(ta.size(), tb.size());
  for (size_t i = 0; i < ta.size(); ++i) {
    EXPECT_EQ(ta[i].p, tb[i].p);
    EXPECT_EQ(ta[i].gain, tb[i].gain);
  }
}

TEST(Mbplanner, BestLeafIsTheBruteForceArgmax) {
  Tunnel t;
  for (double lambda : {0.0, 0.2}) {
    MbplannerOptions o;
    o.path_length_penalty_per_m = lambda;
    MbPlanner planner(o, 1.0, 11);
    const auto tree = planner.BuildTree(t.map, t.box, t.start, Vec3::Zero(), kPi);
    // Oracle: every leaf's root path, gains recomputed from scratch, summed with the discount.
    int best = -1;
    double best_score = -1;
    for (size_t i = 1; i < tree.size(); ++i) {
      bool leaf = true;
      for (size_t j = 1; j < tree.size(); ++j) leaf = leaf && tree[j].parent != static_cast<int>(i);
      if (!leaf) continue;
      double s = 0;
      for (int j = static_cast<int>(i); j > 0; j = tree[j].parent)
        s += planner.Gain(t.map, t.box, tree[j].p).gain * std::exp(-lambda * tree[j].path_length_m);
      if (s > best_score) {
        best_score = s;
        best = static_cast<int>(i);
      }
    }
    EXPECT_EQ(planner.BestLeaf(tree), best);
    EXPECT_NEAR(planner.PathScore(tree, best), best_score, 1e-6 * best_score);
  }
}

TEST(Mbplanner, HeadsIntoTheUnknownEndOfATunnel) {
  Tunnel t;
  MbPlanner planner(MbplannerOptions{}, 1.0, 5);
  PlannerInput in;
  in.state.p = t.start;
  in.state.yaw = kPi;  // facing the known dead end: the choice must come from the gain
  in.home = t.start;
  in.bounds = t.box;
  in.map = &t.map;
  in.time_left_s = 600;
  const Decision d = planner.Plan(in);
  ASSERT_EQ(d.kind, Decision::Kind::kGoal) << d.reason;
  EXPECT_GT(d.goal.x(), t.start.x() + 1.0) << d.reason;
  EXPECT_GE((d.goal - t.start).norm(), MbplannerOptions{}.min_goal_distance_m);
  // Receding horizon: the same goal is kept until it is reached.
  in.t_s = 1.0;
  EXPECT_EQ(planner.Plan(in).kind, Decision::Kind::kKeep);
}

TEST(Mbplanner, GoesHomeWhenNothingIsUnknownOrTimeIsShort) {
  mapping::OccupancyMap map(MapOpts());
  const Aabb room{Vec3(0.25, 0.25, 0.25), Vec3(8.25, 6.25, 4.25)};
  ScanRoom(map, room, Vec3(4, 3, 2));
  MbplannerOptions ours;  // the project's ending rule: nothing unknown in view nor archived
  ours.reposition = true;
  ours.zero_gain = "reposition";
  MbPlanner planner(ours, 1.0, 1);
  PlannerInput in;
  in.state.p = Vec3(4, 3, 2);
  in.home = in.state.p;
  in.bounds = room;
  in.map = &map;
  in.time_left_s = 600;
  Decision d = planner.Plan(in);
  for (int i = 0; i < 3 && d.kind == Decision::Kind::kGoal; ++i) {
    in.goal_reached = true;
    d = planner.Plan(in);
  }
  EXPECT_EQ(d.kind, Decision::Kind::kHome) << d.reason;

  Tunnel t;
  MbPlanner p2(MbplannerOptions{}, 1.0, 1);
  in.map = &t.map;
  in.bounds = t.box;
  in.state.p = t.start;
  in.home = t.start - Vec3(3, 0, 0);
  in.time_left_s = 10.0;  // under home_margin_s
  EXPECT_EQ(p2.Plan(in).kind, Decision::Kind::kHome);
}

TEST(Mbplanner, RepositionsToTheBestArchivedPlaceWhenLocalGainIsLow) {
  // Plan once in the open tunnel (the archive fills with high-gain places to the east), then fly
  // (in the map) into a closed, fully known side room: the local gain is zero, so after
  // low_gain_iterations trees the planner must reposition to the archived place maximising
  // gain × exp(−λ·distance), found here by brute force.
  Tunnel t;
  MbplannerOptions o;
  o.reposition = true;  // the project's repositioning
  MbPlanner planner(o, 1.0, 2);
  PlannerInput in;
  in.state.p = t.start;
  in.home = t.start;
  in.bounds = Aabb{Vec3(0, -20, 0), Vec3(60, 5, 4)};
  in.map = &t.map;
  in.time_left_s = 600;
  ASSERT_EQ(planner.Plan(in).kind, Decision::Kind::kGoal);
  ASSERT_FALSE(planner.archive().empty());
  // The side room, known from its own scan (south of the tunnel, outside its walls).
  const Aabb side{Vec3(2, -12, 0), Vec3(10, -6, 4)};
  ScanRoom(t.map, side, Vec3(6, -9, 2));
  in.state.p = Vec3(6, -9, 2);
  Decision d;
  for (int i = 0; i < o.low_gain_iterations; ++i) {
    in.goal_reached = true;
    d = planner.Plan(in);
  }
  ASSERT_EQ(d.kind, Decision::Kind::kGoal) << d.reason;
  // Oracle over the archive as it was (gains re-evaluated now, by brute force).
  double best = -1;
  Vec3 best_p = Vec3::Zero();
  MbPlanner probe(o, 1.0, 2);
  for (const auto& a : planner.archive()) {
    const double g = o.unknown_voxel_gain * static_cast<double>(probe.Gain(t.map, in.bounds, a.p).unknown);
    const double s = g * std::exp(-o.reposition_penalty_per_m * (a.p - in.state.p).norm());
    if (g >= o.low_gain_threshold && s > best) {
      best = s;
      best_p = a.p;
    }
  }
  EXPECT_LT((d.goal - best_p).norm(), 1e-9) << d.reason;
  EXPECT_NE(d.reason.find("repositioning"), std::string::npos) << d.reason;
}

// The best branch root..leaf of a tree (vertex indices, root excluded), by brute force over the
// leaves' path scores (BestLeaf is checked against brute force above).
std::vector<int> BestBranch(const MbPlanner& planner, const std::vector<MbVertex>& tree) {
  std::vector<int> path;
  for (int j = planner.BestLeaf(tree); j > 0; j = tree[j].parent) path.push_back(j);
  std::reverse(path.begin(), path.end());
  return path;
}

// max_traverse_length_m (mbtree.cpp getBestPath): the goal is the integration step of the best
// branch at which its path length first reaches the limit, or the leaf. Oracle: the branch's
// states rebuilt here from the primitive model (each edge: its parent's state, its acceleration,
// dt_s steps with the speed clamp, as MbplannerOptions documents it), their path lengths summed
// step by step, the first one at or past the limit.
TEST(Mbplanner, MaxTraverseLengthFollowsTheBestBranchToThatPathLength) {
  Tunnel t;
  for (const double limit : {1.0, 3.0, 6.0, 1000.0}) {
    MbplannerOptions o;
    o.max_traverse_length_m = limit;
    MbPlanner probe(o, 1.0, 5), planner(o, 1.0, 5);
    const auto tree = probe.BuildTree(t.map, t.box, t.start, Vec3::Zero(), kPi);
    const std::vector<int> branch = BestBranch(probe, tree);
    ASSERT_FALSE(branch.empty());
    Vec3 expect = tree[branch.back()].p;  // the leaf, unless the limit is reached before
    double length = 0.0;
    bool found = false;
    for (int j : branch) {
      const MbVertex& par = tree[tree[j].parent];
      Vec3 pos = par.p, vel = par.v;
      for (int k = 0; k < 6 && !found; ++k) {  // 1.5 s / 0.25 s
        Vec3 nv = vel + tree[j].a * o.dt_s;
        if (nv.norm() > o.max_speed_mps) nv *= o.max_speed_mps / nv.norm();
        const Vec3 np = pos + vel * o.dt_s + 0.5 * o.dt_s * o.dt_s * tree[j].a;
        length += (np - pos).norm();
        pos = np;
        vel = nv;
        if (length >= limit - 1e-9) found = true, expect = pos;
        if ((pos - tree[j].p).norm() < 1e-12) break;  // the edge's end (it may have been cut short)
      }
      if (found) break;
    }
    PlannerInput in;
    in.state.p = t.start;
    in.state.yaw = kPi;
    in.home = t.start;
    in.bounds = t.box;
    in.map = &t.map;
    in.time_left_s = 600;
    const Decision d = planner.Plan(in);
    ASSERT_EQ(d.kind, Decision::Kind::kGoal) << d.reason;
    EXPECT_LT((d.goal - expect).norm(), 1e-6) << "limit " << limit << ": " << d.reason;
    if (limit >= 1000.0) EXPECT_FALSE(found);
  }
}

// reposition = false: in the fully known side room of the test above, the planner does not
// reposition; it flies on the free-voxel gain (the room's free voxels: a positive path score).
TEST(Mbplanner, WithoutRepositionALowGainTreeIsFlownOnItsFreeGain) {
  Tunnel t;
  MbplannerOptions o;
  o.reposition = false;
  o.zero_gain = "reposition";
  MbPlanner planner(o, 1.0, 2);
  PlannerInput in;
  in.state.p = t.start;
  in.home = t.start;
  in.bounds = Aabb{Vec3(0, -20, 0), Vec3(60, 5, 4)};
  in.map = &t.map;
  in.time_left_s = 600;
  ASSERT_EQ(planner.Plan(in).kind, Decision::Kind::kGoal);
  const Aabb side{Vec3(2, -12, 0), Vec3(10, -6, 4)};
  ScanRoom(t.map, side, Vec3(6, -9, 2));
  in.state.p = Vec3(6, -9, 2);
  for (int i = 0; i < o.low_gain_iterations + 2; ++i) {
    in.goal_reached = true;
    const Decision d = planner.Plan(in);
    ASSERT_EQ(d.kind, Decision::Kind::kGoal) << d.reason;
    EXPECT_EQ(d.reason.find("repositioning"), std::string::npos) << d.reason;
    EXPECT_TRUE(side.Contains(d.goal)) << d.reason;  // inside the known room
  }
  // With no traversable primitive at all (the vehicle in unknown space) and zero_gain =
  // reposition, nothing is left but home.
  in.state.p = Vec3(30, -15, 2);
  in.goal_reached = true;
  EXPECT_EQ(planner.Plan(in).kind, Decision::Kind::kHome);
}

// zero_gain = safety_path (mbplanner.cpp:197-247): a tree with no traversable leaf (here: the
// vehicle in unknown space, where no primitive may go) sends the vehicle back along the best path
// it flew last, one vertex per zero-gain tree, down to that path's root, where it stays. Oracle:
// the first plan's branch rebuilt by a probe with the same seed, cut at its goal (the first vertex
// min_goal_distance_m from the root).
TEST(Mbplanner, ZeroGainSafetyPathStepsBackAlongThePreviousPath) {
  Tunnel t;
  MbplannerOptions o;
  o.zero_gain = "safety_path";
  o.max_traverse_length_m = 0.0;  // the goal: the first vertex min_goal_distance_m away
  MbPlanner probe(o, 1.0, 5), planner(o, 1.0, 5);
  const auto tree = probe.BuildTree(t.map, t.box, t.start, Vec3::Zero(), kPi);
  std::vector<Vec3> flown = {t.start};  // root, then the branch up to its goal
  for (int j : BestBranch(probe, tree)) {
    flown.push_back(tree[j].p);
    if ((tree[j].p - t.start).norm() >= o.min_goal_distance_m) break;
  }
  PlannerInput in;
  in.state.p = t.start;
  in.state.yaw = kPi;
  in.home = t.start;
  in.bounds = t.box;
  in.map = &t.map;
  in.time_left_s = 600;
  const Decision first = planner.Plan(in);
  ASSERT_EQ(first.kind, Decision::Kind::kGoal) << first.reason;
  ASSERT_LT((first.goal - flown.back()).norm(), 1e-9);
  in.state.p = Vec3(30, 10, 2);  // outside the tunnel: unknown all round
  for (size_t back = 1; back <= flown.size() + 1; ++back) {
    in.goal_reached = true;
    const Decision d = planner.Plan(in);
    ASSERT_EQ(d.kind, Decision::Kind::kGoal) << d.reason;
    const Vec3 expect = flown[flown.size() - 1 - std::min(back, flown.size() - 1)];
    EXPECT_LT((d.goal - expect).norm(), 1e-9) << back << ": " << d.reason;
    EXPECT_NE(d.reason.find("safety path"), std::string::npos) << d.reason;
  }
}

TEST(Mbplanner, FactoryBuildsItFromOptions) {
  PlannerOptions po;
  po.name = "mbplanner";
  auto p = MakePlanner(po);
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->name(), "mbplanner");
}

}  // namespace
}  // namespace cb::exploration

// ---- nearest-frontier and rapid-frontier -----------------------------------------------------

namespace cb::exploration {
namespace {

// An L-shaped known map: the tunnel along x scanned from two poses, so safe frontiers exist at
// its known/unknown boundary to the east; brute force over every safe frontier is the oracle.
struct WideTunnel {
  Aabb box{Vec3(0, 0, 0), Vec3(60, 10, 8)};
  Vec3 start{5.0, 5.0, 4.0};
  mapping::OccupancyMap map{MapOpts()};
  WideTunnel() { ScanRoom(map, box, start); }
};

struct FrontierWorld {
  WideTunnel t;
  FrontierBaselineOptions o;
  PlannerInput in;
  FrontierWorld() {
    // The boundary the sphere scan leaves (a sphere of the insertion range) is smooth: a flat
    // boundary voxel has 9 unknown neighbours, so k = 9 admits it.
    o.min_unknown_neighbors = 9;
    in.state.p = t.start;
    in.home = t.start;
    in.bounds = t.box;
    in.map = &t.map;
    in.time_left_s = 600;
  }
};

TEST(NearestFrontier, ChoosesTheFrontierOfLeastPathCost) {
  FrontierWorld w;
  NearestFrontierPlanner planner(w.o, 1.0);
  planner.OnMapUpdate(w.t.map, w.t.map.last_changes(), w.in.state);  // only the last scan...
  // ... so rebuild the set from the whole map for the test (the sim feeds every scan).
  const_cast<FrontierSet&>(planner.frontiers()).Rebuild(w.t.map);
  ASSERT_GT(planner.frontiers().num_safe(), 0u);
  const Decision d = planner.Plan(w.in);
  ASSERT_EQ(d.kind, Decision::Kind::kGoal) << d.reason;
  // Oracle: costs from a full (unstopped) Dijkstra, min over all safe frontiers by brute force.
  FreeSpaceDijkstra all(w.o.clearance_m, w.o.max_path_length_m);
  all.RunAll(w.t.map, w.t.box, w.t.start);
  double best = std::numeric_limits<double>::infinity();
  for (uint64_t k : planner.frontiers().SafeFrontiers()) {
    const Vec3 c = w.t.map.Center(UnpackKey(k));
    if (!w.t.box.Contains(c) || (c - w.t.start).norm() < w.o.min_frontier_distance_m) continue;
    best = std::min(best, all.Cost(k));
  }
  ASSERT_TRUE(std::isfinite(best));
  octomap::OcTreeKey gk;
  ASSERT_TRUE(w.t.map.Key(d.goal, &gk));
  EXPECT_NEAR(all.Cost(PackKey(gk)), best, 1e-4);
  EXPECT_GT(d.goal.x(), w.t.start.x()) << d.reason;  // the unknown is east
}

TEST(RapidFrontier, ChoosesTheInViewFrontierOfLeastTurnAndFallsBack) {
  FrontierWorld w;
  RapidFrontierPlanner planner(w.o, 1.0);
  const_cast<FrontierSet&>(planner.frontiers()).Rebuild(w.t.map);
  // Flying east, slightly to the +y side: frontiers ahead are in view.
  w.in.state.v = Vec3(1.2, 0.3, 0.0);
  const Decision d = planner.Plan(w.in);
  ASSERT_EQ(d.kind, Decision::Kind::kGoal) << d.reason;
  // Oracle: every safe frontier within range and FOV and reachable; min angle to the velocity.
  FreeSpaceDijkstra reach(w.o.clearance_m, 2.0 * w.o.fov_range_m);
  reach.RunAll(w.t.map, w.t.box, w.t.start);
  const Vec3 dir = w.in.state.v.normalized();
  double best = 10;
  for (uint64_t k : planner.frontiers().SafeFrontiers()) {
    const Vec3 f = w.t.map.Center(UnpackKey(k)) - w.t.start;
    if (f.norm() > w.o.fov_range_m || f.norm() < w.o.min_frontier_distance_m) continue;
    const double a = std::acos(std::clamp(f.normalized().dot(dir), -1.0, 1.0));
    if (a > DegToRad(w.o.fov_half_angle_deg) || !std::isfinite(reach.Cost(k))) continue;
    best = std::min(best, a);
  }
  ASSERT_LT(best, 10.0) << "no frontier in view in the test world";
  const double chosen = std::acos(std::clamp((d.goal - w.t.start).normalized().dot(dir), -1.0, 1.0));
  EXPECT_NEAR(chosen, best, 1e-9) << d.reason;

  // Flying west (towards the known dead end): nothing in view, so the nearest frontier.
  RapidFrontierPlanner back(w.o, 1.0);
  const_cast<FrontierSet&>(back.frontiers()).Rebuild(w.t.map);
  w.in.state.v = Vec3(-1.2, 0.0, 0.0);
  EXPECT_EQ(back.InViewFrontier(w.in), std::numeric_limits<uint64_t>::max());
  NearestFrontierPlanner nearest(w.o, 1.0);
  const_cast<FrontierSet&>(nearest.frontiers()).Rebuild(w.t.map);
  const Decision db = back.Plan(w.in), dn = nearest.Plan(w.in);
  ASSERT_EQ(db.kind, Decision::Kind::kGoal) << db.reason;
  EXPECT_EQ(db.goal, dn.goal);
  EXPECT_NE(db.reason.find("nothing in view"), std::string::npos) << db.reason;
}

// An unreachable goal rules out every frontier within blacklist_radius_m of it; a reached goal only
// itself. Oracle: the full Dijkstra's costs, minimised by brute force over the safe frontiers the
// rule leaves (farther than the radius from the dropped goal), for radius 2 and 0.
TEST(NearestFrontier, AnUnreachableGoalRulesOutTheFrontiersAroundIt) {
  for (const double radius : {2.0, 0.0}) {
    FrontierWorld w;
    w.o.blacklist_radius_m = radius;
    NearestFrontierPlanner planner(w.o, 1.0);
    const_cast<FrontierSet&>(planner.frontiers()).Rebuild(w.t.map);
    const Decision first = planner.Plan(w.in);
    ASSERT_EQ(first.kind, Decision::Kind::kGoal) << first.reason;
    PlannerInput again = w.in;
    again.goal_unreachable = true;
    again.last_goal = first.goal;
    const Decision second = planner.Plan(again);
    ASSERT_EQ(second.kind, Decision::Kind::kGoal) << second.reason;
    FreeSpaceDijkstra all(w.o.clearance_m, w.o.max_path_length_m);
    all.RunAll(w.t.map, w.t.box, w.t.start);
    double best = std::numeric_limits<double>::infinity(), best_but_goal = best;
    Vec3 runner_up = Vec3::Constant(1e9);  // the best frontier but the goal itself
    size_t ruled_out = 0;
    for (uint64_t k : planner.frontiers().SafeFrontiers()) {
      const Vec3 c = w.t.map.Center(UnpackKey(k));
      if (!w.t.box.Contains(c) || (c - w.t.start).norm() < w.o.min_frontier_distance_m) continue;
      if ((c - first.goal).norm() > 1e-6 && all.Cost(k) < best_but_goal) {
        best_but_goal = all.Cost(k);
        runner_up = c;
      }
      if ((c - first.goal).norm() < std::max(radius, 1e-9)) {
        ++ruled_out;
        continue;
      }
      best = std::min(best, all.Cost(k));
    }
    // The world discriminates: without the radius, the next goal would lie next to the first.
    EXPECT_LT((runner_up - first.goal).norm(), 2.0);
    ASSERT_TRUE(std::isfinite(best));
    octomap::OcTreeKey gk;
    ASSERT_TRUE(w.t.map.Key(second.goal, &gk));
    EXPECT_NEAR(all.Cost(PackKey(gk)), best, 1e-4) << "radius " << radius;
    EXPECT_GE((second.goal - first.goal).norm(), radius) << "radius " << radius;
    // The world has a frontier cluster there: the radius does rule out more than the goal.
    if (radius > 0.0)
      EXPECT_GT(ruled_out, 1u);
    else
      EXPECT_EQ(ruled_out, 1u);
  }
}

TEST(FrontierBaselines, HomeWhenNoFrontierIsLeft) {
  mapping::OccupancyMap map(MapOpts());
  const Aabb room{Vec3(0.25, 0.25, 0.25), Vec3(8.25, 6.25, 4.25)};
  ScanRoom(map, room, Vec3(4, 3, 2));
  FrontierBaselineOptions o;
  NearestFrontierPlanner planner(o, 1.0);
  const_cast<FrontierSet&>(planner.frontiers()).Rebuild(map);
  PlannerInput in;
  in.state.p = Vec3(4, 3, 2);
  in.home = in.state.p;
  in.bounds = room;
  in.map = &map;
  in.time_left_s = 600;
  // Every safe frontier of a closed room lies outside the bounds or none exist: go home.
  const Decision d = planner.Plan(in);
  EXPECT_EQ(d.kind, Decision::Kind::kHome) << d.reason;
}

}  // namespace
}  // namespace cb::exploration
