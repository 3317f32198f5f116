// LiDAR raycasting benchmarks: a whole scan cast as coherent rtcIntersect16
// packets in parallel, against the plain alternative in the same run (a one-ray-at-a-time
// rtcIntersect1 loop over the same rays), scan times for vlp16, os1-64 at 1024 and 2048 steps and
// the depth camera, and scaling from one to two threads.
//
// World: worlds/paper_cave.yaml (world::LoadWorld) when it exists, otherwise a cave-like stand-in
// (sensor/scan_benchmark.h): a meandering tunnel with rough walls, finely tessellated (~200k
// triangles). The sensor sits at the world's start pose, its yaw cycled over 8 headings.
//
//   build/cavebench_bench --benchmark_filter=Lidar --benchmark_repetitions=5
//       --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/geometry.h"
#include "sensor/scan_benchmark.h"
#include "sensor/sensor.h"
#include "world/embree_scene.h"
#include "world/world.h"

namespace cb::sensor {
namespace {

struct BenchWorld {
  std::string name;
  std::unique_ptr<world::EmbreeScene> scene;
  Iso3 start = Iso3::Identity();
};

const BenchWorld& GetWorld() {
  static const BenchWorld w = [] {
    BenchWorld out;
    const std::string paper = std::string(CAVEBENCH_SOURCE_DIR) + "/worlds/paper_cave.yaml";
    if (std::filesystem::exists(paper)) {
      const world::World wd = world::LoadWorld(paper);
      out.name = "paper_cave (" + paper + ")";
      out.scene = std::make_unique<world::EmbreeScene>(wd.mesh);
      out.start = wd.start.ToIsometry();
    } else {
      out.name = "synthetic rough tunnel (worlds/paper_cave.yaml not found)";
      out.scene = std::make_unique<world::EmbreeScene>(SyntheticTunnelMesh());
      out.start = Iso3::Identity();
      out.start.translation() = SyntheticTunnelCentre(60.0);
    }
    return out;
  }();
  return w;
}

// The i-th benchmark pose: the start pose turned by i * 45 deg about z.
Iso3 PoseAt(const BenchWorld& w, int64_t i) {
  Iso3 T = w.start;
  T.linear() = T.linear() * RotationRPY(0, 0, kPi / 4 * static_cast<double>(i % 8));
  return T;
}

SensorOptions Model(const std::string& model, int azimuth_steps = 0) {
  SensorOptions o;
  o.model = model;
  o.azimuth_steps = azimuth_steps;
  return o;
}

// Rays per second over the run, and hit fraction of the last scan.
void SetCounters(benchmark::State& state, size_t rays, double hit_fraction) {
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(rays));
  state.counters["rays"] = static_cast<double>(rays);
  state.counters["hit_frac"] = hit_fraction;
  state.counters["Mrays_per_s"] =
      benchmark::Counter(static_cast<double>(rays) * state.iterations() * 1e-6, benchmark::Counter::kIsRate);
}

// A whole scan through the Sensor (packets or single rays, in parallel over `threads`).
void ScanBench(benchmark::State& state, const SensorOptions& options, CastMode mode, int threads,
               std::pair<int, int> tile = {0, 0}, bool sensor_frame_points = true) {
  const BenchWorld& w = GetWorld();
  auto sensor = MakeSensor(options, *w.scene, 1);
  auto& caster = dynamic_cast<RaycastSensor&>(*sensor).caster();
  caster.set_mode(mode);
  if (tile.first > 0) caster.set_tile(tile.first, tile.second);
  sensor->set_num_threads(threads);
  sensor->set_sensor_frame_points(sensor_frame_points);
  PointScan scan;
  sensor->ScanInto(PoseAt(w, 0), 0.0, 0, &scan);  // size the output once
  int64_t i = 0;
  for (auto _ : state) {
    sensor->ScanInto(PoseAt(w, i), 0.1 * i, static_cast<uint64_t>(i), &scan);
    benchmark::DoNotOptimize(scan.points_world.data());
    ++i;
  }
  state.counters["threads"] = threads;
  state.counters["triangles"] = static_cast<double>(w.scene->mesh().num_triangles());
  state.counters["tile_rows"] = caster.tile().first;
  SetCounters(state, scan.size(), static_cast<double>(scan.num_hits()) / scan.size());
}

// The plain alternative: the same rays, one rtcIntersect1 call each, one thread, no TBB.
void PlainLoopBench(benchmark::State& state, const SensorOptions& options) {
  const BenchWorld& w = GetWorld();
  const SensorOptions r = options.Resolved();
  const RayPattern pattern = r.is_lidar() ? MakeLidarPattern(r) : MakeDepthCameraPattern(r);
  std::vector<float> range;
  int64_t it = 0;
  size_t hits = 0;
  for (auto _ : state) {
    hits = CastOneRayAtATime(*w.scene, pattern, PoseAt(w, it++), static_cast<float>(r.max_range_m), &range);
    benchmark::DoNotOptimize(range.data());
  }
  state.counters["threads"] = 1;
  SetCounters(state, pattern.size(), static_cast<double>(hits) / pattern.size());
}

void RegisterAll() {
  // Context printed in the header (the world itself is loaded lazily, by the first LiDAR run).
  const std::string paper = std::string(CAVEBENCH_SOURCE_DIR) + "/worlds/paper_cave.yaml";
  benchmark::AddCustomContext(
      "lidar_world", std::filesystem::exists(paper) ? paper : "synthetic rough tunnel (no worlds/paper_cave.yaml)");
  benchmark::AddCustomContext("lidar_note",
                              "2-core machine shared with other builds; CPU column = whole-process "
                              "CPU time, so CPU/Time = cores actually used");
  struct M {
    const char* name;
    SensorOptions options;
  };
  const M models[] = {{"vlp16", Model("vlp16")},
                      {"os1-64_1024", Model("os1-64", 1024)},
                      {"os1-64_2048", Model("os1-64", 2048)},
                      {"depth-camera_320x240", Model("depth-camera")}};
  for (const M& m : models) {
    const std::string base = std::string("Lidar/") + m.name;
    for (int threads : {1, 2})
      benchmark::RegisterBenchmark(
          (base + "/packet16/threads:" + std::to_string(threads)).c_str(),
          [o = m.options, threads](benchmark::State& s) { ScanBench(s, o, CastMode::kPacket16, threads); })
          ->UseRealTime()
          ->MeasureProcessCPUTime()
          ->Unit(benchmark::kMillisecond);
    for (int threads : {1, 2})
      benchmark::RegisterBenchmark(
          (base + "/single_rays/threads:" + std::to_string(threads)).c_str(),
          [o = m.options, threads](benchmark::State& s) { ScanBench(s, o, CastMode::kSingle, threads); })
          ->UseRealTime()
          ->MeasureProcessCPUTime()
          ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark((base + "/plain_rtcIntersect1_loop").c_str(),
                                 [o = m.options](benchmark::State& s) { PlainLoopBench(s, o); })
        ->UseRealTime()
        ->MeasureProcessCPUTime()
        ->Unit(benchmark::kMillisecond);
  }
  // Noise and dropouts cost (keyed draws per ray), vlp16 on two threads.
  SensorOptions noisy = Model("vlp16");
  noisy.noise_std_m = 0.02;
  noisy.dropout_prob = 0.01;
  benchmark::RegisterBenchmark("Lidar/vlp16_noise_dropout/packet16/threads:2",
                               [noisy](benchmark::State& s) { ScanBench(s, noisy, CastMode::kPacket16, 2); })
      ->UseRealTime()
      ->MeasureProcessCPUTime()
      ->Unit(benchmark::kMillisecond);
  // The mission's setting (world-frame points only) against the default above, on one thread and
  // on two.
  for (int threads : {1, 2})
    benchmark::RegisterBenchmark(("Lidar/vlp16/packet16_world_points_only/threads:" + std::to_string(threads)).c_str(),
                                 [threads](benchmark::State& s) {
                                   ScanBench(s, Model("vlp16"), CastMode::kPacket16, threads, {0, 0}, false);
                                 })
        ->UseRealTime()
        ->MeasureProcessCPUTime()
        ->Unit(benchmark::kMillisecond);
  // Coherence: the chosen tile (2 x 8 for vlp16) against one channel over 16 azimuths and a full
  // 16-channel column, two threads.
  for (const auto& [tr, tc] : {std::pair{1, 16}, std::pair{16, 1}})
    benchmark::RegisterBenchmark(
        ("Lidar/vlp16/packet16_tile" + std::to_string(tr) + "x" + std::to_string(tc) + "/threads:2").c_str(),
        [tr = tr, tc = tc](benchmark::State& s) {
          ScanBench(s, Model("vlp16"), CastMode::kPacket16, 2, {tr, tc});
        })
        ->UseRealTime()
        ->MeasureProcessCPUTime()
        ->Unit(benchmark::kMillisecond);
}

const bool kRegistered = (RegisterAll(), true);

}  // namespace
}  // namespace cb::sensor
