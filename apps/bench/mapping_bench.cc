// Mapping micro-benchmarks, each against its plain alternative in the same run:
//   - OccupancyMap::Integrate (crop, PCL VoxelGrid, discretised lazy update with the rays' tails,
//     path-restricted inner update, change set, incremental volumes) against OctoMap's stock
//     insertPointCloud(cloud, origin, insert_range, lazy_eval = false, discretize = false), and
//     OctoMap's own discretize = true for reference, on the same recorded scan sequence. The
//     counters give the agreement of each map with the stock one (fraction of the fine voxels known
//     in either that are in the same state) and the map's memory;
//   - DistanceToObstacle (bounded local query on the octree) against dynamicEDT3D (update per scan
//     plus lookups), for the sim's query pattern: a few hundred queries per scan around the vehicle
//     and along the explored space;
//   - the map's memory at the end of a 1200 s mission (12000 analytic scans at 10 Hz; the real
//     missions' figure is map_memory_mb in timeseries.csv).
//
// Two scan sequences:
//   - Cave: recorded VLP-16 scans (lib/sensor, Embree, the scenario's sensor block: 30 m, 10 Hz)
//     of worlds/paper_cave along the first 20 s of a REF (ref-paper) mission on
//     apps/bench/data/paper_cave_ref_paper.yaml, seed 1: 200 scans at the poses of its trajectory.csv. The mission runs
//     once and its run directory is kept under the build directory (bench_cache/); delete it to fly again.
//   - Tunnel: analytic VLP-16 sweeps (16 channels over +-15 deg, 1800 azimuth steps) of a round
//     tunnel of radius 10 m with a flat floor 2 m below the sensor path, along a straight path at
//     1.5 m/s (0.15 m per scan at 10 Hz); see mapping/analytic_scan.h.
//
//   build/cavebench_bench --benchmark_filter='Update' --benchmark_repetitions=3
#include <benchmark/benchmark.h>
#include <dynamicEDT3D/dynamicEDTOctomap.h>
#include <octomap/OcTree.h>

#include <time.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/error.h"
#include "mapping/analytic_scan.h"
#include "mapping/occupancy_map.h"
#include "mapping/scan_filter.h"
#include "sensor/sensor.h"
#include "sim/mission.h"
#include "sim/scenario.h"
#include "world/embree_scene.h"
#include "world/world.h"

namespace {

using namespace cb;
using namespace cb::mapping;

constexpr double kTunnelRadius = 10.0;
constexpr double kFloorZ = -2.0;

double TunnelRange(const Vec3& o, const Vec3& d) {
  double t = analytic::RayTunnelInside(o, d, 0.0, 0.0, kTunnelRadius);
  if (d.z() < -1e-9) t = std::min(t, (kFloorZ - o.z()) / d.z());
  return t;
}

// Sensor pose of scan i: along +x at 0.15 m per scan, with a gentle lateral and vertical wiggle
// and yaw, so consecutive scans are not copies.
Iso3 PathPose(int i, double step_m = 0.15) {
  Pose p;
  p.x = step_m * i;
  p.y = 1.5 * std::sin(0.02 * i);
  p.z = 0.3 * std::sin(0.05 * i);
  p.yaw = 0.2 * std::sin(0.03 * i);
  return p.ToIsometry();
}

struct Recording {
  std::string name;
  std::vector<PointScan> scans;
};

const Recording& TunnelScans() {
  static const Recording rec = [] {
    Recording out;
    out.name = "tunnel";
    const auto dirs = analytic::RayDirections(analytic::LidarPattern{});
    for (int i = 0; i < 100; ++i) {
      out.scans.push_back(analytic::MakeScan(PathPose(i), dirs, 100.0, TunnelRange, 0.1 * i));
    }
    return out;
  }();
  return rec;
}

// Poses (t, T_world_body) of a trajectory.csv (t_s,x,y,z,roll,pitch,yaw,...).
std::vector<std::pair<double, Iso3>> ReadTrajectory(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path.string(), "", "cannot read the trajectory");
  std::string line;
  std::getline(in, line);
  if (line.rfind("t_s,x,y,z,roll,pitch,yaw", 0) != 0)
    throw InputError(path.string(), "header", "expected t_s,x,y,z,roll,pitch,yaw,...");
  std::vector<std::pair<double, Iso3>> out;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string cell;
    double v[7];
    for (double& x : v) {
      if (!std::getline(ls, cell, ',')) throw InputError(path.string(), line, "expected 7 or more columns");
      x = std::stod(cell);
    }
    Iso3 T = Iso3::Identity();
    T.linear() = RotationRPY(v[4], v[5], v[6]);
    T.translation() = Vec3(v[1], v[2], v[3]);
    out.emplace_back(v[0], T);
  }
  return out;
}

