// D*+ planner micro-benchmarks (issue 5): plan time for a path of about 100 m in a paper-scale cave
// at 0.5 m and 0.3 m, repair after a scan-sized change against planning from scratch on the same
// map in the same run, and the memory of the grid.
//
// The cave: worlds/paper_cave.yaml did not exist when this was written, so this builds a synthetic
// tunnel network inside the paper cave's footprint (about 33 x 102 m, 30 m high): a winding main
// tunnel of radius 2 m (about 120 m long) with side branches and two chambers, carved as capsules;
// cells within the tunnel are free, a 1.5-voxel shell around it occupied, the rock beyond unknown
// (as a map built by a LiDAR would be). TODO(lead): switch to the ground-truth voxelisation of
// paper_cave once lib/world/ground_truth.h is committed.
//
// Rows:
//   BM_PlanFromScratch/res_mm    a fresh search (ResetSearch; what a goal change costs)
//   BM_RepairAfterChange/res_mm  UpdateMap(boulder appears or disappears on the path 4 m ahead of
//                                the vehicle) + Plan, repairing the previous search
//   BM_ScratchAfterChange/res_mm the same change, then ResetSearch + Plan
//   BM_RepairFarChange/res_mm    the boulder 6 m before the goal instead (D* Lite's bad case: the search
//                                is rooted at the goal)
//   BM_ScratchFarChange/res_mm   that change, then ResetSearch + Plan
// (DoNotOptimize is given a pointer: this Google Benchmark's "+m,r" constraint on a double lvalue
// corrupted the value.)
// Counters: expansions, path_m, cost, cells, bytes_per_cell, grid_MB, changed (keys per change).
#include <benchmark/benchmark.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "planning/dstar_plus.h"

