// D*+ planner micro-benchmarks: plan time for a path of about 100 m in a paper-scale cave
// at 0.5 m and 0.3 m, repair after a scan-sized change against planning from scratch on the same
// map in the same run, and the memory of the grid.
//
// Two caves. The rows BM_CaveScan*, BM_CavePlan100m* and BM_CaveGoalChange* (below) use the real
// paper cave (worlds/paper_cave.yaml). The first rows use a synthetic tunnel network (a fixed
// geometry, independent of the generator) inside the paper cave's footprint (about 33 x 102 m, 30 m high): a
// winding main tunnel of radius 2 m (about 120 m long) with side branches and two chambers, carved
// as capsules; cells within the tunnel are free, a 1.5-voxel shell around it occupied, the rock
// beyond unknown (as a map built by a LiDAR would be).
//
// Synthetic-cave rows:
//   BM_PlanFromScratch/res_mm    a fresh search (ResetSearch; what a goal change costs)
//   BM_RepairAfterChange/res_mm  UpdateMap(boulder appears or disappears on the path 4 m ahead of
//                                the vehicle) + Plan, repairing the previous search
//   BM_ScratchAfterChange/res_mm the same change, then ResetSearch + Plan
//   BM_RepairFarChange/res_mm    the boulder 6 m before the goal instead (D* Lite's bad case: the search
//                                is rooted at the goal)
//   BM_ScratchFarChange/res_mm   that change, then ResetSearch + Plan
//   BM_RepairAfterChange and BM_RepairFarChange use the default options (restart_g_fraction 0:
//   always repair); BM_RepairAfterChangePolicy and BM_RepairFarChangePolicy are the same changes
//   with the repair policy at its former default, 0.25 (a change at a cell whose g is below
//   0.25 g(start) restarts). Counter policy_restarts: share of plans the policy restarted.
//   BM_CaveScanRepair / BM_CaveScanScratch: the real paper cave with real scan change sets, below.
// (DoNotOptimize is given a pointer: this Google Benchmark's "+m,r" constraint on a double lvalue
// corrupted the value.)
// Counters: expansions, path_m, cost, cells, bytes_per_cell, grid_MB, changed (keys per change).
#include <benchmark/benchmark.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <queue>
#include <string>
#include <vector>

#include "mapping/occupancy_map.h"
#include "planning/dstar_plus.h"
#include "sensor/sensor.h"
#include "world/embree_scene.h"
#include "world/ground_truth.h"
#include "world/world.h"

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
  cave.main_line = {{4, 4, 8},   {12, 14, 10}, {26, 22, 12}, {28, 36, 15}, {16, 46, 13},
                    {8, 58, 11}, {14, 70, 14}, {26, 78, 17}, {28, 92, 16}, {18, 98, 12}};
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
          if (it == cells.end())
            cells[key] = !free;
          else if (free)
            it->second = false;  // free wins over another capsule's wall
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

/// A boulder on the current path, `ahead_m` metres along it from the start (or from the goal when
/// ahead_m < 0): the keys it covers. A sphere of radius 0.5 m at 0.3 m; a single voxel at 0.5 m,
/// since with the box-to-box clearance a 0.5 m sphere (7 voxels, 1.5 m across) seals the 2 m
/// tunnel at 0.5 m (the rows reported the start isolated), and the row is meant to leave a way round.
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
  const double rad = 0.5, res = cave.res;
  if (res >= 0.4) return {cave.tree->coordToKey(octomap::point3d(float(c.x()), float(c.y()), float(c.z())))};
  for (double z = -rad; z <= rad; z += res)
    for (double y = -rad; y <= rad; y += res)
      for (double x = -rad; x <= rad; x += res)
        if (x * x + y * y + z * z <= rad * rad)
          keys.push_back(cave.tree->coordToKey(octomap::point3d(float(c.x() + x), float(c.y() + y), float(c.z() + z))));
  std::sort(keys.begin(), keys.end(), [](const octomap::OcTreeKey& a, const octomap::OcTreeKey& b) {
    return std::tie(a[0], a[1], a[2]) < std::tie(b[0], b[1], b[2]);
  });
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  return keys;
}

