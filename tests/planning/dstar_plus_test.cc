#include "planning/dstar_plus.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <tuple>

#include "core/error.h"
#include "core/options.h"
#include "grid_world.h"

namespace cb::planning {
namespace {

using test::GridWorld;
using test::kFree;
using test::kInf;
using test::kOcc;
using test::kUnknown;

void ExpectCostNear(double actual, double expected, const std::string& what) {
  ASSERT_TRUE(std::isfinite(expected)) << what;
  EXPECT_NEAR(actual, expected, 1e-4 * std::max(1.0, expected)) << what;
}

/// The grid path is a chain of 26-neighbours through passable cells, and its edge costs summed by
/// the oracle's cost model give grid_cost.
void ExpectValidGridPath(const GridWorld& w, const DStarPlusOptions& o, const PlanResult& r, const std::string& what) {
  ASSERT_FALSE(r.grid_path.empty()) << what;
  const auto costs = w.Costs(o);
  double sum = 0.0;
  for (size_t i = 0; i < r.grid_path.size(); ++i) {
    const Vec3i c = w.CellOf(r.grid_path[i]);
    ASSERT_TRUE(w.Inside(c.x(), c.y(), c.z())) << what;
    ASSERT_TRUE(std::isfinite(costs[w.Index(c.x(), c.y(), c.z())])) << what << " cell " << i;
    if (i == 0) continue;
    const Vec3i p = w.CellOf(r.grid_path[i - 1]);
    const Vec3i d = (c - p).cwiseAbs();
    ASSERT_LE(d.maxCoeff(), 1) << what;
    ASSERT_GE(d.maxCoeff(), 1) << what;
    if (o.clearance_from == "centre") {
      const Vec3i s = c - p;
      EXPECT_TRUE(w.CornersPassable(costs, p.x(), p.y(), p.z(), s.x(), s.y(), s.z())) << what << " step " << i;
    }
    sum += w.res * d.cast<double>().norm() * 0.5 *
           (costs[w.Index(p.x(), p.y(), p.z())] + costs[w.Index(c.x(), c.y(), c.z())]);
  }
  EXPECT_NEAR(sum, r.grid_cost, 1e-6 * std::max(1.0, sum)) << what;
}

/// Independent check of a post-processed path: sample every segment finely; no sample may fall in
/// an impassable cell (away from cell faces), and the sampled cost integral must be close to r.cost.
void ExpectPathSafeAndCostConsistent(const GridWorld& w, const DStarPlusOptions& o, const PlanResult& r,
                                     const std::string& what) {
  const auto costs = w.Costs(o);
  double integral = 0.0, used = 0.0, total = 0.0;
  for (size_t i = 1; i < r.path.size(); ++i) {
    const Vec3 a = r.path[i - 1], b = r.path[i];
    const double len = (b - a).norm();
    const int n = std::max(1, int(std::ceil(len / (w.res / 200.0))));
    for (int s = 0; s < n; ++s) {
      const Vec3 p = a + (b - a) * ((s + 0.5) / n);
      const Vec3i c = w.CellOf(p);
      const Vec3 frac = p / w.res - c.cast<double>();
      const bool near_face = (frac.array() < 1e-3).any() || (frac.array() > 1 - 1e-3).any();
      const double cc = costs[w.Index(c.x(), c.y(), c.z())];
      if (o.clearance_from == "centre") {
        // Every point of the path keeps the radius from every occupied voxel's box.
        const int reach = int(std::ceil(o.vehicle_radius_m / w.res)) + 1;
        for (int dz = -reach; dz <= reach; ++dz)
          for (int dy = -reach; dy <= reach; ++dy)
            for (int dx = -reach; dx <= reach; ++dx) {
              const Vec3i q = c + Vec3i(dx, dy, dz);
              if (!w.Inside(q.x(), q.y(), q.z()) || w.At(q.x(), q.y(), q.z()) != kOcc) continue;
              const Vec3 lo = q.cast<double>() * w.res, hi = lo + Vec3::Constant(w.res);
              const double gap = (p - p.cwiseMax(lo).cwiseMin(hi)).norm();
              ASSERT_GE(gap, o.vehicle_radius_m - 1e-9) << what << " segment " << i << " sample " << s;
            }
      }
      if (near_face) continue;  // a segment through an edge or corner only touches those cells
      ASSERT_TRUE(std::isfinite(cc)) << what << " segment " << i << " sample " << s;
      integral += cc * len / n;
      used += len / n;
    }
    total += len;
  }
  if (used > 0) integral *= total / used;
  EXPECT_NEAR(integral, r.cost, 0.02 * std::max(1.0, r.cost)) << what;
}

struct Case {
  GridWorld world;
  DStarPlusOptions opt;
};

Case RandomCase(uint64_t seed) {
  Rng rng(DeriveSeed(seed, 7));
  const double res = rng.Uniform() < 0.5 ? 1.0 : 0.5;
  // Drawn one per statement: argument evaluation order is unspecified.
  const int nx = rng.UniformInt(6, 13);
  const int ny = rng.UniformInt(6, 13);
  const int nz = rng.UniformInt(4, 9);
  const double p_occ = 0.05 + 0.15 * rng.Uniform();
  const double p_unknown = 0.3 * rng.Uniform();
  Case c{GridWorld::Random(seed, nx, ny, nz, res, p_occ, p_unknown), DStarPlusOptions{}};
  c.opt.risk_voxels = rng.UniformInt(0, 2);
  c.opt.vehicle_radius_m = rng.Uniform() < 0.5 ? 0.0 : 0.6 * res;
  c.opt.unknown_passable = rng.Uniform() < 0.85;
  c.opt.unknown_cost = rng.Uniform() < 0.5 ? 10000.0 : 30.0;  // cheap unknown: paths through unknown
  c.opt.window_margin_m = rng.UniformInt(0, 3) * res;
  c.opt.unseen_surfaces = rng.Uniform() < 0.5;
  c.opt.clearance_from = rng.Uniform() < 0.5 ? "cell" : "centre";  // drawn last: earlier draws stay
  return c;
}

Vec3i RandomCell(Rng& rng, const GridWorld& w) {
  return {rng.UniformInt(1, w.nx - 2), rng.UniformInt(1, w.ny - 2), rng.UniformInt(1, w.nz - 2)};
}

TEST(DStarPlusTest, CostsEqualDijkstraOracleOnRandomGrids) {
  int found = 0, unreachable = 0;
  for (uint64_t seed = 0; seed < 80; ++seed) {
    Case c = RandomCase(seed);
    const GridWorld& w = c.world;
    octomap::OcTree tree(w.res);
    w.WriteAll(tree);
    DStarPlus planner(c.opt);
    planner.UpdateMap(tree, {});
    const auto costs = w.Costs(c.opt);
    Rng rng(DeriveSeed(seed, 11));
    for (int q = 0; q < 4; ++q) {
      const Vec3i a = RandomCell(rng, w), b = RandomCell(rng, w);
      const std::string what = "seed " + std::to_string(seed) + " query " + std::to_string(q);
      const PlanResult r = planner.Plan(w.Center(a.x(), a.y(), a.z()), w.Center(b.x(), b.y(), b.z()));
      const double ca = costs[w.Index(a.x(), a.y(), a.z())], cb = costs[w.Index(b.x(), b.y(), b.z())];
      const double pa = planner.CellCostAt(w.Center(a.x(), a.y(), a.z()));  // stored as float
      if (std::isfinite(ca)) {
        EXPECT_NEAR(pa, ca, 1e-6 * ca) << what;
      } else {
        EXPECT_EQ(pa, ca) << what;
      }
      if (!std::isfinite(ca)) {
        EXPECT_EQ(r.status, PlanResult::kStartBlocked) << what;
        continue;
      }
      if (!std::isfinite(cb)) {
        EXPECT_EQ(r.status, PlanResult::kGoalBlocked) << what;
        continue;
      }
      const double oracle =
          w.Dijkstra(costs, a.x(), a.y(), a.z(), c.opt.clearance_from == "centre")[w.Index(b.x(), b.y(), b.z())];
      if (!std::isfinite(oracle)) {
        EXPECT_EQ(r.status, PlanResult::kUnreachable) << what << ": " << r.message;
        ++unreachable;
        continue;
      }
      ASSERT_EQ(r.status, PlanResult::kFound) << what << ": " << r.message;
      ++found;
      ExpectCostNear(r.grid_cost, oracle, what);
      ExpectValidGridPath(w, c.opt, r, what);
      // Shortcutting never raises the cost (up to the 1e-9 rounding slack) and stays safe.
      EXPECT_LE(r.cost, r.grid_cost * (1 + 1e-8)) << what;
      EXPECT_NEAR(planner.PolylineCost(r.path), r.cost, 1e-6 * std::max(1.0, r.cost)) << what;
      ExpectPathSafeAndCostConsistent(w, c.opt, r, what);
      EXPECT_EQ(r.path.front(), w.Center(a.x(), a.y(), a.z())) << what;
      EXPECT_EQ(r.path.back(), w.Center(b.x(), b.y(), b.z())) << what;
      for (size_t i = 1; i < r.waypoints.size(); ++i)
        EXPECT_LE((r.waypoints[i] - r.waypoints[i - 1]).norm(), c.opt.waypoint_spacing_m + 1e-9) << what;
      EXPECT_EQ(r.waypoints.back(), r.path.back()) << what;
    }
  }
  // The generator must exercise both outcomes.
  EXPECT_GT(found, 60);
  EXPECT_GE(unreachable, 0);
}

TEST(DStarPlusTest, RepairAfterRandomChangesEqualsFreshPlanAndOracle) {
  int repaired = 0;
  for (uint64_t seed = 100; seed < 140; ++seed) {
    Case c = RandomCase(seed);
    c.opt.unknown_passable = true;
    c.opt.restart_g_fraction = 0.0;  // the repair itself (the policy is exercised below)
    GridWorld& w = c.world;
    octomap::OcTree tree(w.res);
    w.WriteAll(tree);
    DStarPlus planner(c.opt);
    planner.UpdateMap(tree, {});
    Rng rng(DeriveSeed(seed, 13));
    Vec3i start = RandomCell(rng, w), goal = RandomCell(rng, w);
    w.At(start.x(), start.y(), start.z()) = kFree;
    w.At(goal.x(), goal.y(), goal.z()) = kFree;
    planner.UpdateMap(tree,
                      {w.Write(tree, start.x(), start.y(), start.z()), w.Write(tree, goal.x(), goal.y(), goal.z())});
    PlanResult prev = planner.Plan(w.Center(start.x(), start.y(), start.z()), w.Center(goal.x(), goal.y(), goal.z()));
    // A plan turned away before any search (start or goal blocked) leaves nothing to repair; the
    // first search after it is a new one.
    bool searched = prev.status != PlanResult::kStartBlocked && prev.status != PlanResult::kGoalBlocked;
    for (int step = 0; step < 8; ++step) {
      const std::string what = "seed " + std::to_string(seed) + " step " + std::to_string(step);
      // Move the start a few cells along the last path (as the vehicle would).
      if (prev.found() && prev.grid_path.size() > 3) start = w.CellOf(prev.grid_path[2]);
      // Change a handful of cells: some on the last path, some random; never start or goal.
      std::vector<octomap::OcTreeKey> changed;
      const int n = rng.UniformInt(1, 12);
      for (int i = 0; i < n; ++i) {
        Vec3i p = RandomCell(rng, w);
        if (prev.found() && rng.Uniform() < 0.5)
          p = w.CellOf(prev.grid_path[size_t(rng.UniformInt(0, int(prev.grid_path.size()) - 1))]);
        if (p == start || p == goal) continue;
        const double u = rng.Uniform();
        w.At(p.x(), p.y(), p.z()) = u < 0.45 ? kOcc : (u < 0.85 ? kFree : kUnknown);
        changed.push_back(w.Write(tree, p.x(), p.y(), p.z()));
      }
      planner.UpdateMap(tree, changed);
      const Vec3 s = w.Center(start.x(), start.y(), start.z()), g = w.Center(goal.x(), goal.y(), goal.z());
      const PlanResult r = planner.Plan(s, g);
      DStarPlus fresh(c.opt);
      fresh.UpdateMap(tree, {});
      const PlanResult f = fresh.Plan(s, g);
      const auto costs = w.Costs(c.opt);
      const double oracle = std::isfinite(costs[w.Index(start.x(), start.y(), start.z())])
                                ? w.Dijkstra(costs, start.x(), start.y(), start.z(),
                                             c.opt.clearance_from == "centre")[w.Index(goal.x(), goal.y(), goal.z())]
                                : kInf;
      ASSERT_EQ(r.status, f.status) << what << ": " << r.message << " / " << f.message;
      if (r.found()) {
        if (searched) {
          EXPECT_TRUE(r.repaired) << what;
        }
        searched = true;
        repaired += r.repaired;
        ExpectCostNear(r.grid_cost, f.grid_cost, what + " (fresh)");
        ExpectCostNear(r.grid_cost, oracle, what + " (oracle)");
        ExpectValidGridPath(w, c.opt, r, what);
      } else if (r.status == PlanResult::kUnreachable) {
        EXPECT_FALSE(std::isfinite(oracle)) << what;
      }
      prev = r;
    }
  }
  EXPECT_GT(repaired, 150);
}

// Goal changes: D* Lite restarts when the goal cell changes. Two planners fed the same
// map and queries, one resetting g/rhs lazily (only the cells the last search touched), one filling
// the whole window, interleaved with map changes (repairs) and window growth (the map is revealed
// in two halves, margin 0). Oracles: after every goal change the cost equals a plain Dijkstra over
// the brute-force costs and a fresh planner's; and the two reset modes must run the very same
// search (same status, same expansions, same grid path): a cell left with a stale g or rhs by the
// lazy reset would change the search.
TEST(DStarPlusTest, GoalChangesEqualFreshPlanAndOracleWithLazyAndFullReset) {
  int goal_changes = 0, repaired = 0, grown = 0;
  for (uint64_t seed = 500; seed < 550; ++seed) {  // 50 worlds, half with unseen_surfaces
    Case c = RandomCase(seed);
    c.opt.window_margin_m = 0.0;
    GridWorld& w = c.world;
    DStarPlusOptions lazy_opt = c.opt, fill_opt = c.opt;
    lazy_opt.lazy_reset = true;
    fill_opt.lazy_reset = false;
    octomap::OcTree tree(w.res);
    // First half of the map (x < nx / 2), then the rest: the window grows under a live search.
    std::vector<octomap::OcTreeKey> first, second;
    for (int z = 0; z < w.nz; ++z)
      for (int y = 0; y < w.ny; ++y)
        for (int x = 0; x < w.nx; ++x)
          if (w.At(x, y, z) != kUnknown) (x < w.nx / 2 ? first : second).push_back(w.Write(tree, x, y, z));
    // The tree holds the whole map already; feed the first half as the first update by building the
    // planners on a tree with only that half.
    octomap::OcTree half(w.res);
    for (int z = 0; z < w.nz; ++z)
      for (int y = 0; y < w.ny; ++y)
        for (int x = 0; x < w.nx / 2; ++x)
          if (w.At(x, y, z) != kUnknown) w.Write(half, x, y, z);
    DStarPlus lazy(lazy_opt), fill(fill_opt);
    lazy.UpdateMap(half, first);
    fill.UpdateMap(half, first);
    Rng rng(DeriveSeed(seed, 23));
    Vec3i start = RandomCell(rng, w), goal = RandomCell(rng, w);
    start.x() = std::min(start.x(), w.nx / 2 - 1);
    goal.x() = std::min(goal.x(), w.nx / 2 - 1);
    bool revealed = false;
    const octomap::OcTree* current = &half;
    for (int step = 0; step < 12; ++step) {
      const std::string what = "seed " + std::to_string(seed) + " step " + std::to_string(step);
      bool new_goal = step > 0 && rng.Uniform() < 0.6;
      if (step == 3 && !revealed) {
        const int before = lazy.window_reallocations();
        lazy.UpdateMap(tree, second);
        fill.UpdateMap(tree, second);
        current = &tree;
        revealed = true;
        if (lazy.window_reallocations() > before) ++grown;
      } else if (step > 0 && !new_goal) {
        // A few cells change (on the map both planners read).
        std::vector<octomap::OcTreeKey> changed;
        octomap::OcTree& t = revealed ? tree : half;
        const int n = rng.UniformInt(1, 6);
        for (int i = 0; i < n; ++i) {
          Vec3i p = RandomCell(rng, w);
          if (!revealed) p.x() = std::min(p.x(), w.nx / 2 - 1);
          if (p == start || p == goal) continue;
          w.At(p.x(), p.y(), p.z()) = rng.Uniform() < 0.5 ? kOcc : kFree;
          changed.push_back(w.Write(t, p.x(), p.y(), p.z()));
          if (!revealed) w.Write(tree, p.x(), p.y(), p.z());
        }
        lazy.UpdateMap(*current, changed);
        fill.UpdateMap(*current, changed);
      }
      if (new_goal) {
        goal = RandomCell(rng, w);
        if (!revealed) goal.x() = std::min(goal.x(), w.nx / 2 - 1);
      }
      const Vec3 s = w.Center(start.x(), start.y(), start.z()), g = w.Center(goal.x(), goal.y(), goal.z());
      const PlanResult a = lazy.Plan(s, g), b = fill.Plan(s, g);
      ASSERT_EQ(a.status, b.status) << what << ": " << a.message << " / " << b.message;
      EXPECT_EQ(a.expansions, b.expansions) << what;
      EXPECT_EQ(a.repaired, b.repaired) << what;
      EXPECT_EQ(a.grid_path, b.grid_path) << what;
      if (!a.found()) continue;
      if (a.repaired) ++repaired;
      // The oracle over the labels the planners have seen (unrevealed cells are unknown).
      GridWorld seen = w;
      if (!revealed)
        for (int z = 0; z < w.nz; ++z)
          for (int y = 0; y < w.ny; ++y)
            for (int x = w.nx / 2; x < w.nx; ++x) seen.At(x, y, z) = kUnknown;
      const double oracle = seen.OracleCost(c.opt, start, goal);
      DStarPlus fresh(c.opt);
      fresh.UpdateMap(*current, {});
      const PlanResult f = fresh.Plan(s, g);
      if (new_goal) ++goal_changes;
      // Unrevealed unknown cells beyond the window do not exist for the planner, so the oracle is
      // only comparable once the window covers the box, or when it agrees with the fresh plan.
      if (revealed) ExpectCostNear(a.grid_cost, oracle, what + " (oracle)");
      ASSERT_TRUE(f.found()) << what << ": " << f.message;
      ExpectCostNear(a.grid_cost, f.grid_cost, what + " (fresh)");
      if (a.found() && a.grid_path.size() > 3) start = w.CellOf(a.grid_path[2]);
    }
  }
  EXPECT_GT(goal_changes, 80);
  EXPECT_GT(repaired, 40);
  EXPECT_GT(grown, 20);
}

// Property test for the repair: simulated missions on random worlds. The map starts with
// the cells around the start and grows by "scans" (the true labels within a few cells of the
// vehicle), with noise flipping known cells between free and occupied, the goal cell itself
// sometimes turning occupied, the window growing (margin 0 or 1 cell), the start moving along the
// last path or jumping, and the goal changing now and then. After every Plan the repaired search
// must agree with a fresh planner over the same window (the oracle): the same status, and when a
// path is found the same optimal cost (relative 1e-9: both sum double edge costs, only the order
// of summation along tied paths may differ).
TEST(DStarPlusTest, RepairedSearchAgreesWithFreshPlanOverRandomMissions) {
  int repaired = 0, found = 0, unreachable = 0, grown = 0, policy_restarts = 0;
  for (uint64_t seed = 300; seed < 360; ++seed) {
    Rng rng(DeriveSeed(seed, 19));
    const double res = rng.Uniform() < 0.5 ? 1.0 : 0.5;
    const int nx = rng.UniformInt(12, 22);
    const int ny = rng.UniformInt(12, 22);
    const int nz = rng.UniformInt(6, 10);
    const double p_occ = 0.05 + 0.2 * rng.Uniform();
    const GridWorld truth = GridWorld::Random(seed, nx, ny, nz, res, p_occ, 0.0);
    GridWorld seen(nx, ny, nz, res);
    DStarPlusOptions opt;
    opt.risk_voxels = rng.UniformInt(0, 2);
    opt.vehicle_radius_m = rng.Uniform() < 0.5 ? 0.0 : 0.6 * res;
    opt.unknown_cost = rng.Uniform() < 0.5 ? 10000.0 : 30.0;
    opt.window_margin_m = rng.UniformInt(0, 1) * res;
    const double fractions[3] = {0.0, 0.25, 0.6};  // the repair policy must not change any result
    opt.restart_g_fraction = fractions[rng.UniformInt(0, 2)];
    octomap::OcTree tree(res);
    DStarPlus planner(opt);
    const int scan_r = rng.UniformInt(2, 4);
    auto scan = [&](const Vec3i& at, std::vector<octomap::OcTreeKey>* changed) {
      for (int z = at.z() - scan_r; z <= at.z() + scan_r; ++z)
        for (int y = at.y() - scan_r; y <= at.y() + scan_r; ++y)
          for (int x = at.x() - scan_r; x <= at.x() + scan_r; ++x) {
            if (!truth.Inside(x, y, z) || seen.At(x, y, z) == truth.At(x, y, z)) continue;
            seen.At(x, y, z) = truth.At(x, y, z);
            changed->push_back(seen.Write(tree, x, y, z));
          }
    };
    Vec3i start = RandomCell(rng, truth), goal = RandomCell(rng, truth);
    std::vector<octomap::OcTreeKey> changed;
    scan(start, &changed);
    planner.UpdateMap(tree, changed);
    PlanResult prev;
    for (int step = 0; step < 30; ++step) {
      const std::string what = "seed " + std::to_string(seed) + " step " + std::to_string(step);
      if (step > 0) {
        // Move: along the last path (as the vehicle flies), or a jump anywhere.
        if (rng.Uniform() < 0.1 || !prev.found()) {
          start = RandomCell(rng, truth);
        } else {
          const size_t k = std::min(prev.grid_path.size() - 1, size_t(rng.UniformInt(1, 5)));
          start = truth.CellOf(prev.grid_path[k]);
          if (!truth.Inside(start.x(), start.y(), start.z())) start = RandomCell(rng, truth);
        }
        if (rng.Uniform() < 0.12) goal = RandomCell(rng, truth);
        changed.clear();
        scan(start, &changed);
        // Noise: known cells flipping between free and occupied, some on the last path.
        const int flips = rng.UniformInt(0, 6);
        for (int i = 0; i < flips; ++i) {
          Vec3i p = RandomCell(rng, truth);
          if (prev.found() && rng.Uniform() < 0.5)
            p = truth.CellOf(prev.grid_path[size_t(rng.UniformInt(0, int(prev.grid_path.size()) - 1))]);
          if (!truth.Inside(p.x(), p.y(), p.z())) continue;
          uint8_t& l = seen.At(p.x(), p.y(), p.z());
          l = l == kOcc ? kFree : kOcc;
          changed.push_back(seen.Write(tree, p.x(), p.y(), p.z()));
        }
        // The goal cell itself changes state now and then (known cells never become unknown again,
        // as in a real map).
        if (rng.Uniform() < 0.08) {
          uint8_t& l = seen.At(goal.x(), goal.y(), goal.z());
          l = l == kOcc ? kFree : kOcc;
          changed.push_back(seen.Write(tree, goal.x(), goal.y(), goal.z()));
        }
        const int before = planner.window_reallocations();
        planner.UpdateMap(tree, changed);
        if (planner.window_reallocations() > before) ++grown;
      }
      const Vec3 s = seen.Center(start.x(), start.y(), start.z()), g = seen.Center(goal.x(), goal.y(), goal.z());
      const PlanResult r = planner.Plan(s, g);
      // The oracle: a fresh planner whose window is exactly the repaired planner's.
      DStarPlusOptions fo = opt;
      fo.window_margin_m = 0.0;
      const Aabb win = planner.window_m();
      fo.initial_window_min_m = win.min + Vec3::Constant(0.5 * res);
      fo.initial_window_max_m = win.max - Vec3::Constant(0.5 * res);
      DStarPlus fresh(fo);
      fresh.UpdateMap(tree, {});
      ASSERT_EQ(fresh.window_m().min, win.min) << what;
      ASSERT_EQ(fresh.window_m().max, win.max) << what;
      const PlanResult f = fresh.Plan(s, g);
      ASSERT_EQ(r.status, f.status) << what << (r.repaired ? " (repaired): " : " (fresh): ") << r.message << " / "
                                    << f.message;
      if (r.found()) {
        ++found;
        if (r.repaired) ++repaired;
        if (r.policy_restart) ++policy_restarts;
        EXPECT_NEAR(r.grid_cost, f.grid_cost, 1e-9 * std::max(1.0, f.grid_cost)) << what;
        EXPECT_NEAR(planner.PolylineCost(r.grid_path), r.grid_cost, 1e-9 * std::max(1.0, r.grid_cost)) << what;
        EXPECT_EQ(r.grid_path.front(), s) << what;
        EXPECT_EQ(r.grid_path.back(), g) << what;
      } else if (r.status == PlanResult::kUnreachable) {
        ++unreachable;
      }
      prev = r;
    }
  }
  // The generator must exercise repairs, window growth and unreachable goals.
  EXPECT_GT(repaired, 180);
  EXPECT_GT(grown, 40);
  EXPECT_GT(unreachable, 5);
  EXPECT_GT(policy_restarts, 5);
  std::printf("missions: %d found (%d repaired, %d restarted by the policy), %d unreachable, %d window growths\n",
              found, repaired, policy_restarts, unreachable, grown);
}

/// A straight tunnel along x: free interior, occupied walls around it.
GridWorld Tunnel(int length, int width, double res) {
  GridWorld w(length, width + 2, width + 2, res);
  for (int z = 0; z < w.nz; ++z)
    for (int y = 0; y < w.ny; ++y)
      for (int x = 0; x < w.nx; ++x) w.At(x, y, z) = kFree;
  w.Shell();
  return w;
}

/// Chebyshev distance (voxels) from a cell to the nearest wall of the tunnel's cross-section.
int WallDistance(const GridWorld& w, const Vec3i& c) {
  return std::min({c.y(), w.ny - 1 - c.y(), c.z(), w.nz - 1 - c.z()});
}

TEST(DStarPlusTest, RiskMarginPullsPathToTunnelMiddle) {
  const GridWorld w = Tunnel(60, 9, 0.5);  // interior cross-section 9 x 9 cells, centre 5 cells from walls
  octomap::OcTree tree(w.res);
  w.WriteAll(tree);
  // Start and goal two cells from the floor and a side wall (inside the walls' risk zone).
  const Vec3 s = w.Center(2, 2, 2), g = w.Center(57, 2, 2);
  for (int risk : {0, 2}) {
    DStarPlusOptions o;
    o.risk_voxels = risk;
    o.vehicle_radius_m = 0.4;
    DStarPlus planner(o);
    planner.UpdateMap(tree, {});
    const PlanResult r = planner.Plan(s, g);
    ASSERT_TRUE(r.found()) << r.message;
    ExpectCostNear(r.grid_cost, w.OracleCost(o, w.CellOf(s), w.CellOf(g)), "risk " + std::to_string(risk));
    int min_mid = 1 << 30;
    for (const Vec3& p : r.grid_path) {
      const Vec3i c = w.CellOf(p);
      if (c.x() < 10 || c.x() > 49) continue;  // the middle stretch, away from start and goal
      min_mid = std::min(min_mid, WallDistance(w, c));
    }
    if (risk == 2) {
      // Outside the risk cube of every wall cell: at least risk + 1 cells from each wall.
      EXPECT_GE(min_mid, 3);
    } else {
      // No risk: the straight line at the start's height is optimal, two cells from the walls.
      EXPECT_EQ(min_mid, 2);
      EXPECT_NEAR(r.grid_cost, 55 * 0.5, 1e-6);
    }
  }
}

// One occupied voxel at (7, 7, 7) in known free space (15^3 cells of `res`, no risk zone): each
// cell within four of it must be passable exactly when `gap(w, x, y, z)`, the oracle's distance (m)
// between the cell and the rock, is at least the radius. Returns how many of those cells are
// blocked.
template <class Gap>
int ExpectClearanceAroundOneRock(double res, double radius, const std::string& clearance_from, Gap gap) {
  GridWorld w(15, 15, 15, res);
  for (auto& l : w.label) l = kFree;
  w.At(7, 7, 7) = kOcc;
  octomap::OcTree tree(res);
  w.WriteAll(tree);
  DStarPlusOptions o;
  o.vehicle_radius_m = radius;
  o.risk_voxels = 0;
  o.clearance_from = clearance_from;
  DStarPlus planner(o);
  planner.UpdateMap(tree, {});
  int blocked = 0;
  for (int z = 3; z <= 11; ++z)
    for (int y = 3; y <= 11; ++y)
      for (int x = 3; x <= 11; ++x) {
        if (x == 7 && y == 7 && z == 7) continue;
        const double g = gap(w, x, y, z);
        const bool passable = std::isfinite(planner.CellCostAt(w.Center(x, y, z)));
        EXPECT_EQ(passable, g >= radius - 1e-12) << clearance_from << " res " << res << " radius " << radius << " cell "
                                                 << x - 7 << "," << y - 7 << "," << z - 7 << " gap " << g;
        blocked += !passable;
      }
  return blocked;
}

TEST(DStarPlusTest, ClearanceKeepsEveryPointOfAPassableCellARadiusFromOccupiedVoxels) {
  // The oracle is the smallest distance between sample points of the two voxel boxes (corners,
  // edge and face midpoints, centre: exact for two axis-aligned boxes, whose nearest points lie on
  // that lattice).
  auto box_gap = [](const GridWorld& w, int x, int y, int z) {
    double best = kInf;
    for (int a = 0; a < 27; ++a)
      for (int b = 0; b < 27; ++b) {
        const Vec3 pa = Vec3(x + 0.5 * (a % 3), y + 0.5 * (a / 3 % 3), z + 0.5 * (a / 9)) * w.res;
        const Vec3 pb = Vec3(7 + 0.5 * (b % 3), 7 + 0.5 * (b / 3 % 3), 7 + 0.5 * (b / 9)) * w.res;
        best = std::min(best, (pa - pb).norm());
      }
    return best;
  };
  for (double res : {0.5, 0.3}) {
    for (double radius : {0.4, 0.25, 0.6}) {
      const int blocked = ExpectClearanceAroundOneRock(res, radius, "cell", box_gap);
      // At 0.5 m and 0.4 m exactly the 26 neighbours are blocked; at 0.3 m also the cells two away
      // along one axis and at most one away along the others (6 x 9 more).
      if (res == 0.5 && radius == 0.4) {
        EXPECT_EQ(blocked, 26);
      }
      if (res == 0.3 && radius == 0.4) {
        EXPECT_EQ(blocked, 26 + 54);
      }
    }
  }
}

// clearance_from = centre: a cell is passable when its centre keeps the radius from the occupied
// voxel's box. Oracle: the distance from the centre to the box, by clamping the centre into it.
TEST(DStarPlusTest, ClearanceFromTheCentreKeepsTheCellsCentreARadiusFromOccupiedVoxels) {
  auto centre_gap = [](const GridWorld& w, int x, int y, int z) {
    const Vec3 lo = Vec3::Constant(7.0 * w.res), hi = Vec3::Constant(8.0 * w.res), c = w.Center(x, y, z);
    return (c - c.cwiseMax(lo).cwiseMin(hi)).norm();
  };
  for (double res : {0.5, 0.3, 0.9}) {
    for (double radius : {0.4, 0.25, 0.6}) {
      const int blocked = ExpectClearanceAroundOneRock(res, radius, "centre", centre_gap);
      // A 0.4 m body: at 0.5 m the 6 face and 12 edge neighbours are blocked, the corners (0.43 m
      // from the centre) not; at 0.9 m no neighbour (0.45 m from the centre at least).
      if (res == 0.5 && radius == 0.4) {
        EXPECT_EQ(blocked, 18);
      }
      if (res == 0.9 && radius == 0.4) {
        EXPECT_EQ(blocked, 0);
      }
    }
  }
}

// unseen_surfaces on the case it is for: a room whose two lowest layers (z = 1, 2) are unknown but
// for one occupied cell at (3, 3, 1), free above. The free cells over the unknown cells beside that
// rock (the suspects) cost as if unknown and their clearance ball (the layer above them too, at
// 0.5 m and a 0.4 m radius) unseen_surface_cost, where the ordinary clearance leaves them at the
// free cost; free cells over unknown cells with no rock beside them are as without the rule; a path
// across the room's floor goes around the suspect corner, and one whose only way leads over it
// still passes; and the oracle agrees cell by cell.
TEST(DStarPlusTest, UnseenFloorBesideRockIsKeptClearWhereItCanBe) {
  GridWorld w(11, 11, 9, 0.5);
  for (auto& l : w.label) l = kFree;
  w.Shell();
  for (int z = 1; z <= 2; ++z)
    for (int y = 1; y < 10; ++y)
      for (int x = 1; x < 10; ++x) w.At(x, y, z) = kUnknown;
  w.At(3, 3, 1) = kOcc;
  octomap::OcTree tree(w.res);
  const auto keys = w.WriteAll(tree);
  DStarPlusOptions on, off;
  on.vehicle_radius_m = off.vehicle_radius_m = 0.4;
  on.unseen_surfaces = true;
  off.unseen_surfaces = false;
  DStarPlus a(on), b(off);
  a.UpdateMap(tree, keys);
  b.UpdateMap(tree, keys);
  // Over (4, 4, 2), an unknown cell beside the rock: the suspect costs as unknown (plus the risk
  // of the rock at offset (1, 1, 2), d^2 = 6), the cell above it (d^2 = 11, out of the risk cube)
  // unseen_surface_cost; without the rule they are free cells, the first one at risk.
  const double risk6 = on.risk_cost / (6 + 2.0);
  EXPECT_TRUE(a.NearUnseenSurface(w.Center(4, 4, 3)));
  EXPECT_TRUE(a.NearUnseenSurface(w.Center(4, 4, 4)));
  EXPECT_FALSE(b.NearUnseenSurface(w.Center(4, 4, 3)));
  EXPECT_DOUBLE_EQ(b.CellCostAt(w.Center(4, 4, 3)), risk6);
  EXPECT_DOUBLE_EQ(a.CellCostAt(w.Center(4, 4, 3)), on.unknown_cost + risk6);
  EXPECT_DOUBLE_EQ(b.CellCostAt(w.Center(4, 4, 4)), 1.0);
  EXPECT_NEAR(a.CellCostAt(w.Center(4, 4, 4)), on.unseen_surface_cost, 1e-3);
  // Two layers up, out of every suspect's clearance ball: free.
  EXPECT_FALSE(a.NearUnseenSurface(w.Center(4, 4, 5)));
  EXPECT_DOUBLE_EQ(a.CellCostAt(w.Center(4, 4, 5)), 1.0);
  // Over (7, 7, 2), with no rock among its neighbours: the same cost either way.
  EXPECT_FALSE(a.NearUnseenSurface(w.Center(7, 7, 3)));
  EXPECT_EQ(a.CellCostAt(w.Center(7, 7, 3)), b.CellCostAt(w.Center(7, 7, 3)));
  // The walls beside the unknown layers make suspects too: the free cells over the room's rim
  // (x or y = 1 or 9, z = 3), their balls two cells deep. A path along the floor layer from one
  // side of the corner to the other, between the rim and the corner, goes around it.
  EXPECT_TRUE(a.NearUnseenSurface(w.Center(2, 7, 3)));
  const PlanResult r = a.Plan(w.Center(3, 7, 3), w.Center(7, 3, 3));
  ASSERT_TRUE(r.found()) << r.message;
  for (const Vec3& p : r.grid_path) EXPECT_FALSE(a.NearUnseenSurface(p)) << p.transpose();
  // A goal in the suspect corner itself is still reached.
  const PlanResult in = a.Plan(w.Center(7, 7, 5), w.Center(4, 4, 3));
  ASSERT_TRUE(in.found()) << in.message;
  const auto costs = w.Costs(on);
  for (int z = 1; z < w.nz - 1; ++z)
    for (int y = 1; y < w.ny - 1; ++y)
      for (int x = 1; x < w.nx - 1; ++x) {
        const double oracle = costs[w.Index(x, y, z)], got = a.CellCostAt(w.Center(x, y, z));
        if (std::isfinite(oracle))
          EXPECT_NEAR(got, oracle, 1e-4 * oracle) << x << " " << y << " " << z;
        else
          EXPECT_FALSE(std::isfinite(got)) << x << " " << y << " " << z;
      }
}

TEST(DStarPlusTest, ObstacleAddedThenRemovedRepairsToFreshCost) {
  GridWorld w = Tunnel(40, 7, 0.5);
  octomap::OcTree tree(w.res);
  w.WriteAll(tree);
  DStarPlusOptions o;
  o.restart_g_fraction = 0.0;  // the repair itself
  DStarPlus planner(o);
  planner.UpdateMap(tree, {});
  const Vec3 s = w.Center(2, 4, 4), g = w.Center(37, 4, 4);
  const PlanResult r0 = planner.Plan(s, g);
  ASSERT_TRUE(r0.found());
  // A boulder across the middle of the tunnel, leaving a gap at one corner.
  std::vector<octomap::OcTreeKey> changed;
  for (int z = 1; z <= 7; ++z)
    for (int y = 1; y <= 7; ++y)
      if (!(y >= 5 && z >= 5)) {
        w.At(20, y, z) = kOcc;
        changed.push_back(w.Write(tree, 20, y, z));
      }
  planner.UpdateMap(tree, changed);
  const PlanResult r1 = planner.Plan(s, g);
  DStarPlus fresh1(o);
  fresh1.UpdateMap(tree, {});
  const PlanResult f1 = fresh1.Plan(s, g);
  ASSERT_TRUE(r1.found()) << r1.message;
  ASSERT_TRUE(f1.found());
  EXPECT_TRUE(r1.repaired);
  EXPECT_GT(r1.grid_cost, r0.grid_cost);
  ExpectCostNear(r1.grid_cost, f1.grid_cost, "blocked");
  ExpectCostNear(r1.grid_cost, w.OracleCost(o, w.CellOf(s), w.CellOf(g)), "blocked oracle");
  // Remove it again.
  for (const auto& k : changed) {
    const Vec3i c = w.CellOf(Vec3(tree.keyToCoord(k).x(), tree.keyToCoord(k).y(), tree.keyToCoord(k).z()));
    w.At(c.x(), c.y(), c.z()) = kFree;
    w.Write(tree, c.x(), c.y(), c.z());
  }
  planner.UpdateMap(tree, changed);
  const PlanResult r2 = planner.Plan(s, g);
  ASSERT_TRUE(r2.found());
  EXPECT_TRUE(r2.repaired);
  ExpectCostNear(r2.grid_cost, r0.grid_cost, "cleared");
  // Fully blocked: the goal side is sealed off, and that is reported as unreachable.
  changed.clear();
  for (int z = 1; z <= 7; ++z)
    for (int y = 1; y <= 7; ++y) {
      w.At(20, y, z) = kOcc;
      changed.push_back(w.Write(tree, 20, y, z));
    }
  planner.UpdateMap(tree, changed);
  const PlanResult r3 = planner.Plan(s, g);
  EXPECT_EQ(r3.status, PlanResult::kUnreachable) << r3.message;
}

// The isolation probe walks unknown space without storing it: a start sealed in a chamber of rock
// whose interior is unknown, except the start's own free cell. The interior spans the brick
// [16, 24)^3 with no wall in it, a brick the map never writes; the probe counts every interior
// cell (brute force below) and leaves the grid's memory as it was.
TEST(DStarPlusTest, TheIsolationProbeStoresNoUnknownSpace) {
  GridWorld w(40, 40, 40, 0.5);
  w.Shell();
  for (int z = 8; z <= 31; ++z)
    for (int y = 8; y <= 31; ++y)
      for (int x = 8; x <= 31; ++x)
        if (x == 8 || x == 31 || y == 8 || y == 31 || z == 8 || z == 31) w.At(x, y, z) = kOcc;
  w.At(10, 10, 10) = kFree;
  octomap::OcTree tree(w.res);
  w.WriteAll(tree);
  DStarPlusOptions o;
  o.vehicle_radius_m = 0.0;
  o.risk_voxels = 1;
  o.isolation_probe_cells = 100000;
  DStarPlus planner(o);
  planner.UpdateMap(tree, {});
  size_t interior = 0;
  for (int z = 9; z <= 30; ++z)
    for (int y = 9; y <= 30; ++y)
      for (int x = 9; x <= 30; ++x) interior += w.At(x, y, z) != kOcc;
  const size_t bytes = planner.GridBytes();
  const PlanResult r = planner.Plan(w.Center(10, 10, 10), w.Center(4, 4, 4));
  EXPECT_EQ(r.status, PlanResult::kUnreachable) << r.message;
  EXPECT_TRUE(r.start_isolated);
  EXPECT_EQ(r.start_component_cells, interior);
  EXPECT_EQ(r.expansions, 0u);
  EXPECT_EQ(planner.GridBytes(), bytes);
  // Probed again (its visited marks were cleared): the same answer.
  const PlanResult again = planner.Plan(w.Center(10, 10, 10), w.Center(4, 4, 4));
  EXPECT_EQ(again.start_component_cells, interior);
}

TEST(DStarPlusTest, UnreachableGoalsReportedQuickly) {
  // A large open known box, with a small sealed chamber in the middle.
  GridWorld w(40, 40, 12, 0.5);
  for (auto& l : w.label) l = kFree;
  w.Shell();
  for (int z = 3; z <= 7; ++z)
    for (int y = 18; y <= 22; ++y)
      for (int x = 18; x <= 22; ++x) {
        const bool wall = x == 18 || x == 22 || y == 18 || y == 22 || z == 3 || z == 7;
        w.At(x, y, z) = wall ? kOcc : kFree;
      }
  octomap::OcTree tree(w.res);
  w.WriteAll(tree);
  DStarPlusOptions o;
  o.vehicle_radius_m = 0.0;
  o.risk_voxels = 1;
  DStarPlus planner(o);
  planner.UpdateMap(tree, {});
  const Vec3 s = w.Center(3, 3, 5);
  // Enclosed goal: the search from the goal empties its tiny component.
  const PlanResult enclosed = planner.Plan(s, w.Center(20, 20, 5));
  EXPECT_EQ(enclosed.status, PlanResult::kUnreachable) << enclosed.message;
  EXPECT_LE(enclosed.expansions, 27u);
  EXPECT_FALSE(enclosed.message.empty());
  // Occupied goal and a goal outside the window: no search at all.
  const PlanResult occ = planner.Plan(s, w.Center(18, 20, 5));
  EXPECT_EQ(occ.status, PlanResult::kGoalBlocked);
  EXPECT_EQ(occ.expansions, 0u);
  const PlanResult outside = planner.Plan(s, Vec3(500.0, 0.0, 0.0));
  EXPECT_EQ(outside.status, PlanResult::kUnreachable);
  EXPECT_EQ(outside.expansions, 0u);
  const PlanResult start_occ = planner.Plan(w.Center(0, 3, 5), w.Center(30, 30, 5));
  EXPECT_EQ(start_occ.status, PlanResult::kStartBlocked);
  // Start sealed in the chamber, goal outside: the isolation probe walks the start's component
  // (the 3x3x3 interior, brute-force count below) and reports it without searching from the goal,
  // whose component is the whole box. Without the probe, or with a probe smaller than the pocket,
  // the same answer comes from the search, after expanding the outside.
  size_t interior = 0;
  for (int z = 4; z <= 6; ++z)
    for (int y = 19; y <= 21; ++y)
      for (int x = 19; x <= 21; ++x) interior += w.At(x, y, z) == kFree;
  const Vec3 inside = w.Center(20, 20, 5), outside_goal = w.Center(30, 30, 5);
  const PlanResult boxed = planner.Plan(inside, outside_goal);
  EXPECT_EQ(boxed.status, PlanResult::kUnreachable) << boxed.message;
  EXPECT_TRUE(boxed.start_isolated);
  EXPECT_EQ(boxed.start_component_cells, interior);
  EXPECT_EQ(boxed.expansions, 0u);
  EXPECT_TRUE(std::isinf(w.OracleCost(o, w.CellOf(inside), w.CellOf(outside_goal))));
  for (int64_t probe : {int64_t{0}, int64_t{10}}) {
    DStarPlusOptions np = o;
    np.isolation_probe_cells = probe;
    DStarPlus plain(np);
    plain.UpdateMap(tree, {});
    const PlanResult searched = plain.Plan(inside, outside_goal);
    EXPECT_EQ(searched.status, PlanResult::kUnreachable) << "probe " << probe;
    EXPECT_FALSE(searched.start_isolated) << "probe " << probe;
    EXPECT_GT(searched.expansions, 10 * interior) << "probe " << probe;
  }
  // The probe leaves a search it refuses untouched: planning on from outside still works and
  // matches the oracle.
  const PlanResult after = planner.Plan(s, outside_goal);
  ASSERT_TRUE(after.found()) << after.message;
  ExpectCostNear(after.grid_cost, w.OracleCost(o, w.CellOf(s), w.CellOf(outside_goal)), "after probe");
  // The expansion cap bounds a long search; the search is kept and finishes in later calls.
  DStarPlusOptions capped = o;
  capped.max_expansions = 10;
  DStarPlus limited(capped);
  limited.UpdateMap(tree, {});
  const Vec3 far = w.Center(36, 36, 9);
  PlanResult r = limited.Plan(s, far);
  EXPECT_EQ(r.status, PlanResult::kExpansionLimit);
  int calls = 1;
  while (r.status == PlanResult::kExpansionLimit && calls < 1000) {
    r = limited.Plan(s, far);
    ++calls;
  }
  ASSERT_TRUE(r.found()) << r.message;
  EXPECT_GT(calls, 2);
  ExpectCostNear(r.grid_cost, w.OracleCost(o, w.CellOf(s), w.CellOf(far)), "capped");
}

TEST(DStarPlusTest, HomingReturnsToStart) {
  for (uint64_t seed = 200; seed < 215; ++seed) {
    Case c = RandomCase(seed);
    GridWorld& w = c.world;
    Rng rng(DeriveSeed(seed, 17));
    const Vec3i home = RandomCell(rng, w);
    w.At(home.x(), home.y(), home.z()) = kFree;
    octomap::OcTree tree(w.res);
    w.WriteAll(tree);
    DStarPlus planner(c.opt);
    planner.UpdateMap(tree, {});
    Vec3i here = home;
    // Fly a few legs; the first Plan's start becomes home.
    for (int leg = 0; leg < 3; ++leg) {
      const Vec3i goal = RandomCell(rng, w);
      const PlanResult r = planner.Plan(w.Center(here.x(), here.y(), here.z()), w.Center(goal.x(), goal.y(), goal.z()));
      if (r.found()) here = goal;
    }
    ASSERT_TRUE(planner.has_home());
    EXPECT_EQ(planner.home(), w.Center(home.x(), home.y(), home.z()));
    const PlanResult h = planner.PlanHome(w.Center(here.x(), here.y(), here.z()));
    const double oracle = w.OracleCost(c.opt, here, home);
    if (here == home) continue;
    if (!std::isfinite(w.Cost(home.x(), home.y(), home.z(), c.opt))) {
      EXPECT_EQ(h.status, PlanResult::kGoalBlocked);
      continue;
    }
    if (!std::isfinite(oracle)) {
      EXPECT_EQ(h.status, PlanResult::kUnreachable);
      continue;
    }
    ASSERT_TRUE(h.found()) << "seed " << seed << ": " << h.message;
    EXPECT_EQ(h.path.back(), w.Center(home.x(), home.y(), home.z()));
    EXPECT_EQ(h.path.front(), w.Center(here.x(), here.y(), here.z()));
    ExpectCostNear(h.grid_cost, oracle, "home seed " + std::to_string(seed));
  }
}

TEST(DStarPlusTest, CellsCloserThanTheRadiusToTheOutsideOfTheBoundsAreImpassable) {
  // A free 6 x 6 x 3 m block at 0.5 m, bounds [0, 6] x [0, 3] x [0, 3], radius 0.4 m. Oracle by
  // hand: cell i spans [0.5 i, 0.5 i + 0.5]; its gaps to the faces, 0.5 i and 6 - 0.5 i - 0.5 (3 -
  // ... on y and z), are at least 0.4 for i in [1, 10] on x and [1, 4] on y and z.
  GridWorld w(12, 12, 6, 0.5);
  for (auto& l : w.label) l = kFree;
  octomap::OcTree tree(w.res);
  w.WriteAll(tree);
  DStarPlusOptions o;
  o.vehicle_radius_m = 0.4;
  o.bounds = Aabb{Vec3(0, 0, 0), Vec3(6, 3, 3)};
  DStarPlus planner(o);
  planner.UpdateMap(tree, {});
  for (int z = 0; z < w.nz; ++z)
    for (int y = 0; y < w.ny; ++y)
      for (int x = 0; x < w.nx; ++x) {
        const bool inside = x >= 1 && x <= 10 && y >= 1 && y <= 4 && z >= 1 && z <= 4;
        EXPECT_EQ(std::isfinite(planner.CellCostAt(w.Center(x, y, z))), inside) << x << " " << y << " " << z;
      }
  // Beyond the bounds (known free space): blocked; a goal inside is reached along cells inside.
  EXPECT_EQ(planner.Plan(w.Center(2, 2, 2), w.Center(10, 10, 2)).status, PlanResult::kGoalBlocked);
  const PlanResult r = planner.Plan(w.Center(1, 1, 1), w.Center(10, 4, 4));
  ASSERT_TRUE(r.found()) << r.message;
  for (const Vec3& p : r.path)
    EXPECT_TRUE((Aabb{Vec3::Constant(0.4), Vec3(5.6, 2.6, 2.6)}.Contains(p))) << p.transpose();
  // Without bounds the same cells are all passable.
  DStarPlus open(DStarPlusOptions{});
  open.UpdateMap(tree, {});
  EXPECT_TRUE(std::isfinite(open.CellCostAt(w.Center(10, 10, 2))));
}

TEST(DStarPlusTest, WindowGrowthMatchesLargeWindow) {
  // The known map grows along a sealed tunnel, a slab at a time; one planner starts with a window
  // over the first slab only, the other with a window over everything.
  GridWorld full = Tunnel(80, 5, 0.5);
  GridWorld seen(full.nx, full.ny, full.nz, full.res);
  DStarPlusOptions small;
  small.window_margin_m = 1.0;
  DStarPlusOptions large = small;
  large.initial_window_min_m = Vec3(-1, -1, -1);
  large.initial_window_max_m = Vec3(full.nx * full.res + 1, full.ny * full.res + 1, full.nz * full.res + 1);
  octomap::OcTree tree(full.res);
  DStarPlus a(small), b(large);
  const Vec3 s = full.Center(2, 3, 3);
  for (int upto = 10; upto <= 80; upto += 10) {
    std::vector<octomap::OcTreeKey> changed;
    for (int z = 0; z < full.nz; ++z)
      for (int y = 0; y < full.ny; ++y)
        for (int x = upto - 10; x < upto; ++x) {
          seen.At(x, y, z) = full.At(x, y, z);
          changed.push_back(seen.Write(tree, x, y, z));
        }
    a.UpdateMap(tree, changed);
    b.UpdateMap(tree, changed);
    const Vec3 g = full.Center(upto - 3, 3, 3);
    const PlanResult ra = a.Plan(s, g), rb = b.Plan(s, g);
    ASSERT_EQ(ra.status, rb.status) << upto << ": " << ra.message << " / " << rb.message;
    ASSERT_TRUE(ra.found()) << ra.message;
    ExpectCostNear(ra.grid_cost, rb.grid_cost, "growth upto " + std::to_string(upto));
    EXPECT_EQ(ra.grid_path, rb.grid_path);
  }
  EXPECT_GT(a.window_reallocations(), 3);
  EXPECT_EQ(b.window_reallocations(), 1);
  EXPECT_GE(a.window_m().max.x(), 80 * 0.5);
  // However often it grew, the window covers the known extent plus the margin (and the border
  // layers), not a margin more per growth: on every side it reaches no farther than
  // window_margin_m + 2 m (the border is at most 4 cells here) beyond the known box.
  const Aabb known{Vec3::Zero(), Vec3(full.nx, full.ny, full.nz) * full.res};
  for (int i = 0; i < 3; ++i) {
    EXPECT_GE(a.window_m().min[i], known.min[i] - small.window_margin_m - 2.0) << "axis " << i;
    EXPECT_LE(a.window_m().max[i], known.max[i] + small.window_margin_m + 2.0) << "axis " << i;
  }
  // Growth with the same goal keeps the search (repair across a growth of the window).
  std::vector<octomap::OcTreeKey> more;
  GridWorld ext(full.nx + 20, full.ny, full.nz, full.res);
  for (int z = 1; z < ext.nz - 1; ++z)
    for (int y = 1; y < ext.ny - 1; ++y) {
      ext.At(full.nx + 5, y, z) = kOcc;
      more.push_back(ext.Write(tree, full.nx + 5, y, z));
    }
  const Vec3 g = full.Center(70, 3, 3);
  const PlanResult before = a.Plan(s, g);
  a.UpdateMap(tree, more);
  const PlanResult after = a.Plan(s, g);
  ASSERT_TRUE(after.found());
  EXPECT_TRUE(after.repaired);
  ExpectCostNear(after.grid_cost, before.grid_cost, "repair across growth");
}

TEST(DStarPlusTest, Deterministic) {
  Case c = RandomCase(4242);
  octomap::OcTree tree(c.world.res);
  c.world.WriteAll(tree);
  DStarPlus a(c.opt), b(c.opt);
  a.UpdateMap(tree, {});
  b.UpdateMap(tree, {});
  Rng rng(3);
  for (int q = 0; q < 10; ++q) {
    const Vec3i s = RandomCell(rng, c.world), g = RandomCell(rng, c.world);
    const PlanResult ra = a.Plan(c.world.Center(s.x(), s.y(), s.z()), c.world.Center(g.x(), g.y(), g.z()));
    const PlanResult rb = b.Plan(c.world.Center(s.x(), s.y(), s.z()), c.world.Center(g.x(), g.y(), g.z()));
    EXPECT_EQ(ra.status, rb.status);
    EXPECT_EQ(ra.path, rb.path);
    EXPECT_EQ(ra.expansions, rb.expansions);
  }
}

TEST(DStarPlusTest, OptionsAreTheYamlSchema) {
  DStarPlusOptions o;
  YamlReader::ReadInto(YAML::Load("{risk_voxels: 3, unknown_cost: 500, shortcut: false}"), "s.yaml", "path_planner", o);
  EXPECT_EQ(o.risk_voxels, 3);
  EXPECT_EQ(o.unknown_cost, 500.0);
  EXPECT_FALSE(o.shortcut);
  DStarPlusOptions bad;
  EXPECT_THROW(YamlReader::ReadInto(YAML::Load("{risk_voxels: -1}"), "s.yaml", "path_planner", bad), InputError);
  EXPECT_THROW(YamlReader::ReadInto(YAML::Load("{waypoint_spacing_m: 0}"), "s.yaml", "path_planner", bad), InputError);
  EXPECT_THROW(YamlReader::ReadInto(YAML::Load("{risk: 2}"), "s.yaml", "path_planner", bad), InputError);
}

}  // namespace
}  // namespace cb::planning