constexpr double kCaveSeconds = 20.0;

const Recording& CaveScans() {
  static const Recording rec = [] {
    const std::string scenario = std::string(CAVEBENCH_SOURCE_DIR) + "/apps/bench/data/paper_cave_ref_paper.yaml";
    const std::filesystem::path run_dir =
        std::filesystem::path(CAVEBENCH_BINARY_DIR) / "bench_cache" / "mapping_paper_cave_ref_paper_s1";
    const std::vector<std::string> overrides = {"planner.name=ref-paper", "seed=1",
                                                "mission.duration_s=60",  "mission.checkpoints_s=[]",
                                                "outputs.snapshots_s=[]", "outputs.save_map=false"};
    const sim::LoadedScenario loaded = sim::LoadScenario(scenario, overrides);
    if (!std::filesystem::exists(run_dir / "trajectory.csv")) {
      sim::RunOptions ro;
      ro.out_dir = run_dir;
      ro.quiet = true;
      sim::RunMission(loaded, ro);
    }
    const auto trajectory = ReadTrajectory(run_dir / "trajectory.csv");
    const world::World world = world::LoadWorld(loaded.world_path.string());
    const world::EmbreeScene scene(world.mesh);
    const auto sensor = sensor::MakeSensor(loaded.scenario.sensor, scene, loaded.scenario.seed);
    Recording out;
    out.name = "cave";
    uint64_t index = 0;
    for (const auto& [t, T] : trajectory) {
      if (t >= kCaveSeconds - 1e-9) break;
      out.scans.push_back(sensor->Scan(T, t, index++));
      out.scans.back().points_sensor = {};  // the map reads points_world only; halves the memory
    }
    std::ostringstream note;
    note << out.scans.size() << " VLP-16 scans of " << world.name << " along the first " << kCaveSeconds << " s of "
         << (run_dir / "trajectory.csv").string();
    benchmark::AddCustomContext("cave_scans", note.str());
    return out;
  }();
  return rec;
}

// The points OctoMap's insertPointCloud is given: every ray with a point (returns and misses at
// the sensor's range; rays with no return carry no point and are left out, as the map does).
octomap::Pointcloud ToOctomap(const PointScan& s) {
  octomap::Pointcloud cloud;
  cloud.reserve(s.points_world.size());
  for (size_t i = 0; i < s.points_world.size(); ++i) {
    if (i < s.hit.size() && s.hit[i] == PointScan::kNoReturn) continue;
    const Vec3f& p = s.points_world[i];
    cloud.push_back(p.x(), p.y(), p.z());
  }
  return cloud;
}

octomap::point3d Origin(const PointScan& s) {
  const Vec3 o = s.origin_world();
  return octomap::point3d(static_cast<float>(o.x()), static_cast<float>(o.y()), static_cast<float>(o.z()));
}

MapOptions Options(double res, double tail_voxels = MapOptions{}.ray_tail_voxels) {
  MapOptions o;
  o.resolution_m = res;
  o.ray_tail_voxels = tail_voxels;
  return o;
}

std::unique_ptr<octomap::OcTree> StockTree(const MapOptions& o) {
  auto t = std::make_unique<octomap::OcTree>(o.resolution_m);
  t->setProbHit(o.prob_hit);
  t->setProbMiss(o.prob_miss);
  t->setClampingThresMin(o.clamp_min);
  t->setClampingThresMax(o.clamp_max);
  t->setOccupancyThres(o.occupancy_threshold);
  return t;
}

std::unique_ptr<octomap::OcTree> StockMap(const Recording& rec, const MapOptions& o, bool discretize) {
  auto tree = StockTree(o);
  for (const PointScan& s : rec.scans)
    tree->insertPointCloud(ToOctomap(s), Origin(s), o.insert_range_m, /*lazy_eval=*/false, discretize);
  return tree;
}

