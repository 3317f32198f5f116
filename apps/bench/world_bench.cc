// World module micro-benchmarks: ground truth of the paper-scale world (column ray parity, the
// method used) against the plain alternative, one parity ray per voxel centre, on the same slab;
// EmbreeScene::ClosestDistance (rtcPointQuery) per query; and a ground-truth lookup (the coverage
// tally's GroundTruth::At) in the large mine, the bricked cells against the plain alternative, a
// dense byte array over the bounds, on the same queries.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "core/rng.h"
#include "world/embree_scene.h"
#include "world/ground_truth.h"
#include "world/world.h"

namespace {

using namespace cb;
using namespace cb::world;

struct Paper {
  World world = LoadWorld(std::string(CAVEBENCH_SOURCE_DIR) + "/worlds/paper_cave.yaml");
  EmbreeScene scene{world.mesh};
};
Paper& GetPaper() {
  static Paper p;
  return p;
}

void BM_GroundTruthPaper(benchmark::State& state) {
  Paper& p = GetPaper();
  const double r = state.range(0) / 10.0;
  int64_t voxels = 0;
  for (auto _ : state) {
    const GroundTruth gt = ComputeGroundTruth(p.world, p.scene, r);
    voxels = static_cast<int64_t>(gt.cells.num_voxels());
    benchmark::DoNotOptimize(gt.volume_m3);
  }
  state.counters["voxels/s"] =
      benchmark::Counter(static_cast<double>(voxels), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_GroundTruthPaper)->Arg(5)->Arg(3)->Unit(benchmark::kMillisecond)->UseRealTime();

// The plain alternative: count crossings of one +x ray per voxel centre (one slab at mid height).
void BM_PerVoxelParitySlab(benchmark::State& state) {
  Paper& p = GetPaper();
  const double r = state.range(0) / 10.0;
  const Aabb& b = p.world.bounds;
  const int nx = static_cast<int>(b.Size().x() / r), ny = static_cast<int>(b.Size().y() / r);
  const float z = static_cast<float>(b.min.z() + 0.5 * b.Size().z());
  int64_t inside = 0;
  for (auto _ : state) {
    inside = 0;
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const Vec3f o(static_cast<float>(b.min.x() + (i + 0.5) * r), static_cast<float>(b.min.y() + (j + 0.5) * r), z);
        int hits = 0;
        float t = 0;
        for (;;) {
          const RayHit h = p.scene.Intersect(o, Vec3f::UnitX(), t, 1e4f);
          if (!h.hit) break;
          ++hits;
          t = h.distance_m + 1e-4f;
        }
        inside += hits % 2;
      }
    benchmark::DoNotOptimize(inside);
  }
  state.counters["voxels/s"] =
      benchmark::Counter(static_cast<double>(nx) * ny, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_PerVoxelParitySlab)->Arg(5)->Arg(3)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ClosestDistancePaper(benchmark::State& state) {
  Paper& p = GetPaper();
  Rng rng(3);
  std::vector<Vec3> q(4096);
  for (auto& x : q) x = p.world.start.position() + Vec3(rng.Uniform(-3, 3), rng.Uniform(-3, 3), rng.Uniform(-1, 1));
  size_t k = 0;
  for (auto _ : state) benchmark::DoNotOptimize(p.scene.ClosestDistance(q[k++ % q.size()], 10.0));
}
BENCHMARK(BM_ClosestDistancePaper);

// The large mine at 0.5 m and the queries of 256 scan-like sets: around a reachable voxel chosen
// at random, the centres of the voxels whose centre lies 7.5-8 m from it (the shell a scan's newly
// known voxels form at the edge of the insertion range), in a shuffled order (a change set's order
// is a hash's), the sets one after another.
struct MineLookups {
  World world = LoadWorld(std::string(CAVEBENCH_SOURCE_DIR) + "/worlds/large_mine.yaml");
  std::unique_ptr<EmbreeScene> scene = std::make_unique<EmbreeScene>(world.mesh);
  GroundTruth gt = ComputeGroundTruth(world, *scene, 0.5);
  std::vector<uint8_t> dense;
  std::vector<Vec3> queries;
  MineLookups() {
    dense.resize(gt.cells.num_voxels());
    std::vector<Eigen::Vector3i> reachable;
    for (int k = 0; k < gt.dims.z(); ++k)
      for (int j = 0; j < gt.dims.y(); ++j)
        for (int i = 0; i < gt.dims.x(); ++i) {
          dense[gt.Index(i, j, k)] = gt.Get(i, j, k);
          if (gt.Get(i, j, k) == GroundTruth::kReachable) reachable.emplace_back(i, j, k);
        }
    Rng rng(11);
    const int n = static_cast<int>(std::ceil(8.0 / gt.resolution_m));
    for (int s = 0; s < 256; ++s) {
      const Eigen::Vector3i c = reachable[static_cast<size_t>(rng.UniformInt(0, int(reachable.size()) - 1))];
      const size_t first = queries.size();
      for (int dk = -n; dk <= n; ++dk)
        for (int dj = -n; dj <= n; ++dj)
          for (int di = -n; di <= n; ++di) {
            const double d = gt.resolution_m * std::sqrt(double(di * di + dj * dj + dk * dk));
            if (d >= 7.5 && d <= 8.0) queries.push_back(gt.Centre(c.x() + di, c.y() + dj, c.z() + dk));
          }
      std::shuffle(queries.begin() + static_cast<std::ptrdiff_t>(first), queries.end(), rng.engine());
    }
  }
  // The plain alternative's lookup: GroundTruth::At on a dense array.
  uint8_t DenseAt(const Vec3& p) const {
    Eigen::Vector3i c;
    if (!gt.VoxelOf(p, &c)) return GroundTruth::kSolid;
    return dense[gt.Index(c.x(), c.y(), c.z())];
  }
};
MineLookups& GetMine() {
  static MineLookups m;
  return m;
}

// Arg 0: the bricked cells (GroundTruth::At); 1: the dense array (each twice, alternated).
// items_per_second: lookups. Counters: MB (the cells' memory), reachable (the share of queries in
// reachable voxels: equal in both rows, the oracle that both layouts hold the same cells).
void BM_GroundTruthLookupMine(benchmark::State& state) {
  const MineLookups& m = GetMine();
  const bool dense = state.range(0) == 1;
  int64_t reachable = 0;
  for (auto _ : state) {
    reachable = 0;
    if (dense)
      for (const Vec3& q : m.queries) reachable += m.DenseAt(q) == GroundTruth::kReachable;
    else
      for (const Vec3& q : m.queries) reachable += m.gt.At(q) == GroundTruth::kReachable;
    benchmark::DoNotOptimize(reachable);
  }
  state.SetLabel(dense ? "dense" : "bricked");
  state.counters["MB"] = (dense ? m.dense.size() : m.gt.cells.bytes()) / 1e6;
  state.counters["reachable"] = double(reachable) / double(m.queries.size());
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(m.queries.size()));
}
BENCHMARK(BM_GroundTruthLookupMine)->Arg(0)->Arg(1)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
