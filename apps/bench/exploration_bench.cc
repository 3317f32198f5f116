// REF micro-benchmarks: the per-scan cost of the frontier update and the next-best-frontier
// (NBF) selection after 600 s of map growth at 0.5 m in the paper-scale cave, REF's incremental
// frontier set against the plain alternative, the whole-map pass (the paper's Algorithm 1
// regenerates F from the whole octree at every update), in the same run, on the same map.
//
// The map: a recorded REF mission replayed with the Embree LiDAR. apps/bench/data/
// paper_cave_ref_paper_600s.csv holds the 10 Hz poses (t_s,x,y,z,roll,pitch,yaw) of
//   build/cavebench run apps/bench/data/paper_cave_ref_paper.yaml --set mission.duration_s=600
//       --set mission.return_home=false --set outputs.snapshots_s=[] --set outputs.save_map=false --out DIR
// (ref-paper on worlds/paper_cave.yaml, VLP-16, 30 m range, no noise, map 0.5 m, insertion 10 m; its
// trajectory.csv at the scan times, columns cut to the pose), recorded at commit 54e8fb3, when
// planner.ref.forget_seen was false, so that REF flies the whole 600 s (with forget_seen it
// declares the explored part finished early). The fixture scans at each pose with that
// sensor (seeded as the mission seeds it), integrates the scan and feeds the change set to a
// ref-paper planner, scan by scan, as the mission loop does: deterministic, and the map the mission
// built. Building it costs 6000 scans of raycasting and integration (minutes);
// CAVEBENCH_BENCH_GROWTH_S shortens the growth for a quick look (the rows say so in growth_s).
//
// The timed scans (arg busiest): 0, the last kTail scans of the replay; 1, the kTail scans of the
// whole replay that changed the most voxels (the map grows most in the first 150 s, so the last
// scans change few voxels; the busiest ones are the worst case of the incremental update).
// Re-applying a scan's change set to the final map re-tests exactly the voxels that scan touched,
// against the current states, so an iteration costs what a scan of that size costs and leaves the
// set equal to the whole-map set (counter oracle_equal, checked after the replay). Iterations cycle
// over the kTail scans, with the vehicle state and time of each.
//
// Rows (time per scan):
//   BM_FrontierUpdate/incremental   RefPlanner::OnMapUpdate (FrontierSet::Update and the cleaning)
//   BM_FrontierUpdate/whole_map     FrontierSet::WholeMap(map, options, safe_only = true)
//   BM_NbfSelect/incremental        RefPlanner::Select over the incremental set
//   BM_NbfSelect/whole_map          RefPlanner::SelectFrom over the whole-map list
//   BM_UpdateAndSelect/incremental  both, per scan: what REF costs per scan
//   BM_UpdateAndSelect/whole_map    both, per scan, the whole-map way (the paper's Algorithm 1
//                                   regenerates F from the whole octree at every update)
// Counters: F, SF (set sizes), C, L, G (candidates, local, global of the last selection), changed
// (voxels per timed scan, mean), known_voxels (explored volume / voxel volume), growth_s,
// oracle_equal.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "poses.h"
#include "core/rng.h"
#include "exploration/frontiers.h"
#include "exploration/ref_planner.h"
#include "mapping/occupancy_map.h"
#include "sensor/sensor.h"
#include "sim/scenario.h"
#include "world/embree_scene.h"
#include "world/world.h"

namespace {

using namespace cb;

constexpr int kTail = 50;
// The mission loop's sensor stream id (lib/sim/mission_setup.h, kSensorStream).
constexpr uint64_t kSensorStream = 1;

using bench::PoseRow;

// One timed scan: its change set, and the vehicle state and time at it.
struct TimedScan {
  mapping::ChangeSet changes;
  vehicle::State state;
  double t_s = 0;
};

struct Replay {
  sim::LoadedScenario scenario;
  world::World world;
  std::unique_ptr<world::EmbreeScene> scene;
  std::unique_ptr<mapping::OccupancyMap> map;
  std::unique_ptr<exploration::RefPlanner> planner;
  exploration::FrontierOptions frontier_options;
  std::vector<TimedScan> last;     // the last kTail scans of the replay
  std::vector<TimedScan> busiest;  // the kTail scans of the replay that changed the most voxels
  double growth_s = 0;
  bool oracle_equal = false;