// The stock (discretize = false) map of a recording at a resolution, built once per run.
const octomap::OcTree& StockReference(const Recording& rec, double res) {
  static std::map<std::pair<std::string, double>, std::unique_ptr<octomap::OcTree>> cache;
  auto& slot = cache[{rec.name, res}];
  if (!slot) slot = StockMap(rec, Options(res), false);
  return *slot;
}

// How two maps agree over the fine voxels known in either (pruned leaves expanded): the fraction
// in the same state, and the kinds of disagreement. Every voxel counts; none is left out.
struct MapAgreement {
  double fraction = 1.0;
  size_t union_voxels = 0, only_a = 0, only_b = 0, state_differs = 0;
};

std::unordered_map<uint64_t, bool> ExpandLeaves(const octomap::OcTree& t) {
  std::unordered_map<uint64_t, bool> out;
  const double res = t.getResolution();
  for (auto it = t.begin_leafs(), end = t.end_leafs(); it != end; ++it) {
    const int n = static_cast<int>(std::lround(it.getSize() / res));
    const double size = it.getSize();
    const octomap::point3d c = it.getCoordinate();
    const bool occ = t.isNodeOccupied(*it);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k) {
          const octomap::OcTreeKey key =
              t.coordToKey(c.x() - 0.5 * size + (i + 0.5) * res, c.y() - 0.5 * size + (j + 0.5) * res,
                           c.z() - 0.5 * size + (k + 0.5) * res);
          out[(uint64_t{key[0]} << 32) | (uint64_t{key[1]} << 16) | key[2]] = occ;
        }
  }
  return out;
}

MapAgreement Agreement(const octomap::OcTree& a, const octomap::OcTree& b) {
  const auto ma = ExpandLeaves(a), mb = ExpandLeaves(b);
  MapAgreement r;
  size_t same = 0;
  r.union_voxels = ma.size();
  for (const auto& [k, occ] : mb) {
    auto it = ma.find(k);
    if (it == ma.end()) {
      ++r.union_voxels;
      ++r.only_b;
    } else if (it->second == occ) {
      ++same;
    } else {
      ++r.state_differs;
    }
  }
  for (const auto& [k, occ] : ma) r.only_a += !mb.count(k);
  r.fraction = r.union_voxels ? static_cast<double>(same) / static_cast<double>(r.union_voxels) : 1.0;
  return r;
}

void SetAgreementCounters(benchmark::State& state, const MapAgreement& agree) {
  state.counters["agree_with_stock"] = agree.fraction;
  state.counters["voxels_union"] = static_cast<double>(agree.union_voxels);
  state.counters["only_this"] = static_cast<double>(agree.only_a);
  state.counters["only_stock"] = static_cast<double>(agree.only_b);
  state.counters["state_differs"] = static_cast<double>(agree.state_differs);
}