void ChangeLoop(benchmark::State& state, double ahead_m, bool scratch,
                double restart_g_fraction = DStarPlusOptions().restart_g_fraction) {
  const Cave& base = GetCave(int(state.range(0)));
  // Own copy of the tree: the boulder is toggled in it.
  Cave cave;
  cave.tree = std::make_unique<octomap::OcTree>(*base.tree);
  cave.start = base.start;
  cave.goal = base.goal;
  cave.res = base.res;
  DStarPlusOptions o = BenchOptions();
  o.restart_g_fraction = restart_g_fraction;
  DStarPlus planner(o);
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
  size_t total_exp = 0, n_iter = 0, policy_restarts = 0;
  for (auto _ : state) {
    state.PauseTiming();  // the map update is the mapping module's cost, not the planner's
    present = !present;
    for (size_t i = 0; i < keys.size(); ++i) {
      if (present)
        cave.tree->setNodeValue(keys[i], 2.0f);
      else if (existed[i])
        cave.tree->setNodeValue(keys[i], saved[i]);
      else
        cave.tree->deleteNode(keys[i]);
    }
    state.ResumeTiming();
    planner.UpdateMap(*cave.tree, keys);
    if (scratch) planner.ResetSearch();
    r = planner.Plan(cave.start, cave.goal);
    benchmark::DoNotOptimize(r.path.data());
    total_exp += r.expansions;
    policy_restarts += r.policy_restart;
    ++n_iter;
  }
  if (!r.found()) state.SkipWithError(r.message.c_str());
  ReportGrid(state, planner, r);
  state.counters["expansions"] = double(total_exp) / double(std::max<size_t>(1, n_iter));
  state.counters["changed"] = double(keys.size());
  state.counters["policy_restarts"] = double(policy_restarts) / double(std::max<size_t>(1, n_iter));
}

void BM_RepairAfterChange(benchmark::State& state) { ChangeLoop(state, 4.0, false); }
void BM_ScratchAfterChange(benchmark::State& state) { ChangeLoop(state, 4.0, true); }
void BM_RepairFarChange(benchmark::State& state) { ChangeLoop(state, -6.0, false); }
void BM_RepairFarChangePolicy(benchmark::State& state) { ChangeLoop(state, -6.0, false, 0.25); }
void BM_RepairAfterChangePolicy(benchmark::State& state) { ChangeLoop(state, 4.0, false, 0.25); }
void BM_ScratchFarChange(benchmark::State& state) { ChangeLoop(state, -6.0, true); }

BENCHMARK(BM_PlanFromScratch)->Arg(500)->Arg(300)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RepairAfterChange)->Arg(500)->Arg(300)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ScratchAfterChange)->Arg(500)->Arg(300)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RepairFarChange)->Arg(500)->Arg(300)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ScratchFarChange)->Arg(500)->Arg(300)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RepairFarChangePolicy)->Arg(500)->Arg(300)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RepairAfterChangePolicy)->Arg(500)->Arg(300)->Unit(benchmark::kMillisecond);

// ------------------------------------------------------------------------------------------------
// The real paper-scale cave (worlds/paper_cave.yaml) with real scan change sets.
//
// Set-up (not timed): the world's ground truth at the map resolution; a route from the world's
// start through the reachable free space, kept at least 1 m from the rock (a breadth-first search
// over the eroded free voxels), up to 100 m long (at 0.5 m the eroded space connected to the start
// gives a 61 m route: the counter route_m says what was flown); a VLP-16 (30 m, the demo's sensor) flies it out
// at 1.5 m/s and 10 Hz (a scan every 0.15 m) into an OccupancyMap (insert range 10 m), then flies
// back home along it with 0.03 m range noise, and every return scan's change set (newly known and
// free<->occupied keys, with the state after the scan) is recorded.
// Rows (one iteration = one return scan, in order; the same scans in both rows):
//   BM_CaveScanRepair/res_mm   UpdateMap(that scan's keys) + PlanHome (repairs the search)
//   BM_CaveScanScratch/res_mm  UpdateMap(the same keys) + ResetSearch + PlanHome
//   BM_CaveScanRepairPolicy/res_mm  as BM_CaveScanRepair with the repair policy at its former
//                              default (restart_g_fraction 0.25), which restarted most of these
//                              scans (see DStarPlusOptions::restart_g_fraction)
// Counters: expansions (mean), changed (mean keys per scan), path_m (last), cells, grid_MB, failed
// (plans that found no path), restarts (plans that did not repair), policy_restarts (of those, the
// ones the repair policy chose), reallocations (window growths during the scans).
struct ScanStep {
  Vec3 position;
  std::vector<std::pair<octomap::OcTreeKey, cb::mapping::VoxelState>> changes;
};