namespace {

using cb::Vec3;
using cb::planning::DStarPlus;
using cb::planning::DStarPlusOptions;
using cb::planning::PlanResult;

struct Capsule {
  Vec3 a, b;
  double radius_m;
};

double DistanceToSegment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / std::max(1e-12, ab.squaredNorm()), 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

struct Cave {
  std::unique_ptr<octomap::OcTree> tree;
  std::vector<Vec3> main_line;  // the main tunnel's centre line
  Vec3 start, goal;
  double res;
};

Cave BuildCave(double res) {
  Cave cave;
  cave.res = res;
  cave.tree = std::make_unique<octomap::OcTree>(res);
  // Main tunnel: winding through the 33 x 102 m footprint, z between 5 and 20 m.
  cave.main_line = {{4, 4, 8},   {12, 14, 10}, {26, 22, 12}, {28, 36, 15}, {16, 46, 13}, {8, 58, 11},
                    {14, 70, 14}, {26, 78, 17}, {28, 92, 16}, {18, 98, 12}};
  std::vector<Capsule> caps;
  for (size_t i = 1; i < cave.main_line.size(); ++i) caps.push_back({cave.main_line[i - 1], cave.main_line[i], 2.0});
  // Branches and dead ends.
  caps.push_back({{26, 22, 12}, {31, 8, 6}, 1.8});
  caps.push_back({{16, 46, 13}, {4, 40, 20}, 1.6});
  caps.push_back({{8, 58, 11}, {2, 76, 8}, 1.5});
  caps.push_back({{14, 70, 14}, {20, 60, 24}, 2.2});
  caps.push_back({{28, 92, 16}, {31, 100, 26}, 1.8});
  // Chambers (large voids).
  caps.push_back({{26, 22, 12}, {26.1, 22, 12}, 5.0});
  caps.push_back({{14, 70, 14}, {14.1, 70, 14}, 6.0});
  const double wall = 1.5 * res;
  std::map<std::tuple<int, int, int>, bool> cells;  // key -> occupied; built once, not benchmarked
  for (const Capsule& c : caps) {
    const Vec3 lo = c.a.cwiseMin(c.b) - Vec3::Constant(c.radius_m + wall + res);
    const Vec3 hi = c.a.cwiseMax(c.b) + Vec3::Constant(c.radius_m + wall + res);
    for (double z = std::floor(lo.z() / res) * res + res / 2; z < hi.z(); z += res)
      for (double y = std::floor(lo.y() / res) * res + res / 2; y < hi.y(); y += res)
        for (double x = std::floor(lo.x() / res) * res + res / 2; x < hi.x(); x += res) {
          const Vec3 p(x, y, z);
          const double d = DistanceToSegment(p, c.a, c.b);
          if (d >= c.radius_m + wall) continue;
          const octomap::OcTreeKey k = cave.tree->coordToKey(octomap::point3d(float(x), float(y), float(z)));
          const auto key = std::make_tuple(int(k[0]), int(k[1]), int(k[2]));
          const bool free = d < c.radius_m;
          auto it = cells.find(key);
          if (it == cells.end()) cells[key] = !free;
          else if (free) it->second = false;  // free wins over another capsule's wall
        }
  }
  for (const auto& [key, occ] : cells) {
    const octomap::OcTreeKey k(std::get<0>(key), std::get<1>(key), std::get<2>(key));
    cave.tree->setNodeValue(k, occ ? 2.0f : -2.0f, true);
  }
  cave.tree->updateInnerOccupancy();
  cave.tree->prune();
  cave.start = cave.main_line.front();
  cave.goal = cave.main_line[7];  // about 100 m of tunnel from the start
  return cave;
}

const Cave& GetCave(int res_mm) {
  static std::map<int, Cave> caves;
  auto it = caves.find(res_mm);
  if (it == caves.end()) it = caves.emplace(res_mm, BuildCave(res_mm / 1000.0)).first;
  return it->second;
}

DStarPlusOptions BenchOptions() {
  DStarPlusOptions o;  // defaults: risk 2, unknown 10000, radius 0.4 m
  return o;
}

void ReportGrid(benchmark::State& state, const DStarPlus& p, const PlanResult& r) {
  state.counters["expansions"] = double(r.expansions);
  double len = 0;
  for (size_t i = 1; i < r.path.size(); ++i) len += (r.path[i] - r.path[i - 1]).norm();
  state.counters["path_m"] = len;
  state.counters["path_cost"] = benchmark::Counter(r.cost);
  state.counters["cells"] = double(p.num_cells());
  state.counters["bytes_per_cell"] = double(DStarPlus::BytesPerCell());
  state.counters["grid_MB"] = double(p.GridBytes()) / 1e6;
}

void BM_PlanFromScratch(benchmark::State& state) {
  const Cave& cave = GetCave(int(state.range(0)));
  DStarPlus planner(BenchOptions());
  planner.UpdateMap(*cave.tree, {});
  PlanResult r;
  for (auto _ : state) {
    planner.ResetSearch();
    r = planner.Plan(cave.start, cave.goal);
    benchmark::DoNotOptimize(r.path.data());
  }
  if (!r.found()) state.SkipWithError(r.message.c_str());
  ReportGrid(state, planner, r);
}

/// A boulder (sphere of radius 0.8 m, leaving a way round it in the 2 m tunnel) on the current path, `ahead_m` metres along it from the start
/// (or from the goal when ahead_m < 0): the keys it covers.
std::vector<octomap::OcTreeKey> BoulderKeys(const Cave& cave, const PlanResult& r, double ahead_m) {
  std::vector<Vec3> pts = r.grid_path;
  if (ahead_m < 0) std::reverse(pts.begin(), pts.end());
  const double want = std::abs(ahead_m);
  double acc = 0;
  Vec3 c = pts.back();
  for (size_t i = 1; i < pts.size(); ++i) {
    acc += (pts[i] - pts[i - 1]).norm();
    if (acc >= want) {
      c = pts[i];
      break;
    }
  }
  std::vector<octomap::OcTreeKey> keys;
  const double rad = 0.8, res = cave.res;
  for (double z = -rad; z <= rad; z += res)
    for (double y = -rad; y <= rad; y += res)
      for (double x = -rad; x <= rad; x += res)
        if (x * x + y * y + z * z <= rad * rad)
          keys.push_back(cave.tree->coordToKey(
              octomap::point3d(float(c.x() + x), float(c.y() + y), float(c.z() + z))));
  std::sort(keys.begin(), keys.end(), [](const octomap::OcTreeKey& a, const octomap::OcTreeKey& b) {
    return std::tie(a[0], a[1], a[2]) < std::tie(b[0], b[1], b[2]);
  });
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  return keys;
}

void ChangeLoop(benchmark::State& state, double ahead_m, bool scratch) {
  const Cave& base = GetCave(int(state.range(0)));
  // Own copy of the tree: the boulder is toggled in it.
  Cave cave;
  cave.tree = std::make_unique<octomap::OcTree>(*base.tree);
  cave.start = base.start;
  cave.goal = base.goal;
  cave.res = base.res;
  DStarPlus planner(BenchOptions());
  planner.UpdateMap(*cave.tree, {});
  PlanResult r = planner.Plan(cave.start, cave.goal);
  if (!r.found()) {
    state.SkipWithError(r.message.c_str());
    return;
  }
  const std::vector<octomap::OcTreeKey> keys = BoulderKeys(cave, r, ahead_m);
  std::vector<float> saved(keys.size());
  std::vector<bool> existed(keys.size());
  for (size_t i = 0; i < keys.size(); ++i) {
    const octomap::OcTreeNode* n = cave.tree->search(keys[i]);
    existed[i] = n != nullptr;
    saved[i] = n ? n->getLogOdds() : 0.0f;
  }
  bool present = false;
  size_t total_exp = 0, n_iter = 0;
  for (auto _ : state) {
    state.PauseTiming();  // the map update is the mapping module's cost, not the planner's
    present = !present;
    for (size_t i = 0; i < keys.size(); ++i) {
      if (present) cave.tree->setNodeValue(keys[i], 2.0f);
      else if (existed[i]) cave.tree->setNodeValue(keys[i], saved[i]);
      else cave.tree->deleteNode(keys[i]);
    }
    state.ResumeTiming();
    planner.UpdateMap(*cave.tree, keys);
    if (scratch) planner.ResetSearch();
    r = planner.Plan(cave.start, cave.goal);
    benchmark::DoNotOptimize(r.path.data());
    total_exp += r.expansions;
    ++n_iter;
  }
  if (!r.found()) state.SkipWithError(r.message.c_str());
  ReportGrid(state, planner, r);
  state.counters["expansions"] = double(total_exp) / double(std::max<size_t>(1, n_iter));
  state.counters["changed"] = double(keys.size());
}

void BM_RepairAfterChange(benchmark::State& state) { ChangeLoop(state, 4.0, false); }
void BM_ScratchAfterChange(benchmark::State& state) { ChangeLoop(state, 4.0, true); }
void BM_RepairFarChange(benchmark::State& state) { ChangeLoop(state, -6.0, false); }
void BM_ScratchFarChange(benchmark::State& state) { ChangeLoop(state, -6.0, true); }

BENCHMARK(BM_PlanFromScratch)->Arg(500)->Arg(300)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RepairAfterChange)->Arg(500)->Arg(300)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ScratchAfterChange)->Arg(500)->Arg(300)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RepairFarChange)->Arg(500)->Arg(300)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ScratchFarChange)->Arg(500)->Arg(300)->Unit(benchmark::kMillisecond);

}  // namespace