  Replay() {
    const std::string src = CAVEBENCH_SOURCE_DIR;
    scenario = sim::LoadScenario(src + "/apps/bench/data/paper_cave_ref_paper.yaml");
    const sim::Scenario& sc = scenario.scenario;
    world = world::LoadWorld(scenario.world_path.string());
    scene = std::make_unique<world::EmbreeScene>(world.mesh);
    auto sensor = sensor::MakeSensor(sc.sensor, *scene, DeriveSeed(sc.seed, kSensorStream));
    map = std::make_unique<mapping::OccupancyMap>(sc.map);
    map->SetTrackedBounds(world.bounds);
    planner = std::make_unique<exploration::RefPlanner>("ref-paper", sc.planner.block<exploration::RefOptions>("ref"),
                                                        sc.planner.goal_tolerance_m);
    frontier_options = planner->frontiers().options();

    const std::vector<PoseRow> poses =
        bench::ReadPoses(src + "/apps/bench/data/paper_cave_ref_paper_600s.csv", "exploration_bench");
    growth_s = 600.0;
    if (const char* e = std::getenv("CAVEBENCH_BENCH_GROWTH_S")) growth_s = std::atof(e);
    PointScan scan;
    uint64_t index = 0;
    auto smaller = [](const TimedScan& a, const TimedScan& b) { return a.changes.size() > b.changes.size(); };
    for (const PoseRow& r : poses) {
      if (r.t_s > growth_s - 0.05) break;
      TimedScan ts;
      ts.state.p = Vec3(r.x, r.y, r.z);
      ts.state.roll = r.roll;
      ts.state.pitch = r.pitch;
      ts.state.yaw = r.yaw;
      ts.t_s = r.t_s;
      Iso3 T = Iso3::Identity();
      T.linear() = RotationRPY(r.roll, r.pitch, r.yaw);
      T.translation() = ts.state.p;
      sensor->ScanInto(T, r.t_s, index++, &scan);
      const mapping::ChangeSet& ch = map->Integrate(scan);
      planner->OnMapUpdate(*map, ch, ts.state);
      ts.changes = ch;
      last.push_back(ts);
      if (last.size() > static_cast<size_t>(kTail)) last.erase(last.begin());
      // A min-heap on the change-set size keeps the kTail largest.
      busiest.push_back(std::move(ts));
      std::push_heap(busiest.begin(), busiest.end(), smaller);
      if (busiest.size() > static_cast<size_t>(kTail)) {
        std::pop_heap(busiest.begin(), busiest.end(), smaller);
        busiest.pop_back();
      }
    }
    oracle_equal =
        planner->frontiers().SafeFrontiers() == exploration::FrontierSet::WholeMap(*map, frontier_options, true);
  }
};

Replay& Get() {
  static Replay r;
  return r;
}

void Counters(benchmark::State& state, const Replay& r, const std::vector<TimedScan>& scans,
              const exploration::SelectionStats* st) {
  state.counters["F"] = static_cast<double>(r.planner->frontiers().num_frontiers());
  state.counters["SF"] = static_cast<double>(r.planner->frontiers().num_safe());
  if (st != nullptr) {
    state.counters["C"] = static_cast<double>(st->candidates);
    state.counters["L"] = static_cast<double>(st->local);
    state.counters["G"] = static_cast<double>(st->global);
  }
  double changed = 0;
  for (const TimedScan& t : scans) changed += static_cast<double>(t.changes.size());
  state.counters["changed"] = scans.empty() ? 0.0 : changed / static_cast<double>(scans.size());
  state.counters["known_voxels"] =
      static_cast<double>(r.map->TrackedVolumes().explored_volume_m3 / std::pow(r.map->options().resolution_m, 3));
  state.counters["growth_s"] = r.growth_s;
  state.counters["oracle_equal"] = r.oracle_equal ? 1.0 : 0.0;
}

const std::vector<TimedScan>& Scans(const Replay& r, const benchmark::State& state) {
  return state.range(0) == 0 ? r.last : r.busiest;
}

void BM_FrontierUpdate_Incremental(benchmark::State& state) {
  Replay& r = Get();
  const auto& scans = Scans(r, state);
  size_t i = 0;
  for (auto _ : state) {
    r.planner->OnMapUpdate(*r.map, scans[i].changes, scans[i].state);
    benchmark::DoNotOptimize(r.planner->frontiers().num_safe());
    i = (i + 1) % scans.size();
  }
  Counters(state, r, scans, nullptr);
}

void BM_FrontierUpdate_WholeMap(benchmark::State& state) {
  Replay& r = Get();
  for (auto _ : state) {
    std::vector<uint64_t> sf = exploration::FrontierSet::WholeMap(*r.map, r.frontier_options, true);
    benchmark::DoNotOptimize(sf.data());
  }
  Counters(state, r, Scans(r, state), nullptr);
}

void BM_NbfSelect_Incremental(benchmark::State& state) {
  Replay& r = Get();
  const auto& scans = Scans(r, state);
  size_t i = 0;
  exploration::SelectionStats st;
  for (auto _ : state) {
    st = r.planner->Select(*r.map, scans[i].state, r.world.bounds, scans[i].t_s);
    benchmark::DoNotOptimize(st.chosen.key);
    i = (i + 1) % scans.size();
  }
  Counters(state, r, scans, &st);
}

void BM_NbfSelect_WholeMap(benchmark::State& state) {
  Replay& r = Get();
  const auto& scans = Scans(r, state);
  const std::vector<uint64_t> sf = exploration::FrontierSet::WholeMap(*r.map, r.frontier_options, true);
  size_t i = 0;
  exploration::SelectionStats st;
  for (auto _ : state) {
    st = r.planner->SelectFrom(*r.map, sf, scans[i].state, r.world.bounds, scans[i].t_s);
    benchmark::DoNotOptimize(st.chosen.key);
    i = (i + 1) % scans.size();
  }
  Counters(state, r, scans, &st);
}

void BM_UpdateAndSelect_Incremental(benchmark::State& state) {
  Replay& r = Get();
  const auto& scans = Scans(r, state);
  size_t i = 0;
  exploration::SelectionStats st;
  for (auto _ : state) {
    r.planner->OnMapUpdate(*r.map, scans[i].changes, scans[i].state);
    st = r.planner->Select(*r.map, scans[i].state, r.world.bounds, scans[i].t_s);
    benchmark::DoNotOptimize(st.chosen.key);
    i = (i + 1) % scans.size();
  }
  Counters(state, r, scans, &st);
}

void BM_UpdateAndSelect_WholeMap(benchmark::State& state) {
  Replay& r = Get();
  const auto& scans = Scans(r, state);
  size_t i = 0;
  exploration::SelectionStats st;
  for (auto _ : state) {
    const std::vector<uint64_t> sf = exploration::FrontierSet::WholeMap(*r.map, r.frontier_options, true);
    st = r.planner->SelectFrom(*r.map, sf, scans[i].state, r.world.bounds, scans[i].t_s);
    benchmark::DoNotOptimize(st.chosen.key);
    i = (i + 1) % scans.size();
  }
  Counters(state, r, scans, &st);
}

// Arg 0: the last kTail scans; 1: the kTail busiest scans of the run, re-applied to the final map.
#define CB_EXPL_BENCH(fn, name) \
  BENCHMARK(fn)->Name(name)->ArgName("busiest")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)
CB_EXPL_BENCH(BM_FrontierUpdate_Incremental, "BM_FrontierUpdate/incremental");
CB_EXPL_BENCH(BM_FrontierUpdate_WholeMap, "BM_FrontierUpdate/whole_map");
CB_EXPL_BENCH(BM_NbfSelect_Incremental, "BM_NbfSelect/incremental");
CB_EXPL_BENCH(BM_NbfSelect_WholeMap, "BM_NbfSelect/whole_map");
CB_EXPL_BENCH(BM_UpdateAndSelect_Incremental, "BM_UpdateAndSelect/incremental");
CB_EXPL_BENCH(BM_UpdateAndSelect_WholeMap, "BM_UpdateAndSelect/whole_map");

}  // namespace