struct CaveRecording {
  double res = 0;
  std::vector<std::pair<octomap::OcTreeKey, cb::mapping::VoxelState>> outbound;  // map after the outbound flight
  std::vector<ScanStep> back;
  Vec3 home = Vec3::Zero();
  double route_m = 0;
  cb::Aabb box;
};

// The index of the voxel of `mask` nearest (in voxels) to p's voxel; `fallback` when none is set.
size_t NearestMarkedVoxel(const cb::world::GroundTruth& truth, const std::vector<uint8_t>& mask, const Vec3& p,
                          size_t fallback) {
  Eigen::Vector3i s;
  truth.VoxelOf(p, &s);
  size_t best_u = fallback;
  double best = 1e300;
  for (int k = 0; k < truth.dims.z(); ++k)
    for (int j = 0; j < truth.dims.y(); ++j)
      for (int i = 0; i < truth.dims.x(); ++i)
        if (mask[truth.Index(i, j, k)]) {
          const double d = (Eigen::Vector3i(i, j, k) - s).cast<double>().squaredNorm();
          if (d < best) best = d, best_u = truth.Index(i, j, k);
        }
  return best_u;
}

CaveRecording RecordCave(double res) {
  namespace w = cb::world;
  CaveRecording rec;
  rec.res = res;
  const w::World world = w::LoadWorld(std::string(CAVEBENCH_SOURCE_DIR) + "/worlds/paper_cave.yaml");
  const w::EmbreeScene scene(world.mesh);
  const w::GroundTruth truth = w::ComputeGroundTruth(world, scene, res);
  const Eigen::Vector3i dims = truth.dims;
  auto inside = [&](int i, int j, int k) {
    return i >= 0 && j >= 0 && k >= 0 && i < dims.x() && j < dims.y() && k < dims.z();
  };
  const int er = int(std::ceil(1.0 / res));
  std::vector<uint8_t> open(truth.cells.num_voxels(), 0);
  for (int k = 0; k < dims.z(); ++k)
    for (int j = 0; j < dims.y(); ++j)
      for (int i = 0; i < dims.x(); ++i) {
        if (truth.Get(i, j, k) != w::GroundTruth::kReachable) continue;
        bool ok = true;
        for (int dk = -er; dk <= er && ok; ++dk)
          for (int dj = -er; dj <= er && ok; ++dj)
            for (int di = -er; di <= er && ok; ++di)
              ok = inside(i + di, j + dj, k + dk) && truth.Get(i + di, j + dj, k + dk) != w::GroundTruth::kSolid;
        open[truth.Index(i, j, k)] = ok;
      }
  // Nearest open voxel to the start, then a BFS over open voxels (26-connected) from it.
  Eigen::Vector3i s;
  truth.VoxelOf(world.start.position(), &s);
  const size_t src = NearestMarkedVoxel(truth, open, world.start.position(), truth.Index(s.x(), s.y(), s.z()));
  std::vector<int64_t> parent(truth.cells.num_voxels(), -1);
  std::vector<double> dist(truth.cells.num_voxels(), -1);
  std::vector<size_t> queue{src};
  dist[src] = 0;
  parent[src] = int64_t(src);
  size_t target = src;
  const double want_m = 100.0;
  for (size_t q = 0; q < queue.size(); ++q) {
    const size_t u = queue[q];
    const int i = int(u % dims.x()), j = int(u / dims.x() % dims.y()), k = int(u / (size_t(dims.x()) * dims.y()));
    if (dist[u] * res >= want_m) {
      target = u;
      break;
    }
    for (int dk = -1; dk <= 1; ++dk)
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          if (!inside(i + di, j + dj, k + dk)) continue;
          const size_t v = truth.Index(i + di, j + dj, k + dk);
          if (!open[v] || dist[v] >= 0) continue;
          dist[v] = dist[u] + 1;  // hops; a hop is 1 to sqrt(3) voxels
          parent[v] = int64_t(u);
          queue.push_back(v);
        }
    target = u;
  }
  std::vector<Vec3> route;
  for (size_t u = target;; u = size_t(parent[u])) {
    const int i = int(u % dims.x()), j = int(u / dims.x() % dims.y()), k = int(u / (size_t(dims.x()) * dims.y()));
    route.push_back(truth.Centre(i, j, k));
    if (u == src) break;
  }
  std::reverse(route.begin(), route.end());
  // Poses every 0.15 m along the route.
  std::vector<Vec3> poses{route.front()};
  for (size_t i = 1; i < route.size(); ++i) {
    const Vec3 a = route[i - 1], b = route[i];
    const int n = std::max(1, int(std::round((b - a).norm() / 0.15)));
    for (int t = 1; t <= n; ++t) poses.push_back(a + (b - a) * (double(t) / n));
    rec.route_m += (b - a).norm();
  }
  rec.home = poses.front();
  rec.box.min = rec.box.max = poses.front();
  for (const Vec3& p : poses) {
    rec.box.min = rec.box.min.cwiseMin(p);
    rec.box.max = rec.box.max.cwiseMax(p);
  }
  rec.box.min -= Vec3::Constant(12.0);
  rec.box.max += Vec3::Constant(12.0);
  cb::mapping::MapOptions mo;
  mo.resolution_m = res;
  mo.insert_range_m = 10.0;
  cb::mapping::OccupancyMap map(mo);
  cb::sensor::SensorOptions so;
  so.model = "vlp16";
  so.max_range_m = 30.0;
  auto clean = cb::sensor::MakeSensor(so, scene, 1);
  so.noise_std_m = 0.03;
  auto noisy = cb::sensor::MakeSensor(so, scene, 2);
  auto scan_at = [&](const cb::sensor::Sensor& sensor, const Vec3& p, const Vec3& dir, uint64_t index) {
    cb::Iso3 T = cb::Iso3::Identity();
    T.linear() = Eigen::AngleAxisd(std::atan2(dir.y(), dir.x()), Vec3::UnitZ()).toRotationMatrix();
    T.translation() = p;
    return map.Integrate(sensor.Scan(T, 0.1 * double(index), index));
  };
  uint64_t index = 0;
  for (size_t i = 0; i < poses.size(); ++i)
    scan_at(*clean, poses[i], poses[std::min(i + 1, poses.size() - 1)] - poses[i == 0 ? 0 : i - 1], index++);
  for (auto it = map.tree().begin_leafs(), end = map.tree().end_leafs(); it != end; ++it) {
    // Leaves may be pruned (inner) nodes: expand them to finest keys.
    const int size = 1 << (map.tree().getTreeDepth() - it.getDepth());
    const octomap::OcTreeKey k0 = it.getKey();
    const auto st =
        map.tree().isNodeOccupied(*it) ? cb::mapping::VoxelState::kOccupied : cb::mapping::VoxelState::kFree;
    const int lo = size == 1 ? 0 : -size / 2, hi = size == 1 ? 0 : size / 2 - 1;
    for (int dz = lo; dz <= hi; ++dz)
      for (int dy = lo; dy <= hi; ++dy)
        for (int dx = lo; dx <= hi; ++dx)
          rec.outbound.push_back({octomap::OcTreeKey(k0[0] + dx, k0[1] + dy, k0[2] + dz), st});
  }
  for (size_t i = poses.size(); i-- > 0;) {
    const Vec3 dir = poses[i == 0 ? 0 : i - 1] - poses[std::min(i + 1, poses.size() - 1)];
    const cb::mapping::ChangeSet& ch = scan_at(*noisy, poses[i], dir, index++);
    ScanStep step;
    step.position = poses[i];
    for (const auto& k : ch.newly_known) step.changes.push_back({k, map.State(k)});
    for (const auto& k : ch.state_changed) step.changes.push_back({k, map.State(k)});
    rec.back.push_back(std::move(step));
  }
  return rec;
}