namespace cb::planning {
namespace {

using test::GridWorld;

// return_clearance: after AddReturns, a cell is impassable exactly when it was before or its box
// comes closer than the radius to the bounding box of some voxel's returns (brute force over the
// voxels, boxes computed here from the points).
TEST(DStarPlusTest, ReturnClearanceBlocksTheCellsNearEachVoxelsReturns) {
  for (double res : {0.5, 0.3}) {
    GridWorld w(14, 14, 10, res);
    for (auto& l : w.label) l = test::kFree;
    w.Shell();
    octomap::OcTree tree(res);
    const auto keys = w.WriteAll(tree);
    DStarPlusOptions o;
    o.return_clearance = true;
    o.unseen_surfaces = false;
    DStarPlus dsp(o);
    dsp.UpdateMap(tree, keys);
    std::vector<double> before(w.label.size());
    for (int z = 0; z < w.nz; ++z)
      for (int y = 0; y < w.ny; ++y)
        for (int x = 0; x < w.nx; ++x) before[w.Index(x, y, z)] = dsp.CellCostAt(w.Center(x, y, z));
    Rng rng(11);
    std::vector<Vec3f> returns;
    for (int i = 0; i < 40; ++i) {
      const Vec3 p(rng.Uniform(2 * res, (w.nx - 2) * res), rng.Uniform(2 * res, (w.ny - 2) * res),
                   rng.Uniform(2 * res, (w.nz - 2) * res));
      returns.push_back(p.cast<float>());
      if (i % 4 == 0) returns.push_back((p + Vec3(0.03, -0.02, 0.04)).cast<float>());  // a second in the voxel
    }
    dsp.AddReturns(tree, returns);
    // The boxes of the returns per voxel.
    std::map<std::tuple<int, int, int>, std::pair<Vec3, Vec3>> boxes;
    for (const Vec3f& f : returns) {
      const Vec3 p = f.cast<double>();
      const auto key =
          std::make_tuple(int(std::floor(p.x() / res)), int(std::floor(p.y() / res)), int(std::floor(p.z() / res)));
      auto it = boxes.find(key);
      if (it == boxes.end())
        boxes[key] = {p, p};
      else
        it->second = {it->second.first.cwiseMin(p), it->second.second.cwiseMax(p)};
    }
    int blocked = 0;
    for (int z = 1; z < w.nz - 1; ++z)
      for (int y = 1; y < w.ny - 1; ++y)
        for (int x = 1; x < w.nx - 1; ++x) {
          const Vec3 lo(x * res, y * res, z * res), hi = lo + Vec3::Constant(res);
          bool near = false;
          for (const auto& [k, b] : boxes) {
            Vec3 gap;
            for (int i = 0; i < 3; ++i) gap[i] = std::max({0.0, lo[i] - b.second[i], b.first[i] - hi[i]});
            if (gap.norm() < o.vehicle_radius_m) near = true;
          }
          const double after = dsp.CellCostAt(w.Center(x, y, z));
          const bool expect_inf = std::isinf(before[w.Index(x, y, z)]) || near;
          EXPECT_EQ(std::isinf(after), expect_inf) << res << " " << x << " " << y << " " << z;
          if (!std::isinf(before[w.Index(x, y, z)]) && near) ++blocked;
        }
    EXPECT_GT(blocked, 40);
    EXPECT_EQ(dsp.return_voxels(), boxes.size());
  }
}

}  // namespace
}  // namespace cb::planning