void SetPerScan(benchmark::State& state, size_t scans) {
  state.counters["per_scan"] = benchmark::Counter(
      static_cast<double>(scans), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

// ------------------------------------------------------------------------------------------------
// Map updates. Args: resolution (dm), and for ours the tail length (MapOptions::ray_tail_voxels;
// 0 = the plain discretised update, one ray per VoxelGrid leaf), for the stock call discretize.

// CPU time of the whole process (every thread), seconds: the parallel update's workers count too.
double ProcessCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Both time columns per scan: wall (the benchmark's Time, UseRealTime) and CPU of every thread.
void SetCpuPerScan(benchmark::State& state, double cpu_s, size_t scans) {
  state.counters["cpu_per_scan_ms"] =
      1e3 * cpu_s / static_cast<double>(state.iterations()) / static_cast<double>(scans);
}

void OursUpdate(benchmark::State& state, const Recording& rec) {
  const double res = state.range(0) / 10.0;
  MapOptions o = Options(res, static_cast<double>(state.range(1)));
  o.threads = static_cast<int>(state.range(2));
  size_t mem = 0, rays = 0;
  MapAgreement agree;
  bool compared = false;
  double cpu_s = 0.0;
  for (auto _ : state) {
    const double cpu0 = ProcessCpuSeconds();
    OccupancyMap map(o);
    rays = 0;
    for (const PointScan& s : rec.scans) {
      const ChangeSet& c = map.Integrate(s);
      rays += c.endpoints + c.clear_rays;
      benchmark::DoNotOptimize(c.size());
    }
    cpu_s += ProcessCpuSeconds() - cpu0;
    state.PauseTiming();
    mem = map.MemoryBytes();
    if (!compared) {
      compared = true;
      agree = Agreement(map.tree(), StockReference(rec, res));
    }
    state.ResumeTiming();
  }
  SetPerScan(state, rec.scans.size());
  SetCpuPerScan(state, cpu_s, rec.scans.size());
  SetAgreementCounters(state, agree);
  state.counters["filtered_rays"] = static_cast<double>(rays) / static_cast<double>(rec.scans.size());
  state.counters["map_MB"] = mem / 1e6;
}

void StockUpdate(benchmark::State& state, const Recording& rec) {
  const double res = state.range(0) / 10.0;
  const bool discretize = state.range(1) != 0;
  std::vector<octomap::Pointcloud> clouds;
  for (const PointScan& s : rec.scans) clouds.push_back(ToOctomap(s));
  const MapOptions o = Options(res);
  size_t mem = 0;
  MapAgreement agree;
  bool compared = false;
  double cpu_s = 0.0;
  for (auto _ : state) {
    const double cpu0 = ProcessCpuSeconds();
    auto tree = StockTree(o);
    for (size_t i = 0; i < rec.scans.size(); ++i)
      tree->insertPointCloud(clouds[i], Origin(rec.scans[i]), o.insert_range_m, /*lazy_eval=*/false, discretize);
    cpu_s += ProcessCpuSeconds() - cpu0;
    state.PauseTiming();
    mem = tree->memoryUsage();
    if (!compared) {
      compared = true;
      agree = Agreement(*tree, StockReference(rec, res));
    }
    state.ResumeTiming();
  }
  SetPerScan(state, rec.scans.size());
  SetCpuPerScan(state, cpu_s, rec.scans.size());
  SetAgreementCounters(state, agree);
  state.counters["map_MB"] = mem / 1e6;
}

void BM_CaveUpdate_Ours(benchmark::State& state) { OursUpdate(state, CaveScans()); }
void BM_CaveUpdate_StockOctomap(benchmark::State& state) { StockUpdate(state, CaveScans()); }
void BM_TunnelUpdate_Ours(benchmark::State& state) { OursUpdate(state, TunnelScans()); }
void BM_TunnelUpdate_StockOctomap(benchmark::State& state) { StockUpdate(state, TunnelScans()); }

// The fastest repetition beside mean and median: on a shared machine the others' load only ever
// adds time, so with --benchmark_repetitions the minimum is the figure least disturbed by it.
double MinOf(const std::vector<double>& v) { return v.empty() ? 0.0 : *std::min_element(v.begin(), v.end()); }

// Wall time (UseRealTime: the Time column and per_scan) and the CPU time of the whole process
// (MeasureProcessCPUTime: the CPU column; cpu_per_scan_ms), so that a parallel update's gain on
// one core stays visible beside its wall-time gain. The stock call is single-threaded; ours runs
// on `threads` workers (MapOptions::threads; the map is the same for any number).
BENCHMARK(BM_CaveUpdate_StockOctomap)
    ->ArgsProduct({{3, 5, 7, 9}, {0, 1}})
    ->ArgNames({"res_dm", "discretize"})
    ->UseRealTime()
    ->MeasureProcessCPUTime()
    ->ComputeStatistics("min", MinOf)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CaveUpdate_Ours)
    ->ArgsProduct({{3, 5, 7, 9}, {0, 1, 2, 3}, {1, 2}})
    ->ArgNames({"res_dm", "tail_voxels", "threads"})
    ->UseRealTime()
    ->MeasureProcessCPUTime()
    ->ComputeStatistics("min", MinOf)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TunnelUpdate_StockOctomap)
    ->ArgsProduct({{3, 5}, {0, 1}})
    ->ArgNames({"res_dm", "discretize"})
    ->UseRealTime()
    ->MeasureProcessCPUTime()
    ->ComputeStatistics("min", MinOf)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TunnelUpdate_Ours)
    ->ArgsProduct({{3, 5}, {0, 2}, {1, 2}})
    ->ArgNames({"res_dm", "tail_voxels", "threads"})
    ->UseRealTime()
    ->MeasureProcessCPUTime()
    ->ComputeStatistics("min", MinOf)
    ->Unit(benchmark::kMillisecond);

// ------------------------------------------------------------------------------------------------
// The VoxelGrid stage alone, on the cropped returns and clearing ends of each cave scan (the two
// lists FilterScan filters): pcl::VoxelGrid itself (through a PointCloud copy) against
// VoxelGridCentroids, PCL's leaves in PCL's order with the points summed through a leaf table,
// without PCL's sort of every point (the centroids within an ulp of the exact means: tests/mapping
// VoxelGridCentroids.ExactMeansOfPclsLeavesInPclsOrder). Arg: leaf (dm).