const CaveRecording& GetRecording(int res_mm) {
  static std::map<int, CaveRecording> recs;
  auto it = recs.find(res_mm);
  if (it == recs.end()) it = recs.emplace(res_mm, RecordCave(res_mm / 1000.0)).first;
  return it->second;
}

void SetVoxel(octomap::OcTree& tree, const octomap::OcTreeKey& k, cb::mapping::VoxelState s) {
  if (s == cb::mapping::VoxelState::kUnknown)
    tree.deleteNode(k);
  else
    tree.setNodeValue(k, s == cb::mapping::VoxelState::kOccupied ? 2.0f : -2.0f, true);
}

constexpr int kReturnScans = 120;  // the first 120 return scans: 18 m of the route flown back

void CaveScanLoop(benchmark::State& state, bool scratch,
                  double restart_g_fraction = DStarPlusOptions().restart_g_fraction) {
  const CaveRecording& rec = GetRecording(int(state.range(0)));
  octomap::OcTree tree(rec.res);
  for (const auto& [k, s] : rec.outbound) SetVoxel(tree, k, s);
  DStarPlusOptions o = BenchOptions();
  o.initial_window_min_m = rec.box.min;
  o.initial_window_max_m = rec.box.max;
  o.restart_g_fraction = restart_g_fraction;
  DStarPlus planner(o);
  planner.UpdateMap(tree, {});
  planner.SetHome(rec.home);
  PlanResult r = planner.PlanHome(rec.back.front().position);
  size_t k = 0, total_exp = 0, total_changed = 0, failed = 0, restarts = 0, policy_restarts = 0;
  const int reallocations = planner.window_reallocations();
  std::vector<octomap::OcTreeKey> keys;
  for (auto _ : state) {
    state.PauseTiming();
    const ScanStep& step = rec.back[std::min(k++, rec.back.size() - 1)];
    keys.clear();
    for (const auto& [key, s] : step.changes) {
      SetVoxel(tree, key, s);
      keys.push_back(key);
    }
    state.ResumeTiming();
    planner.UpdateMap(tree, keys);
    if (scratch) planner.ResetSearch();
    r = planner.PlanHome(step.position);
    benchmark::DoNotOptimize(r.path.data());
    total_exp += r.expansions;
    total_changed += keys.size();
    failed += !r.found();
    restarts += !r.repaired;
    policy_restarts += r.policy_restart;
  }
  ReportGrid(state, planner, r);
  state.counters["expansions"] = double(total_exp) / double(std::max<size_t>(1, k));
  state.counters["changed"] = double(total_changed) / double(std::max<size_t>(1, k));
  state.counters["failed"] = double(failed);
  state.counters["route_m"] = rec.route_m;
  state.counters["restarts"] = double(restarts);
  state.counters["policy_restarts"] = double(policy_restarts);
  state.counters["reallocations"] = double(planner.window_reallocations() - reallocations);
}

