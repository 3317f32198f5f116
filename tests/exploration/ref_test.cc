// REF tests: the incremental frontier set against its whole-map oracle over a recorded run in the
// small cave; safety and selection against brute force on hand-built maps (fans of rays whose
// geometry fixes the answer); end-to-end missions of both presets.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "exploration/frontiers.h"
#include "exploration/ref_planner.h"
#include "mapping/occupancy_map.h"
#include "sensor/sensor.h"
#include "sim/mission.h"
#include "sim/scenario.h"
#include "world/embree_scene.h"
#include "world/world.h"

namespace cb::exploration {
namespace {

using mapping::OccupancyMap;
using mapping::VoxelState;

// A scan of rays in a cone around `axis` (half-angle deg), all misses (they clear free space up to
// the insertion range), plus optional returns at given points.
PointScan Fan(const Vec3& origin, const Vec3& axis, double half_deg, const std::vector<Vec3>& returns = {}) {
  PointScan s;
  s.T_world_sensor.translation() = origin;
  s.max_range_m = 30.0f;
  const Vec3 a = axis.normalized();
  const Vec3 u = a.unitOrthogonal(), w = a.cross(u);
  for (double p = -half_deg; p <= half_deg + 1e-9; p += 1.0)
    for (double q = -half_deg; q <= half_deg + 1e-9; q += 1.0) {
      const Vec3 d = (a + std::tan(DegToRad(p)) * u + std::tan(DegToRad(q)) * w).normalized();
      s.points_world.push_back((origin + 30.0 * d).cast<float>());
      s.points_sensor.push_back((30.0 * d).cast<float>());
      s.hit.push_back(PointScan::kMiss);
    }
  for (const Vec3& r : returns) {
    s.points_world.push_back(r.cast<float>());
    s.points_sensor.push_back((r - origin).cast<float>());
    s.hit.push_back(PointScan::kReturn);
  }
  return s;
}

mapping::MapOptions SmallMapOptions() {
  mapping::MapOptions o;
  o.resolution_m = 0.5;
  o.insert_range_m = 6.0;
  return o;
}

std::vector<Vec3> Occupied(const OccupancyMap& map) {
  std::vector<Vec3> out;
  const auto& t = map.tree();
  for (auto it = t.begin_leafs(), e = t.end_leafs(); it != e; ++it)
    if (t.isNodeOccupied(*it)) out.emplace_back(it.getX(), it.getY(), it.getZ());
  return out;
}

TEST(FrontierSet, IncrementalEqualsWholeMapOverARecordedCaveRun) {
  const world::World w = world::LoadWorld(std::string(CAVEBENCH_SOURCE_DIR) + "/worlds/small_cave.yaml");
  const world::EmbreeScene scene(w.mesh);
  sensor::SensorOptions so;
  so.noise_std_m = 0.05;  // noise flips voxels free <-> occupied: exercises state_changed
  auto sensor = sensor::MakeSensor(so, scene, 7);
  mapping::MapOptions mo;
  OccupancyMap map(mo);
  for (int m : {0, 1, 2}) {
    FrontierOptions fo;
    fo.risk_margin_voxels = m;
    fo.min_unknown_neighbors = 9;
    FrontierSet set(fo);
    OccupancyMap local(mo);
    size_t flips = 0;
    for (int i = 0; i < 12; ++i) {
      Iso3 T = Iso3::Identity();
      const double yaw = w.start.yaw + 0.5 * i;
      T.linear() = RotationRPY(0, 0, yaw);
      T.translation() = w.start.position() + Vec3(0.15 * i * std::cos(yaw), 0.15 * i * std::sin(yaw), 0.05 * (i % 3));
      const PointScan scan = sensor->Scan(T, 0.1 * i, i);
      const mapping::ChangeSet& ch = local.Integrate(scan);
      flips += ch.state_changed.size();
      set.Update(local, ch);
      const auto all = FrontierSet::WholeMap(local, fo, false);
      const auto safe = FrontierSet::WholeMap(local, fo, true);
      ASSERT_EQ(set.AllFrontiers(), all) << "scan " << i << " m " << m;
      ASSERT_EQ(set.SafeFrontiers(), safe) << "scan " << i << " m " << m;
      EXPECT_EQ(set.num_frontiers(), all.size());
      EXPECT_EQ(set.num_safe(), safe.size());
    }
    EXPECT_GT(set.num_safe(), 20u);
    EXPECT_GT(flips, 0u) << "the run should exercise free <-> occupied changes";
    FrontierSet rebuilt(fo);
    rebuilt.Rebuild(local);
    EXPECT_EQ(rebuilt.SafeFrontiers(), set.SafeFrontiers());
  }
}

TEST(FrontierSet, RiskMarginRejectsExactlyTheFrontiersNearOccupiedVoxels) {
  OccupancyMap map(SmallMapOptions());
  // A fan along +x, with a wall point near its tip.
  map.Integrate(Fan(Vec3(0.1, 0.1, 0.1), Vec3(1, 0, 0), 12.0, {Vec3(5.2, 0.3, 0.1), Vec3(5.2, -0.3, 0.1)}));
  FrontierOptions fo;
  fo.min_unknown_neighbors = 9;
  fo.risk_margin_voxels = 2;
  FrontierSet set(fo);
  set.Rebuild(map);
  const std::vector<Vec3> occ = Occupied(map);
  ASSERT_FALSE(occ.empty());
  size_t unsafe = 0;
  for (uint64_t k : set.AllFrontiers()) {
    const Vec3 p = map.Center(UnpackKey(k));
    double cheb = std::numeric_limits<double>::infinity();  // Chebyshev distance in voxels, brute force
    for (const Vec3& o : occ) cheb = std::min(cheb, ((o - p).cwiseAbs() / 0.5).maxCoeff());
    const bool expect_safe = cheb > 2.0 + 1e-6;
    EXPECT_EQ(set.IsSafe(UnpackKey(k)), expect_safe) << p.transpose();
    if (!expect_safe) ++unsafe;
  }
  EXPECT_GT(unsafe, 0u) << "the wall should make some frontiers unsafe";
  EXPECT_GT(set.num_safe(), 0u);
}

// Two fans: one along +x (ahead at yaw 0), one along -x (behind).
struct TwoFans {
  OccupancyMap map{SmallMapOptions()};
  TwoFans() {
    map.Integrate(Fan(Vec3(0.1, 0.1, 0.1), Vec3(1, 0, 0), 10.0));
    map.Integrate(Fan(Vec3(0.1, 0.1, 0.1), Vec3(-1, 0, 0), 10.0));
  }
};

RefOptions Base() {
  RefOptions o;
  o.cleaning_radius_m = 1.0;
  o.min_unknown_neighbors = 9;
  o.risk_margin_voxels = 1;
  o.budget_home = false;
  return o;
}

RefPlanner Feed(const OccupancyMap& map, const RefOptions& o, const std::string& preset = "ref-paper") {
  RefPlanner p(preset, o, 1.0);
  p.RebuildFrontiers(map);
  return p;
}

TEST(RefPlanner, FrontierAheadPreferredToOneBehind) {
  TwoFans f;
  for (const std::string preset : {"ref-paper", "ref-code"}) {
    RefPlanner p = Feed(f.map, Base(), preset);
    vehicle::State s;
    s.p = Vec3(0.1, 0.1, 0.1);
    s.yaw = 0.0;
    SelectionStats st = p.Select(f.map, s, Aabb{}, 0.0);
    ASSERT_TRUE(st.found);
    EXPECT_TRUE(st.chosen.local);
    EXPECT_GT(st.chosen.position.x(), 1.0) << preset;
    s.yaw = kPi;
    st = p.Select(f.map, s, Aabb{}, 0.0);
    ASSERT_TRUE(st.found);
    EXPECT_LT(st.chosen.position.x(), -1.0) << preset;
    EXPECT_GT(st.local, 0u);
    EXPECT_GT(st.global, 0u);
  }
}

TEST(RefPlanner, LocalCostIsTheBruteForceArgminAndAvoidsWalls) {
  OccupancyMap map(SmallMapOptions());
  // Two fans ahead at +-20 deg; the left one has wall returns beside its tip.
  const Vec3 o(0.1, 0.1, 0.1);
  map.Integrate(
      Fan(o, Vec3(std::cos(0.35), std::sin(0.35), 0), 6.0,
          {o + 4.5 * Vec3(std::cos(0.55), std::sin(0.55), 0), o + 5.5 * Vec3(std::cos(0.55), std::sin(0.55), 0.1)}));
  map.Integrate(Fan(o, Vec3(std::cos(-0.35), std::sin(-0.35), 0), 6.0));
  RefOptions opt = Base();
  opt.w_heading = 0.0;  // the avoidance term alone
  RefPlanner p = Feed(map, opt);
  vehicle::State s;
  s.p = o;
  const SelectionStats st = p.Select(map, s, Aabb{}, 0.0);
  ASSERT_TRUE(st.found);
  EXPECT_LT(st.chosen.position.y(), 0.0) << "the frontier in the open, not by the wall";
  // Brute force over the safe frontiers with a brute-force obstacle distance.
  const auto occ = Occupied(map);
  for (double wh : {0.0, 0.3, 3.0}) {
    RefOptions o2 = Base();
    o2.w_heading = wh;
    RefPlanner q = Feed(map, o2);
    const SelectionStats got = q.Select(map, s, Aabb{}, 0.0);
    double best = std::numeric_limits<double>::infinity();
    Vec3 best_p;
    for (uint64_t k : q.frontiers().SafeFrontiers()) {
      const Vec3 f = map.Center(UnpackKey(k));
      if ((f - o).norm() < o2.cleaning_radius_m) continue;
      const double alpha = WrapAngle(std::atan2(f.y() - o.y(), f.x() - o.x()));
      const double gamma = std::atan2(f.z() - o.z(), std::hypot(f.x() - o.x(), f.y() - o.y()));
      if (!(std::abs(alpha) < DegToRad(40) && std::abs(gamma) < DegToRad(15))) continue;
      double d = o2.obstacle_radius_m;
      for (const Vec3& b : occ) d = std::min(d, (b - f).norm());
      const double cost = 1.0 / (o2.w_obstacle * d) + wh * std::abs(alpha);
      if (cost < best - 1e-12) best = cost, best_p = f;
    }
    ASSERT_TRUE(got.found);
    EXPECT_NEAR(got.chosen.cost, best, 1e-9) << "w_heading " << wh;
  }
}

TEST(RefPlanner, GlobalCostDistanceAndHeightTerms) {
  // Nothing ahead (the fans point behind, outside H_theta): the global cost decides.
  OccupancyMap map(SmallMapOptions());
  const Vec3 o(0.1, 0.1, 0.1);
  map.Integrate(Fan(o, Vec3(-1, 0.0, 0.0), 5.0));              // level, behind
  map.Integrate(Fan(o + Vec3(0, 0, 0), Vec3(-1, 0, 1), 5.0));  // 45 deg up, behind: same distance
  vehicle::State s;
  s.p = o;
  RefOptions opt = Base();
  opt.w_heading = 0.0;
  opt.w_distance = 0.0;
  opt.w_height = 1.0;
  SelectionStats st = Feed(map, opt).Select(map, s, Aabb{}, 0.0);
  ASSERT_TRUE(st.found);
  EXPECT_EQ(st.local, 0u);
  EXPECT_LT(std::abs(st.chosen.position.z() - o.z()), 0.6) << "height term: the level frontier";
  // Distance: the nearest frontier of all.
  opt.w_height = 0.0;
  opt.w_distance = 1.0;
  st = Feed(map, opt).Select(map, s, Aabb{}, 0.0);
  RefPlanner q = Feed(map, opt);
  double nearest = std::numeric_limits<double>::infinity();
  for (uint64_t k : q.frontiers().SafeFrontiers()) {
    const double d = (map.Center(UnpackKey(k)) - o).norm();
    if (d >= opt.cleaning_radius_m) nearest = std::min(nearest, d);
  }
  EXPECT_NEAR(st.chosen.distance_m, nearest, 1e-9);
}

TEST(RefPlanner, CleaningRadiusExcludesSeenFrontiersAndEmptyMeansHome) {
  TwoFans f;
  RefOptions opt = Base();
  opt.cleaning_radius_m = 100.0;  // everything is "seen"
  RefPlanner p = Feed(f.map, opt);
  vehicle::State s;
  s.p = Vec3(0.1, 0.1, 0.1);
  const SelectionStats st = p.Select(f.map, s, Aabb{}, 0.0);
  EXPECT_FALSE(st.found);
  EXPECT_EQ(st.seen, p.frontiers().num_safe());
  PlannerInput in;
  in.state = s;
  in.map = &f.map;
  in.time_left_s = 100;
  const Decision d = p.Plan(in);
  EXPECT_EQ(d.kind, Decision::Kind::kHome);
  EXPECT_NE(d.reason.find("L and G empty"), std::string::npos) << d.reason;
}

// The cleaning radius at its boundary: for several radii, the frontiers counted as seen are exactly
// the safe frontiers closer than r to the MAV (brute force over the set), and the chosen NBF lies
// outside r.
TEST(RefPlanner, CleaningRadiusExcludesExactlyTheFrontiersWithinR) {
  TwoFans f;
  vehicle::State s;
  s.p = Vec3(0.6, 0.1, 0.1);
  for (double r : {1.0, 2.5, 3.5, 4.5}) {
    RefOptions opt = Base();
    opt.cleaning_radius_m = r;
    RefPlanner p = Feed(f.map, opt);
    size_t within = 0, outside = 0;
    for (uint64_t k : p.frontiers().SafeFrontiers())
      ((f.map.Center(UnpackKey(k)) - s.p).norm() < r ? within : outside)++;
    ASSERT_GT(outside, 0u) << "r " << r;
    const SelectionStats st = p.Select(f.map, s, Aabb{}, 0.0);
    EXPECT_EQ(st.seen, within) << "r " << r;
    EXPECT_EQ(st.candidates, outside) << "r " << r;
    ASSERT_TRUE(st.found);
    EXPECT_GE((st.chosen.position - s.p).norm(), r) << "r " << r;
  }
}

// forget_seen: a frontier once within r of the MAV (at a map update) stays excluded after the MAV
// has moved away; without it, the same frontier is a candidate again.
TEST(RefPlanner, ForgetSeenKeepsFrontiersOnceWithinRExcluded) {
  TwoFans f;
  for (bool forget : {false, true}) {
    RefOptions opt = Base();
    opt.cleaning_radius_m = 3.0;
    opt.forget_seen = forget;
    RefPlanner p(std::string("ref-paper"), opt, 1.0);
    vehicle::State near;
    near.p = Vec3(4.0, 0.1, 0.1);  // by the +x fan's tip
    p.RebuildFrontiers(f.map);
    p.OnMapUpdate(f.map, mapping::ChangeSet{}, near);  // an empty change set: only the cleaning runs
    size_t near_count = 0;
    for (uint64_t k : p.frontiers().SafeFrontiers())
      if ((f.map.Center(UnpackKey(k)) - near.p).norm() < 3.0) ++near_count;
    ASSERT_GT(near_count, 0u);
    vehicle::State back;
    back.p = Vec3(-4.0, 0.1, 0.1);  // far from the +x tip now
    const SelectionStats st = p.Select(f.map, back, Aabb{}, 0.0);
    size_t within_back = 0;
    for (uint64_t k : p.frontiers().SafeFrontiers())
      if ((f.map.Center(UnpackKey(k)) - back.p).norm() < 3.0) ++within_back;
    EXPECT_EQ(st.seen, within_back + (forget ? near_count : 0)) << "forget_seen " << forget;
  }
}

// seen_in_fov: with a VLP-16-like field of view (+-15 deg), a frontier within r counts as seen
// only when its elevation from the MAV is inside the band; brute force over the safe set, on a map
// with one level fan and one fan pointing 45 deg down (its frontiers lie far outside the band).
// With the field of view all round, every frontier within r is seen, as the paper's rule has it.
TEST(RefPlanner, OnlyFrontiersInsideTheSensorFovAreSeen) {
  OccupancyMap map(SmallMapOptions());
  const Vec3 o(0.1, 0.1, 0.1);
  map.Integrate(Fan(o, Vec3(1, 0, 0), 8.0));
  map.Integrate(Fan(o, Vec3(-1, 0, -1), 8.0));
  SensorFov vlp;
  vlp.min_elevation_rad = DegToRad(-15.0);
  vlp.max_elevation_rad = DegToRad(15.0);
  vehicle::State s;
  s.p = o;
  for (bool limited : {false, true}) {
    RefOptions opt = Base();
    opt.cleaning_radius_m = 20.0;  // every frontier is within r
    opt.seen_in_fov = true;
    opt.new_frontiers_beyond_r = false;  // the frontiers here are all first known within r
    RefPlanner p(std::string("ref-paper"), opt, 1.0, limited ? vlp : SensorFov());
    p.RebuildFrontiers(map);
    size_t in_band = 0, below = 0;
    for (uint64_t k : p.frontiers().SafeFrontiers()) {
      const Vec3 d = map.Center(UnpackKey(k)) - o;
      const double e = std::atan2(d.z(), std::hypot(d.x(), d.y()));
      (std::abs(e) <= DegToRad(15.0) ? in_band : below)++;
    }
    ASSERT_GT(in_band, 0u);
    ASSERT_GT(below, 0u);
    const SelectionStats st = p.Select(map, s, Aabb{}, 0.0);
    EXPECT_EQ(st.seen, limited ? in_band : in_band + below) << "limited " << limited;
    EXPECT_EQ(st.candidates, limited ? below : 0u) << "limited " << limited;
    if (limited) {
      ASSERT_TRUE(st.found);
      EXPECT_GT(std::abs(st.chosen.gamma_rad), DegToRad(15.0)) << "a frontier outside the band";
      EXPECT_FALSE(st.chosen.local) << "outside V_beta: a Global frontier";
    }
    // forget_seen records the same: after an update at o and a move far away, the seen count
    // stays what the band allowed.
    p.OnMapUpdate(map, mapping::ChangeSet{}, s);
    vehicle::State far;
    far.p = Vec3(100, 100, 100);
    EXPECT_EQ(p.Select(map, far, Aabb{}, 0.0).seen, limited ? in_band : in_band + below);
  }
}

// seen_in_fov: a goal frontier the MAV reaches is deleted even though it still borders unknown
// space (here it lies below the band, so it is never seen); without seen_in_fov it is chosen again.
TEST(RefPlanner, AReachedGoalFrontierIsNotChosenAgain) {
  OccupancyMap map(SmallMapOptions());
  const Vec3 o(0.1, 0.1, 0.1);
  map.Integrate(Fan(o, Vec3(-1, 0, -1), 8.0));
  SensorFov vlp;
  vlp.min_elevation_rad = DegToRad(-15.0);
  vlp.max_elevation_rad = DegToRad(15.0);
  for (bool in_fov : {false, true}) {
    RefOptions opt = Base();
    opt.seen_in_fov = in_fov;
    opt.cleaning_radius_m = 0.5;
    RefPlanner p(std::string("ref-paper"), opt, 1.0, vlp);
    p.RebuildFrontiers(map);
    PlannerInput in;
    in.state.p = o;
    in.map = &map;
    in.time_left_s = 100;
    const Decision first = p.Plan(in);
    ASSERT_EQ(first.kind, Decision::Kind::kGoal);
    // Fly there (the map does not change: the frontier stays a frontier) and come back.
    in.state.p = first.goal + Vec3(0.3, 0, 0.6);  // within the goal tolerance, above the lip
    in.goal_reached = true;
    p.Plan(in);
    in.goal_reached = false;
    in.state.p = o;
    const Decision again = p.Plan(in);
    ASSERT_EQ(again.kind, Decision::Kind::kGoal) << again.reason;
    if (in_fov)
      EXPECT_GT((again.goal - first.goal).norm(), 0.1) << "the reached frontier is deleted";
    else
      EXPECT_LT((again.goal - first.goal).norm(), 1e-9) << "without seen_in_fov the same frontier wins";
  }
}

// The whole-map mode of the selection (the benchmark's plain alternative): SelectFrom over the
// whole-map pass equals Select over the incremental set, for both presets and several poses.
TEST(RefPlanner, SelectionOverTheWholeMapPassEqualsTheIncrementalOne) {
  TwoFans f;
  for (const std::string preset : {"ref-paper", "ref-code"}) {
    RefPlanner p = Feed(f.map, Base(), preset);
    const auto whole = FrontierSet::WholeMap(f.map, p.frontiers().options(), true);
    ASSERT_EQ(whole, p.frontiers().SafeFrontiers());
    for (double yaw : {0.0, 1.0, 2.5, -2.0}) {
      vehicle::State s;
      s.p = Vec3(0.3, -0.2, 0.1);
      s.yaw = yaw;
      const SelectionStats a = p.Select(f.map, s, Aabb{}, 0.0);
      const SelectionStats b = p.SelectFrom(f.map, whole, s, Aabb{}, 0.0);
      ASSERT_TRUE(a.found);
      EXPECT_EQ(a.chosen.key, b.chosen.key) << preset << " yaw " << yaw;
      EXPECT_EQ(a.chosen.cost, b.chosen.cost);
      EXPECT_EQ(a.local, b.local);
      EXPECT_EQ(a.global, b.global);
      EXPECT_EQ(a.seen, b.seen);
    }
  }
}

TEST(RefPlanner, UnreachableGoalIsBlacklisted) {
  TwoFans f;
  RefPlanner p = Feed(f.map, Base());
  PlannerInput in;
  in.state.p = Vec3(0.1, 0.1, 0.1);
  in.map = &f.map;
  in.time_left_s = 100;
  const Decision a = p.Plan(in);
  ASSERT_EQ(a.kind, Decision::Kind::kGoal);
  EXPECT_EQ(p.Plan(in).kind, Decision::Kind::kKeep);  // hysteresis: still a valid frontier
  in.goal_unreachable = true;
  in.last_goal = a.goal;
  const Decision b = p.Plan(in);
  ASSERT_EQ(b.kind, Decision::Kind::kGoal);
  EXPECT_GE((b.goal - a.goal).norm(), Base().blacklist_radius_m);
}

// planner.ref.z_band on the code's choices: the global distance choice and the local sector
// choice are the brute-force argmin, over the safe frontiers outside r, of the costs written out
// here from the modes' definitions (relative: +penalty per band crossed by |f_z - C_z|; absolute:
// +penalty when the frontier's own z is outside the band; off: none).
TEST(RefPlanner, ZBandModesAreTheBruteForceArgminOfTheCodesChoices) {
  OccupancyMap map(SmallMapOptions());
  const Vec3 o(0.1, 0.1, 0.1);
  map.Integrate(Fan(o, Vec3(-1, 0, 0), 5.0));  // level, behind
  map.Integrate(Fan(o, Vec3(-1, 0, 1), 5.0));  // 45 deg up, behind
  map.Integrate(Fan(o, Vec3(1, 0, 0), 5.0));   // level, ahead
  map.Integrate(Fan(o, Vec3(1, 0, 1), 5.0));   // 45 deg up, ahead
  for (const std::string mode : {"relative", "absolute", "off"}) {
    RefOptions opt = Base();
    opt.z_band = mode;
    RefPlanner p = Feed(map, opt, "ref-code");
    const RefOptions& r = p.options();
    for (const double yaw : {0.0, kPi / 2}) {  // ahead in view (local), then both fans to the side (global)
      vehicle::State s;
      s.p = o;
      s.yaw = yaw;
      const SelectionStats got = p.Select(map, s, Aabb{}, 0.0);
      ASSERT_TRUE(got.found) << mode;
      std::vector<std::pair<Vec3, double>> local, global;  // frontier, alpha
      for (uint64_t k : p.frontiers().SafeFrontiers()) {
        const Vec3 f = map.Center(UnpackKey(k));
        const double d = (f - o).norm();
        if (d < r.cleaning_radius_m) continue;
        const double alpha = WrapAngle(std::atan2(f.y() - o.y(), f.x() - o.x()) - yaw);
        (std::abs(alpha) < DegToRad(40.0) && d < 15.0 ? local : global).push_back({f, alpha});
      }
      double best = std::numeric_limits<double>::infinity();
      if (!local.empty()) {
        ASSERT_TRUE(got.chosen.local);
        std::map<int, int> count;
        const double w = DegToRad(r.sector_deg);
        for (const auto& [f, a] : local) ++count[static_cast<int>(std::floor((a + kPi) / w))];
        int bin = 0, n = -1;
        for (const auto& [b, c] : count)
          if (c > n || (c == n && std::abs(-kPi + (b + 0.5) * w) < std::abs(-kPi + (bin + 0.5) * w))) bin = b, n = c;
        for (const auto& [f, a] : local) {
          if (static_cast<int>(std::floor((a + kPi) / w)) != bin) continue;
          const bool out = f.z() > 2.0 || f.z() < 0.8;  // the code's local band
          best = std::min(best, std::abs(a) + (mode == "absolute" && out ? 10000.0 : 0.0));
        }
      } else {
        ASSERT_FALSE(got.chosen.local);
        for (const auto& [f, a] : global) {
          const double dz = std::abs(f.z() - o.z());
          double c = (f - o).norm();
          if (mode == "relative") c += (dz > 0.8 ? 5.0 : 0.0) + (dz > 2.0 ? 5.0 : 0.0);
          if (mode == "absolute" && (f.z() > 2.0 || f.z() < 1.0)) c += 1000.0;  // the code's global band
          best = std::min(best, c);
        }
      }
      EXPECT_NEAR(got.chosen.cost, best, 1e-9) << mode << " yaw " << yaw;
      if (mode == "absolute") {
        // Both fans reach into each band, so the band decides: the chosen frontier lies inside.
        const double lo = got.chosen.local ? 0.8 : 1.0;
        EXPECT_GE(got.chosen.position.z(), lo) << yaw;
        EXPECT_LE(got.chosen.position.z(), 2.0) << yaw;
      }
    }
  }
}

// planner.ref.goal_policy: what a second planning call answers after the MAV has turned round
// (yaw 0 -> pi: the frontiers behind are now ahead). Oracle: Select at the new state (the argmin
// itself, checked against brute force above); the policies' definitions.
TEST(RefPlanner, GoalPolicyHysteresisKeepsAcceptKeepsUntilCloseReselectTakesTheArgmin) {
  TwoFans f;
  for (const std::string policy : {"hysteresis", "accept", "reselect"}) {
    RefOptions opt = Base();
    opt.goal_policy = policy;
    if (policy == "accept") opt.goal_acceptance_m = 3.0;
    RefPlanner p = Feed(f.map, opt);
    PlannerInput in;
    in.state.p = Vec3(0.1, 0.1, 0.1);
    in.map = &f.map;
    in.time_left_s = 100;
    const Decision first = p.Plan(in);
    ASSERT_EQ(first.kind, Decision::Kind::kGoal) << policy;
    EXPECT_GT(first.goal.x(), 1.0);
    // Same state: every policy keeps (reselect: the argmin is the current goal).
    EXPECT_EQ(p.Plan(in).kind, Decision::Kind::kKeep) << policy;
    in.state.yaw = kPi;
    const SelectionStats argmin = p.Select(f.map, in.state, Aabb{}, 0.0);
    ASSERT_TRUE(argmin.found);
    ASSERT_LT(argmin.chosen.position.x(), -1.0);
    const double dist = (first.goal - in.state.p).norm();
    const Decision second = p.Plan(in);
    if (policy == "reselect") {
      ASSERT_EQ(second.kind, Decision::Kind::kGoal) << second.reason;
      EXPECT_EQ(second.goal, argmin.chosen.position);
    } else {
      // hysteresis: the goal is still a valid frontier; accept: it is farther than 3 m.
      ASSERT_GT(dist, 3.0);
      EXPECT_EQ(second.kind, Decision::Kind::kKeep) << policy << ": " << second.reason;
    }
  }
  // Within the acceptance distance the accept policy takes a new goal.
  RefOptions opt = Base();
  opt.goal_policy = "accept";
  opt.goal_acceptance_m = 3.0;
  RefPlanner p = Feed(f.map, opt);
  PlannerInput in;
  in.state.p = Vec3(0.1, 0.1, 0.1);
  in.map = &f.map;
  in.time_left_s = 100;
  const Decision first = p.Plan(in);
  ASSERT_EQ(first.kind, Decision::Kind::kGoal);
  in.state.p = first.goal + Vec3(-2.0, 0, 0);  // 2 m short of it
  EXPECT_EQ(p.Plan(in).kind, Decision::Kind::kGoal);
}

TEST(RefOptions, GoalPolicyResolvesFromThePresetAndTheAcceptanceDistance) {
  RefOptions o;
  EXPECT_EQ(o.Resolve("ref-code").goal_policy, "accept");
  EXPECT_EQ(o.Resolve("ref-code").goal_acceptance_m, 3.0);
  EXPECT_EQ(o.Resolve("ref-paper").goal_policy, "reselect");
  o.goal_acceptance_m = 1000.0;
  EXPECT_EQ(o.Resolve("ref-paper").goal_policy, "accept");
  RefOptions bad;
  bad.goal_policy = "accept";
  bad.goal_acceptance_m = 0.0;
  EXPECT_THROW(bad.Resolve("ref-paper"), InputError);
  RefOptions band;
  band.z_band = "absolute";
  band.z_band_global_min_m = 3.0;
  EXPECT_THROW(band.Resolve("ref-code"), InputError);
}

// planner.ref.new_frontiers_beyond_r (the code's frontier list): over a sequence of scans, the
// candidates are the voxels that were safe frontiers beyond r at the scan that first made them
// known and have stayed safe frontiers since, less those seen; with the option off, every safe
// frontier of the final map less those seen. Oracle: the whole-map frontier pass after every scan
// (FrontierSet::WholeMap) and the definitions, by brute force over the change sets. The scans: a
// fan along +x with a return at the cone's edge (its voxel occupied, so its frontier neighbours
// are unsafe when they are first known), then three single misses through that voxel, which read
// it free again and so make those neighbours safe frontiers that the code never lists.
TEST(RefPlanner, NewFrontiersBeyondRAreTheCodesFrontierList) {
  const Vec3 o(0.1, 0.1, 0.1);
  const Vec3 edge = o + 5.0 * Vec3(std::cos(DegToRad(9.0)), std::sin(DegToRad(9.0)), 0.0);
  std::vector<PointScan> scans = {Fan(o, Vec3(1, 0, 0), 10.0, {edge})};
  for (int i = 0; i < 3; ++i) {
    PointScan miss;
    miss.T_world_sensor.translation() = o;
    miss.max_range_m = 30.0f;
    const Vec3 d = 30.0 * (edge - o).normalized();
    miss.points_world.push_back((o + d).cast<float>());
    miss.points_sensor.push_back(d.cast<float>());
    miss.hit.push_back(PointScan::kMiss);
    scans.push_back(miss);
  }
  size_t counts[2] = {0, 0};
  for (const bool code_list : {true, false}) {
    RefOptions opt = Base();
    opt.new_frontiers_beyond_r = code_list;
    opt.cleaning_radius_m = 2.0;
    OccupancyMap map(SmallMapOptions());
    RefPlanner p("ref-paper", opt, 1.0);
    vehicle::State at;
    at.p = o;
    std::set<uint64_t> list, seen;
    std::vector<uint64_t> safe;
    for (const PointScan& scan : scans) {
      const mapping::ChangeSet& ch = map.Integrate(scan);
      p.OnMapUpdate(map, ch, at);
      safe = FrontierSet::WholeMap(map, p.frontiers().options(), true);
      const std::set<uint64_t> safe_set(safe.begin(), safe.end());
      std::erase_if(list, [&](uint64_t k) { return !safe_set.count(k); });
      for (const auto& k : ch.newly_known)
        if (safe_set.count(PackKey(k)) && (map.Center(k) - o).norm() > opt.cleaning_radius_m) list.insert(PackKey(k));
      for (uint64_t k : safe)
        if ((map.Center(UnpackKey(k)) - o).norm() < opt.cleaning_radius_m) seen.insert(k);
    }
    ASSERT_EQ(map.State(edge), VoxelState::kFree) << "the three misses read the edge voxel free";
    size_t expect = 0;
    for (uint64_t k : code_list ? std::vector<uint64_t>(list.begin(), list.end()) : safe) expect += !seen.count(k);
    vehicle::State far;
    far.p = Vec3(100, 100, 100);  // nothing within r of it
    const SelectionStats st = p.Select(map, far, Aabb{}, 0.0);
    EXPECT_EQ(st.candidates, expect) << (code_list ? "code list" : "any safe frontier");
    counts[code_list ? 0 : 1] = st.candidates;
  }
  EXPECT_LT(counts[0], counts[1]) << "the edge voxel's neighbours are safe frontiers only in the map, not in the list";
}

TEST(RefMission, BothPresetsExploreTheSmallCaveWithoutCollision) {
  for (const std::string preset : {"ref-paper", "ref-code"}) {
    const sim::LoadedScenario sc =
        sim::LoadScenario(std::string(CAVEBENCH_SOURCE_DIR) + "/scenarios/smoke_ref.yaml", {"planner.name=" + preset});
    sim::RunOptions ro;
    ro.out_dir = std::filesystem::path(CAVEBENCH_BINARY_DIR) / "test_tmp" / "exploration" / preset;
    ro.quiet = true;
    const sim::RunSummary r = sim::RunMission(sc, ro);
    EXPECT_EQ(r.collisions, 0) << preset;
    // What the start sees: the volume after the first seconds, from the timeseries.
    EXPECT_GT(r.explored_volume_m3, 800.0) << preset << ": " << r.status_reason;
    EXPECT_GT(r.distance_m, 30.0) << preset;
  }
}

}  // namespace
}  // namespace cb::exploration