std::vector<std::vector<Vec3f>> CaveFilterInputs(double leaf_m) {
  MapOptions o = Options(leaf_m);
  o.voxel_filter = false;
  std::vector<std::vector<Vec3f>> out;
  FilteredScan f;
  for (const PointScan& s : CaveScans().scans) {
    FilterScan(s, o, &f);
    out.push_back(f.raw_endpoints);
    out.push_back(f.raw_clear_ends);
  }
  return out;
}

void BM_CaveFilter_PclVoxelGrid(benchmark::State& state) {
  const float leaf = static_cast<float>(state.range(0) / 10.0);
  const auto inputs = CaveFilterInputs(leaf);
  std::vector<Vec3f> pts;
  size_t kept = 0;
  for (auto _ : state) {
    kept = 0;
    for (const auto& in : inputs) {
      pts = in;
      PclVoxelGrid(&pts, leaf);
      kept += pts.size();
    }
  }
  SetPerScan(state, CaveScans().scans.size());
  state.counters["centroids_per_scan"] = static_cast<double>(kept) / CaveScans().scans.size();
}

void BM_CaveFilter_VoxelGridCentroids(benchmark::State& state) {
  const float leaf = static_cast<float>(state.range(0) / 10.0);
  const auto inputs = CaveFilterInputs(leaf);
  std::vector<Vec3f> pts;
  VoxelGridScratch scratch;
  size_t kept = 0;
  for (auto _ : state) {
    kept = 0;
    for (const auto& in : inputs) {
      pts = in;
      VoxelGridCentroids(&pts, leaf, &scratch);
      kept += pts.size();
    }
  }
  SetPerScan(state, CaveScans().scans.size());
  state.counters["centroids_per_scan"] = static_cast<double>(kept) / CaveScans().scans.size();
}
// SurfaceVolume::Add (surface_volume_m3, every return of every scan) with its blocks of bits
// against the plain hash-set insert of every voxel's code, over the cave scans.
void CaveSurfaceVolume(benchmark::State& state, bool plain) {
  const Recording& rec = CaveScans();  // loaded (or recorded) before the timed loop
  size_t voxels = 0;
  for (auto _ : state) {
    SurfaceVolume sv(0.5);
    sv.set_plain(plain);
    for (const PointScan& s : rec.scans) sv.Add(s, 10.0);
    voxels = sv.num_voxels();
  }
  SetPerScan(state, rec.scans.size());
  state.counters["voxels"] = static_cast<double>(voxels);
}
void BM_CaveSurfaceVolume_Plain(benchmark::State& state) { CaveSurfaceVolume(state, true); }
void BM_CaveSurfaceVolume_Blocks(benchmark::State& state) { CaveSurfaceVolume(state, false); }
BENCHMARK(BM_CaveSurfaceVolume_Plain)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CaveSurfaceVolume_Blocks)->Unit(benchmark::kMillisecond);

BENCHMARK(BM_CaveFilter_PclVoxelGrid)->Arg(3)->Arg(5)->ArgName("leaf_dm")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CaveFilter_VoxelGridCentroids)->Arg(3)->Arg(5)->ArgName("leaf_dm")->Unit(benchmark::kMillisecond);

// ------------------------------------------------------------------------------------------------
// Distance queries: per scan, 100 points within 2 m of the vehicle and 200 points spread over the
// explored tunnel behind and ahead of it (frontier candidates), radius 2 m.

constexpr double kQueryRadius = 2.0;

std::vector<Vec3> QueryPoints(int scan, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Vec3 v = PathPose(scan).translation();
  std::vector<Vec3> q;
  for (int i = 0; i < 100; ++i) q.push_back(v + 2.0 * Vec3(u(rng), u(rng), u(rng)));
  for (int i = 0; i < 200; ++i)
    q.push_back(Vec3(v.x() + 10.0 * u(rng), 8.0 * u(rng), kFloorZ + 1.0 + 4.0 * (u(rng) + 1.0)));
  return q;
}

