// World module micro-benchmarks: ground truth of the paper-scale world (column ray parity, the
// method used) against the plain alternative, one parity ray per voxel centre, on the same slab;
// and EmbreeScene::ClosestDistance (rtcPointQuery) per query.
#include <benchmark/benchmark.h>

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
    voxels = static_cast<int64_t>(gt.cells.size());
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

}  // namespace