void BM_CaveScanRepair(benchmark::State& state) { CaveScanLoop(state, false); }
void BM_CaveScanScratch(benchmark::State& state) { CaveScanLoop(state, true); }
void BM_CaveScanRepairPolicy(benchmark::State& state) { CaveScanLoop(state, false, 0.25); }

BENCHMARK(BM_CaveScanRepair)->Arg(500)->Arg(300)->Iterations(kReturnScans)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CaveScanScratch)->Arg(500)->Arg(300)->Iterations(kReturnScans)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CaveScanRepairPolicy)->Arg(500)->Arg(300)->Iterations(kReturnScans)->Unit(benchmark::kMillisecond);

}  // namespace

// ------------------------------------------------------------------------------------------------
// Paths of about 100 m and goal changes in the mapped paper cave (worlds/paper_cave.yaml).
//
// Set-up (not timed): the world's ground truth at the map resolution written into an octree as a
// completely mapped cave: every voxel reachable from the start free, every solid voxel
// 26-adjacent to one occupied (the rock's surface), the rock behind it unknown. Routes: a Dijkstra
// (unit cost, octile metres) from the voxel nearest the world's start through the voxels whose
// whole (2e+1)^3 cube is reachable free, e = ceil(vehicle radius / res) (so every such voxel is
// passable for the planner); goal at distance d = the voxel of that wavefront (|dist - d| < res)
// farthest from the start in a straight line. The goal-change goals are those at d = 20, 40, 60,
// 80, 100 m (each in turn), the 100 m one is the plan row's goal.
// Rows:
//   BM_CavePlan100m/res_mm         ResetSearch + Plan start -> the 100 m goal (from scratch)
//   BM_CavePlan100mFill/res_mm     the same with lazy_reset = false
//   BM_CaveGoalChangeLazy/res_mm   Plan start -> next goal of the five (every call a restart for
//                                  a new goal), lazy reset of g/rhs (the default)
//   BM_CaveGoalChangeFill/res_mm   the same with lazy_reset = false (g/rhs filled over the window)
// Counters: route_m (the Dijkstra distance to the goal), path_m (the planner's path, shortcut),
// expansions (mean), cells, grid_MB.
struct MappedCave {
  double res = 0;
  std::unique_ptr<octomap::OcTree> tree;
  Vec3 start = Vec3::Zero();
  std::vector<Vec3> goals;      // at 20, 40, 60, 80, 100 m
  std::vector<double> route_m;  // their Dijkstra distances
};

MappedCave BuildMappedCave(double res) {
  namespace w = cb::world;
  MappedCave mc;
  mc.res = res;
  const w::World world = w::LoadWorld(std::string(CAVEBENCH_SOURCE_DIR) + "/worlds/paper_cave.yaml");
  const w::EmbreeScene scene(world.mesh);
  const w::GroundTruth truth = w::ComputeGroundTruth(world, scene, res);
  const Eigen::Vector3i dims = truth.dims;
  const int64_t sx = 1, sy = dims.x(), sz = int64_t(dims.x()) * dims.y();
  auto inside = [&](int i, int j, int k) {
    return i >= 0 && j >= 0 && k >= 0 && i < dims.x() && j < dims.y() && k < dims.z();
  };
  auto reachable = [&](int i, int j, int k) {
    return inside(i, j, k) && truth.Get(i, j, k) == w::GroundTruth::kReachable;
  };
  mc.tree = std::make_unique<octomap::OcTree>(res);
  auto key_of = [&](int i, int j, int k) {
    const Vec3 c = truth.Centre(i, j, k);
    return mc.tree->coordToKey(octomap::point3d(float(c.x()), float(c.y()), float(c.z())));
  };
  const int e = int(std::ceil(0.4 / res));  // DStarPlusOptions().vehicle_radius_m
  std::vector<uint8_t> safe(truth.cells.num_voxels(), 0);
  for (int k = 0; k < dims.z(); ++k)
    for (int j = 0; j < dims.y(); ++j)
      for (int i = 0; i < dims.x(); ++i) {
        if (reachable(i, j, k)) {
          mc.tree->setNodeValue(key_of(i, j, k), -2.0f, true);
          bool ok = true;
          for (int dk = -e; dk <= e && ok; ++dk)
            for (int dj = -e; dj <= e && ok; ++dj)
              for (int di = -e; di <= e && ok; ++di) ok = reachable(i + di, j + dj, k + dk);
          safe[truth.Index(i, j, k)] = ok;
          continue;
        }
        bool surface = false;
        for (int dk = -1; dk <= 1 && !surface; ++dk)
          for (int dj = -1; dj <= 1 && !surface; ++dj)
            for (int di = -1; di <= 1 && !surface; ++di) surface = reachable(i + di, j + dj, k + dk);
        if (surface) mc.tree->setNodeValue(key_of(i, j, k), 2.0f, true);
      }
  mc.tree->updateInnerOccupancy();
  mc.tree->prune();
  // Dijkstra over the safe voxels from the one nearest the world's start.
  const size_t src = NearestMarkedVoxel(truth, safe, world.start.position(), 0);
  auto coords = [&](size_t u) { return Eigen::Vector3i(int(u % dims.x()), int(u / dims.x() % dims.y()), int(u / sz)); };
  std::vector<double> dist(truth.cells.num_voxels(), std::numeric_limits<double>::infinity());
  using Item = std::pair<double, size_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  dist[src] = 0;
  queue.push({0.0, src});
  while (!queue.empty()) {
    const auto [d, u] = queue.top();
    queue.pop();
    if (d > dist[u]) continue;
    const Eigen::Vector3i c = coords(u);
    for (int dk = -1; dk <= 1; ++dk)
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          if ((!di && !dj && !dk) || !inside(c.x() + di, c.y() + dj, c.z() + dk)) continue;
          const size_t v = size_t(int64_t(u) + di * sx + dj * sy + dk * sz);
          if (!safe[v]) continue;
          const double nd = d + res * std::sqrt(double(di * di + dj * dj + dk * dk));
          if (nd < dist[v]) dist[v] = nd, queue.push({nd, v});
        }
  }
  const Eigen::Vector3i c0 = coords(src);
  mc.start = truth.Centre(c0.x(), c0.y(), c0.z());
  for (double want : {20.0, 40.0, 60.0, 80.0, 100.0}) {
    size_t goal = src;
    double far = -1;
    for (size_t u = 0; u < dist.size(); ++u) {
      if (!(std::abs(dist[u] - want) < res)) continue;
      const double d = (coords(u) - c0).cast<double>().squaredNorm();
      if (d > far) far = d, goal = u;
    }
    if (goal == src) continue;  // nothing that far
    const Eigen::Vector3i g = coords(goal);
    mc.goals.push_back(truth.Centre(g.x(), g.y(), g.z()));
    mc.route_m.push_back(dist[goal]);
  }
  return mc;
}