void BM_Distance_LocalQuery(benchmark::State& state) {
  const double res = state.range(0) / 10.0;
  const auto& scans = TunnelScans().scans;
  size_t queries = 0;
  for (auto _ : state) {
    state.PauseTiming();
    OccupancyMap map(Options(res));
    std::mt19937 rng(1);
    state.ResumeTiming();
    for (size_t i = 0; i < scans.size(); ++i) {
      state.PauseTiming();
      map.Integrate(scans[i]);
      const auto q = QueryPoints(static_cast<int>(i), rng);
      state.ResumeTiming();
      for (const Vec3& p : q) benchmark::DoNotOptimize(map.DistanceToObstacle(p, kQueryRadius));
      queries += q.size();
    }
  }
  SetPerScan(state, scans.size());
  state.counters["queries_per_scan"] = static_cast<double>(queries) / state.iterations() / scans.size();
  state.counters["extra_MB"] = 0.0;
}
BENCHMARK(BM_Distance_LocalQuery)->Arg(3)->Arg(5)->Unit(benchmark::kMillisecond);

// dynamicEDT3D over the bounds the mission would need (the scanned tunnel section), updated after
// every scan from OctoMap's change detection, then the same lookups.
void BM_Distance_DynamicEDT3D(benchmark::State& state) {
  const double res = state.range(0) / 10.0;
  const auto& scans = TunnelScans().scans;
  const MapOptions o = Options(res);
  std::vector<octomap::Pointcloud> clouds;
  for (const PointScan& s : scans) clouds.push_back(ToOctomap(s));
  double cells = 0;
  for (auto _ : state) {
    state.PauseTiming();
    auto tree = StockTree(o);
    tree->enableChangeDetection(true);
    const octomap::point3d lo(-12.0f, -12.0f, -3.0f), hi(28.0f, 12.0f, 11.0f);
    cells = static_cast<double>((hi - lo).x() * (hi - lo).y() * (hi - lo).z() / (res * res * res));
    DynamicEDTOctomap edt(static_cast<float>(kQueryRadius), tree.get(), lo, hi, false);
    std::mt19937 rng(1);
    state.ResumeTiming();
    for (size_t i = 0; i < scans.size(); ++i) {
      state.PauseTiming();
      const Vec3 org = scans[i].origin_world();
      tree->insertPointCloud(clouds[i], octomap::point3d(org.x(), org.y(), org.z()), o.insert_range_m, false, true);
      const auto q = QueryPoints(static_cast<int>(i), rng);
      state.ResumeTiming();
      edt.update();
      tree->resetChangeDetection();
      for (const Vec3& p : q) benchmark::DoNotOptimize(edt.getDistance(octomap::point3d(p.x(), p.y(), p.z())));
    }
  }
  SetPerScan(state, scans.size());
  // DynamicEDT3D keeps one dataCell (float, 4 ints, 2 flags: 24 bytes) per cell of its box.
  state.counters["extra_MB"] = cells * 24 / 1e6;
}
BENCHMARK(BM_Distance_DynamicEDT3D)->Arg(3)->Arg(5)->Unit(benchmark::kMillisecond);

// ------------------------------------------------------------------------------------------------
// A 1200 s mission: 12000 scans at 10 Hz, at 1.5 m/s back and forth along a 150 m tunnel section
// (the LTU cave is about 150 m long), so the map grows to cave scale and is then revisited.

void BM_Mission1200s_Memory(benchmark::State& state) {
  const double res = state.range(0) / 10.0;
  const auto dirs = analytic::RayDirections(analytic::LidarPattern{});
  for (auto _ : state) {
    OccupancyMap map(Options(res));
    for (int i = 0; i < 12000; ++i) {
      const double s = std::fmod(0.15 * i, 300.0);
      const double x = s <= 150.0 ? s : 300.0 - s;
      Pose p;
      p.x = x;
      p.y = 1.5 * std::sin(0.02 * i);
      p.yaw = s <= 150.0 ? 0.0 : kPi;
      map.Integrate(analytic::MakeScan(p.ToIsometry(), dirs, 100.0, TunnelRange, 0.1 * i));
    }
    const VolumeStats v = map.TrackedVolumes();
    state.counters["map_MB"] = map.MemoryBytes() / 1e6;
    state.counters["explored_m3"] = v.explored_volume_m3;
    state.counters["leaves"] = static_cast<double>(map.tree().getNumLeafNodes());
  }
  SetPerScan(state, 12000);
}
BENCHMARK(BM_Mission1200s_Memory)->Arg(3)->Arg(5)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace
