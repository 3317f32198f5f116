// Mapping micro-benchmarks (issue 3), each against its plain alternative in the same run:
//   - OccupancyMap::Integrate (crop, PCL VoxelGrid, discretised lazy update, path-restricted inner
//     update, change set, incremental volumes) against OctoMap's stock
//     insertPointCloud(cloud, origin, insert_range, lazy_eval = false, discretize = false), and
//     OctoMap's own discretize = true for reference, on the same recorded scan sequence;
//     the counters report the agreement of the resulting maps and their memory;
//   - DistanceToObstacle (bounded local query on the octree) against dynamicEDT3D (update per scan
//     plus lookups), for the sim's query pattern: a few hundred queries per scan around the vehicle
//     and along the explored space;
//   - the map's memory at the end of a 1200 s mission (12000 scans at 10 Hz).
//
// Scans: analytic VLP-16 sweeps (16 channels over +-15 deg, 1800 azimuth steps) of a round tunnel
// of radius 10 m with a flat floor 2 m below the sensor path, along a straight path at 1.5 m/s
// (0.15 m per scan at 10 Hz). See mapping/analytic_scan.h.
#include <benchmark/benchmark.h>
#include <dynamicEDT3D/dynamicEDTOctomap.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <map>
#include <memory>
#include <random>
#include <vector>

#include "mapping/analytic_scan.h"
#include "mapping/occupancy_map.h"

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

const std::vector<PointScan>& RecordedScans() {
  static const std::vector<PointScan> scans = [] {
    const auto dirs = analytic::RayDirections(analytic::LidarPattern{});
    std::vector<PointScan> out;
    for (int i = 0; i < 100; ++i) {
      out.push_back(analytic::MakeScan(PathPose(i), dirs, 100.0, TunnelRange, 0.1 * i));
    }
    return out;
  }();
  return scans;
}

octomap::Pointcloud ToOctomap(const PointScan& s) {
  octomap::Pointcloud cloud;
  cloud.reserve(s.points_world.size());
  for (const Vec3f& p : s.points_world) cloud.push_back(p.x(), p.y(), p.z());
  return cloud;
}

MapOptions Options(double res) {
  MapOptions o;
  o.resolution_m = res;
  return o;
}

std::unique_ptr<octomap::OcTree> StockTree(const MapOptions& o) {
  auto t = std::make_unique<octomap::OcTree>(o.resolution_m);
  t->setProbHit(o.prob_hit);
  t->setProbMiss(o.prob_miss);
  t->setClampingThresMin(o.clamp_min);
  t->setClampingThresMax(o.clamp_max);
  return t;
}

// How two maps agree over the fine voxels known in either (pruned leaves expanded): the fraction
// in the same state, and the kinds of disagreement.
// Disagreement concentrates in the last voxel layer inside the insertion range (where the stock
// call's 28800 rays fan out and one ray per end voxel does not): `fraction_inside` leaves out the
// voxels farther than insert_range - resolution from every scan origin.
struct MapAgreement {
  double fraction = 1.0, fraction_inside = 1.0;
  size_t union_voxels = 0, only_a = 0, only_b = 0, state_differs = 0;
};

MapAgreement Agreement(const octomap::OcTree& a, const octomap::OcTree& b, const std::vector<PointScan>& scans,
                       double insert_range_m) {
  const double inner = insert_range_m - a.getResolution();
  auto inside = [&](uint64_t k) {
    const Vec3 c(a.keyToCoord(static_cast<uint16_t>(k >> 32)), a.keyToCoord(static_cast<uint16_t>(k >> 16)),
                 a.keyToCoord(static_cast<uint16_t>(k)));
    for (const PointScan& s : scans)
      if ((c - s.origin_world()).norm() < inner) return true;
    return false;
  };
  auto expand = [](const octomap::OcTree& t) {
    std::map<uint64_t, bool> out;
    const double res = t.getResolution();
    for (auto it = t.begin_leafs(), end = t.end_leafs(); it != end; ++it) {
      const int n = static_cast<int>(std::lround(it.getSize() / res));
      const double size = it.getSize();
      const octomap::point3d c = it.getCoordinate();
      const bool occ = t.isNodeOccupied(*it);
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
          for (int k = 0; k < n; ++k) {
            const octomap::OcTreeKey key = t.coordToKey(c.x() - 0.5 * size + (i + 0.5) * res,
                                                        c.y() - 0.5 * size + (j + 0.5) * res,
                                                        c.z() - 0.5 * size + (k + 0.5) * res);
            out[(uint64_t{key[0]} << 32) | (uint64_t{key[1]} << 16) | key[2]] = occ;
          }
    }
    return out;
  };
  const auto ma = expand(a), mb = expand(b);
  MapAgreement r;
  size_t same = 0, inside_total = 0, inside_differ = 0;
  r.union_voxels = ma.size();
  for (const auto& [k, occ] : mb) {
    auto it = ma.find(k);
    if (it == ma.end()) {
      ++r.union_voxels;
      ++r.only_b;
      inside_differ += inside(k);
    } else if (it->second == occ) {
      ++same;
    } else {
      ++r.state_differs;
      inside_differ += inside(k);
    }
  }
  for (const auto& [k, occ] : ma) {
    if (!mb.count(k)) {
      ++r.only_a;
      inside_differ += inside(k);
    }
  }
  // Voxels inside, counted over the union by sampling every voxel once.
  for (const auto& [k, occ] : ma) inside_total += inside(k);
  for (const auto& [k, occ] : mb) inside_total += !ma.count(k) && inside(k);
  r.fraction = r.union_voxels ? static_cast<double>(same) / static_cast<double>(r.union_voxels) : 1.0;
  r.fraction_inside = inside_total ? 1.0 - static_cast<double>(inside_differ) / static_cast<double>(inside_total) : 1.0;
  return r;
}

void SetPerScan(benchmark::State& state, size_t scans) {
  state.counters["per_scan"] = benchmark::Counter(static_cast<double>(scans),
                                                  benchmark::Counter::kIsIterationInvariantRate |
                                                      benchmark::Counter::kInvert);
}

// ------------------------------------------------------------------------------------------------

void BM_Integrate_Discretised(benchmark::State& state) {
  const double res = state.range(0) / 10.0;
  const auto& scans = RecordedScans();
  size_t mem = 0;
  MapAgreement agree;
  bool compared = false;
  for (auto _ : state) {
    OccupancyMap map(Options(res));
    for (const PointScan& s : scans) benchmark::DoNotOptimize(map.Integrate(s).size());
    state.PauseTiming();
    mem = map.MemoryBytes();
    if (!compared) {
      compared = true;
      auto stock = StockTree(map.options());
      for (const PointScan& s : scans)
        stock->insertPointCloud(ToOctomap(s), octomap::point3d(s.origin_world().x(), s.origin_world().y(),
                                                               s.origin_world().z()),
                                map.options().insert_range_m, false, false);
      agree = Agreement(map.tree(), *stock, scans, map.options().insert_range_m);
    }
    state.ResumeTiming();
  }
  SetPerScan(state, scans.size());
  state.counters["agree_with_stock"] = agree.fraction;
  state.counters["agree_inside"] = agree.fraction_inside;
  state.counters["voxels_union"] = static_cast<double>(agree.union_voxels);
  state.counters["only_ours"] = static_cast<double>(agree.only_a);
  state.counters["only_stock"] = static_cast<double>(agree.only_b);
  state.counters["state_differs"] = static_cast<double>(agree.state_differs);
  state.counters["map_MB"] = mem / 1e6;
}
BENCHMARK(BM_Integrate_Discretised)->Arg(3)->Arg(5)->Unit(benchmark::kMillisecond);

void BM_Integrate_StockOctomap(benchmark::State& state) {
  const double res = state.range(0) / 10.0;
  const bool discretize = state.range(1) != 0;
  const auto& scans = RecordedScans();
  std::vector<octomap::Pointcloud> clouds;
  for (const PointScan& s : scans) clouds.push_back(ToOctomap(s));
  const MapOptions o = Options(res);
  size_t mem = 0;
  for (auto _ : state) {
    auto tree = StockTree(o);
    for (size_t i = 0; i < scans.size(); ++i) {
      const Vec3 org = scans[i].origin_world();
      tree->insertPointCloud(clouds[i], octomap::point3d(org.x(), org.y(), org.z()), o.insert_range_m,
                             /*lazy_eval=*/false, discretize);
    }
    mem = tree->memoryUsage();
  }
  SetPerScan(state, scans.size());
  state.counters["map_MB"] = mem / 1e6;
}
BENCHMARK(BM_Integrate_StockOctomap)
    ->ArgsProduct({{3, 5}, {0, 1}})
    ->ArgNames({"res_dm", "discretize"})
    ->Unit(benchmark::kMillisecond);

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
  const auto& scans = RecordedScans();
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
  const auto& scans = RecordedScans();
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
      for (const Vec3& p : q)
        benchmark::DoNotOptimize(edt.getDistance(octomap::point3d(p.x(), p.y(), p.z())));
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