const MappedCave& GetMappedCave(int res_mm) {
  static std::map<int, MappedCave> caves;
  auto it = caves.find(res_mm);
  if (it == caves.end()) it = caves.emplace(res_mm, BuildMappedCave(res_mm / 1000.0)).first;
  return it->second;
}

void CavePlan100m(benchmark::State& state, bool lazy) {
  const MappedCave& mc = GetMappedCave(int(state.range(0)));
  if (mc.goals.empty() || mc.route_m.back() < 99.0) {
    state.SkipWithError("no goal 100 m from the start");
    return;
  }
  DStarPlusOptions o = BenchOptions();
  o.lazy_reset = lazy;
  DStarPlus planner(o);
  planner.UpdateMap(*mc.tree, {});
  PlanResult r;
  for (auto _ : state) {
    planner.ResetSearch();
    r = planner.Plan(mc.start, mc.goals.back());
    benchmark::DoNotOptimize(r.path.data());
  }
  if (!r.found()) state.SkipWithError(r.message.c_str());
  ReportGrid(state, planner, r);
  state.counters["route_m"] = mc.route_m.back();
}

void GoalChangeLoop(benchmark::State& state, bool lazy) {
  const MappedCave& mc = GetMappedCave(int(state.range(0)));
  if (mc.goals.size() < 2) {
    state.SkipWithError("fewer than two goals");
    return;
  }
  DStarPlusOptions o = BenchOptions();
  o.lazy_reset = lazy;
  DStarPlus planner(o);
  planner.UpdateMap(*mc.tree, {});
  PlanResult r;
  size_t k = 0, total_exp = 0, failed = 0, repaired = 0;
  for (auto _ : state) {
    r = planner.Plan(mc.start, mc.goals[k++ % mc.goals.size()]);
    benchmark::DoNotOptimize(r.path.data());
    total_exp += r.expansions;
    failed += !r.found();
    repaired += r.repaired;
  }
  ReportGrid(state, planner, r);
  state.counters["expansions"] = double(total_exp) / double(std::max<size_t>(1, k));
  state.counters["failed"] = double(failed);
  state.counters["repaired"] = double(repaired);
  state.counters["goals"] = double(mc.goals.size());
}

void BM_CavePlan100m(benchmark::State& state) { CavePlan100m(state, true); }
void BM_CavePlan100mFill(benchmark::State& state) { CavePlan100m(state, false); }
void BM_CaveGoalChangeLazy(benchmark::State& state) { GoalChangeLoop(state, true); }
void BM_CaveGoalChangeFill(benchmark::State& state) { GoalChangeLoop(state, false); }

// 50 goal changes: ten rounds of the five goals, the same sequence in both rows.
BENCHMARK(BM_CavePlan100m)->Arg(500)->Arg(300)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CavePlan100mFill)->Arg(500)->Arg(300)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CaveGoalChangeLazy)->Arg(500)->Arg(300)->Iterations(50)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CaveGoalChangeFill)->Arg(500)->Arg(300)->Iterations(50)->Unit(benchmark::kMillisecond);
