// Scaling benchmark: the cost per scan of each stage of a map update (and of the planning calls)
// in the paper-scale cave and in the large mine for the same scans, in one run, so that growth
// with the world's size is a ratio on one machine at one load.
//
// The scans: the recorded REF mission of apps/bench/data/paper_cave_ref_paper_600s.csv (see
// exploration_bench.cc for how it was recorded), cast with Embree in worlds/paper_cave.yaml with
// the mission's sensor and seed. Each scan is fed, in turn, to two sets of stages built by
// BuildMission from apps/bench/data/paper_cave_ref_paper.yaml (0.5 m, ref-paper, the recording's
// mission): one for worlds/paper_cave.yaml and one
// with `world` set to worlds/large_mine.yaml. The large mine's bounds (530 x 270 x 30 m) contain
// the paper cave's (150 x 100 x 30 m), so every voxel a scan changes lies in both; the two sets
// differ only in what is sized by the world: the tracked bounds of the map, the bounds of the
// mission's D*+, the ground truth the coverage tally reads, and a second D*+ whose window is set
// to the world's bounds (path_planner.initial_window_*), as the window of a mission that has
// explored the whole world would be. The planning calls of both sets are given the paper cave's
// bounds: the bounds decide which candidates count (a frontier or a gain voxel outside them does
// not), so with each world's own bounds the two sets would decide differently and a call's cost
// would measure another decision, not the same search in a larger world. Any difference per scan
// is growth with the world's size. The order of the two sets alternates from scan to scan, so a
// drift in the machine's speed falls on both.
//
// The stages, in MapStage::Update's order, run one after another (no parallel stages):
//   integrate    OccupancyMap::Integrate (crop, voxel filter, ray casting into the octree)
//   surface      SurfaceVolume::Add
//   coverage     the ground-truth tally of the voxels the scan made known or changed (a voxel the
//                world's ground truth calls reachable also reads the map's state, so this row
//                follows each world's count of reachable lookups too; the table's header gives them)
//   obstacles    NearbyOccupied (the controller's obstacle points)
//   frontiers    REF's OnMapUpdate (the incremental safe-frontier set)
//   path_map     DStarPlus::UpdateMap, the window grown with the map (the mission's D*+)
//   path_map_bounds  DStarPlus::UpdateMap with the window over the world's bounds; its first call
//                (the first read of the map into that window) is reported apart, in the table's
//                header line with the grid's memory
//   ref_plan     REF's planning call, every 10th scan (1 Hz, the replan period), each a fresh
//                selection (goal_reached set, as on arrival)
//   mb_plan      mbplanner's planning call on the same map, every 10th scan, each a new tree
// Rows: BM_ScaleReplay/<stage>: counters paper_ms and mine_ms (mean per call), ratio (mine over
// paper), first_ms / last_ms (mean over the first and the last tenth of the replay, the large
// mine's) and calls. The table is printed too. CAVEBENCH_BENCH_GROWTH_S sets the replay's length
// (300 s by default; the recording holds 600 s).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "poses.h"
#include "core/timer.h"
#include "exploration/planner_registry.h"
#include "mapping/obstacle_points.h"
#include "mapping/occupancy_map.h"
#include "planning/dstar_plus.h"
#include "sim/mission_setup.h"
#include "sim/scenario.h"

namespace {

using namespace cb;

enum Stage { kIntegrate, kSurface, kCoverage, kObstacles, kFrontiers, kPathMap, kPathMapBounds, kRefPlan, kMbPlan };
constexpr int kStages = 9;
const char* const kStageNames[kStages] = {"integrate", "surface",         "coverage", "obstacles", "frontiers",
                                          "path_map",  "path_map_bounds", "ref_plan", "mb_plan"};
constexpr int kPlanEvery = 10;

using bench::PoseRow;

// Wall time per stage: the total, the call count, and the totals over the first and last tenth.
struct StageClock {
  double total_s = 0, first_s = 0, last_s = 0;
  int64_t calls = 0, first_calls = 0, last_calls = 0;
  void Add(double s, int tenth) {
    total_s += s;
    ++calls;
    if (tenth == 0) first_s += s, ++first_calls;
    if (tenth == 9) last_s += s, ++last_calls;
  }
  static double Ms(double s, int64_t n) { return n > 0 ? 1e3 * s / static_cast<double>(n) : 0.0; }
};

// The stages of one world.
struct Rig {
  sim::LoadedScenario loaded;
  sim::StageTimes setup;
  sim::MissionComponents c;
  std::unique_ptr<mapping::OccupancyMap> map;
  mapping::SurfaceVolume surface{0.5};
  std::unique_ptr<planning::DStarPlus> bounded;  // window over the world's bounds
  std::unique_ptr<exploration::ExplorationPlanner> mbplanner;
  std::vector<octomap::OcTreeKey> keys;
  int64_t known_reachable = 0, free_reachable = 0, lookups = 0;
  double bounded_first_s = 0;
  bool bounded_built = false;
  StageClock clock[kStages];

  explicit Rig(const std::vector<std::string>& overrides) {
    const std::string src = CAVEBENCH_SOURCE_DIR;
    loaded = sim::LoadScenario(src + "/apps/bench/data/paper_cave_ref_paper.yaml", overrides);
    c = sim::BuildMission(loaded, &setup);
    const sim::Scenario& sc = loaded.scenario;
    map = std::make_unique<mapping::OccupancyMap>(sc.map);
    map->SetTrackedBounds(c.world.bounds);
    planning::DStarPlusOptions bo = sc.path_planner;
    bo.initial_window_min_m = c.world.bounds.min;
    bo.initial_window_max_m = c.world.bounds.max;
    bounded = std::make_unique<planning::DStarPlus>(bo);
    exploration::PlannerOptions mo = sc.planner;
    mo.name = "mbplanner";
    exploration::PlannerContext context;
    context.seed = 7;
    context.sensor_fov = c.sensor_fov;
    context.sensor_max_range_m = sc.sensor.max_range_m;
    mbplanner = exploration::MakePlanner(mo, context);
  }

  template <class F>
  void Time(Stage s, int tenth, F&& f) {
    Stopwatch w;
    f();
    clock[s].Add(w.ElapsedSeconds(), tenth);
  }

  // One scan through every stage; the planning calls on every kPlanEvery-th scan.
  void Feed(const PointScan& scan, const vehicle::State& state, double t, uint64_t index, int tenth, const Vec3& home,
            const Aabb& plan_bounds) {
    const mapping::ChangeSet* ch = nullptr;
    Time(kIntegrate, tenth, [&] { ch = &map->Integrate(scan); });
    Time(kSurface, tenth, [&] { surface.Add(scan); });
    lookups += static_cast<int64_t>(ch->newly_known.size() + ch->state_changed.size());
    Time(kCoverage, tenth, [&] {
      for (const auto& key : ch->newly_known)
        if (c.truth.At(map->Center(key)) == world::GroundTruth::kReachable) {
          ++known_reachable;
          if (map->State(key) == mapping::VoxelState::kFree) ++free_reachable;
        }
      for (const auto& key : ch->state_changed)
        if (c.truth.At(map->Center(key)) == world::GroundTruth::kReachable)
          free_reachable += map->State(key) == mapping::VoxelState::kFree ? 1 : -1;
    });
    Time(kObstacles, tenth, [&] { benchmark::DoNotOptimize(mapping::NearbyOccupied(*map, state.p, 3.0).size()); });
    Time(kFrontiers, tenth, [&] { c.planner->OnMapUpdate(*map, *ch, state); });
    keys.clear();
    keys.insert(keys.end(), ch->newly_known.begin(), ch->newly_known.end());
    keys.insert(keys.end(), ch->state_changed.begin(), ch->state_changed.end());
    Time(kPathMap, tenth, [&] { c.path_planner->UpdateMap(map->tree(), keys); });
    if (!bounded_built) {
      Stopwatch w;
      bounded->UpdateMap(map->tree(), keys);
      bounded_first_s = w.ElapsedSeconds();
      bounded_built = true;
    } else {
      Time(kPathMapBounds, tenth, [&] { bounded->UpdateMap(map->tree(), keys); });
    }
    if (index % kPlanEvery != 0) return;
    exploration::PlannerInput in;
    in.t_s = t;
    in.state = state;
    in.home = home;
    in.bounds = plan_bounds;
    in.map = map.get();
    in.time_left_s = 1e6;
    in.return_home = false;
    // Every call decides afresh (as on arriving at a goal): the recorded poses are REF's, not the
    // planners' own, so a kept goal would make a call's cost depend on when each planner last
    // happened to choose, not on the map it searches.
    in.goal_reached = true;
    Time(kRefPlan, tenth, [&] { benchmark::DoNotOptimize(c.planner->Plan(in).goal); });
    Time(kMbPlan, tenth, [&] { benchmark::DoNotOptimize(mbplanner->Plan(in).goal); });
  }
};

struct Replay {
  std::unique_ptr<Rig> paper, mine;
  double growth_s = 300.0;
  size_t scans = 0;

  Replay() {
    const std::string src = CAVEBENCH_SOURCE_DIR;
    paper = std::make_unique<Rig>(std::vector<std::string>{});
    mine = std::make_unique<Rig>(std::vector<std::string>{"world=" + src + "/worlds/large_mine.yaml"});
    if (const char* e = std::getenv("CAVEBENCH_BENCH_GROWTH_S")) growth_s = std::atof(e);
    std::vector<PoseRow> poses =
        bench::ReadPoses(src + "/apps/bench/data/paper_cave_ref_paper_600s.csv", "scale_bench");
    poses.erase(std::remove_if(poses.begin(), poses.end(), [&](const PoseRow& r) { return r.t_s > growth_s - 0.05; }),
                poses.end());
    scans = poses.size();
    PointScan scan;
    const Vec3 home = paper->c.initial.p;
    for (size_t i = 0; i < poses.size(); ++i) {
      const PoseRow& r = poses[i];
      vehicle::State state;
      state.p = Vec3(r.x, r.y, r.z);
      state.roll = r.roll;
      state.pitch = r.pitch;
      state.yaw = r.yaw;
      Iso3 T = Iso3::Identity();
      T.linear() = RotationRPY(r.roll, r.pitch, r.yaw);
      T.translation() = state.p;
      paper->c.sensor->ScanInto(T, r.t_s, i, &scan);
      const int tenth = static_cast<int>(10 * i / poses.size());
      Rig* order[2] = {paper.get(), mine.get()};
      if (i % 2 == 1) std::swap(order[0], order[1]);
      for (Rig* rig : order) rig->Feed(scan, state, r.t_s, i, tenth, home, paper->c.world.bounds);
    }
  }
};

Replay& Get() {
  static Replay r;
  return r;
}

void PrintTable(const Replay& r) {
  std::printf("\nscale replay: %zu scans (%.0f s) of the paper-cave REF mission at 0.5 m\n", r.scans, r.growth_s);
  std::printf("  ground truth: paper %.1f MB in %.2f s, large mine %.1f MB in %.2f s\n",
              r.paper->c.truth.cells.bytes() / 1e6, r.paper->setup.ground_truth, r.mine->c.truth.cells.bytes() / 1e6,
              r.mine->setup.ground_truth);
  // The tally reads the map's state only for voxels the world's ground truth calls reachable, so
  // its cost follows each world's share of reachable lookups, not only the lookups' cost.
  std::printf("  coverage tally: %lld lookups; reachable in the paper cave %lld, in the large mine %lld\n",
              static_cast<long long>(r.paper->lookups), static_cast<long long>(r.paper->known_reachable),
              static_cast<long long>(r.mine->known_reachable));
  std::printf(
      "  D*+ window over the bounds: paper %zu cells (%.0f MB, built in %.2f s), mine %zu cells (%.0f MB, %.2f s)\n",
      r.paper->bounded->num_cells(), r.paper->bounded->GridBytes() / 1e6, r.paper->bounded_first_s,
      r.mine->bounded->num_cells(), r.mine->bounded->GridBytes() / 1e6, r.mine->bounded_first_s);
  std::printf("  %-16s %12s %12s %8s %14s %14s\n", "stage (per call)", "paper ms", "mine ms", "ratio", "mine first ms",
              "mine last ms");
  for (int s = 0; s < kStages; ++s) {
    const StageClock &p = r.paper->clock[s], &m = r.mine->clock[s];
    const double pm = StageClock::Ms(p.total_s, p.calls), mm = StageClock::Ms(m.total_s, m.calls);
    std::printf("  %-16s %12.4f %12.4f %8.2f %14.4f %14.4f\n", kStageNames[s], pm, mm, pm > 0 ? mm / pm : 0.0,
                StageClock::Ms(m.first_s, m.first_calls), StageClock::Ms(m.last_s, m.last_calls));
  }
}

void BM_ScaleReplay(benchmark::State& state) {
  const int s = static_cast<int>(state.range(0));
  Replay& r = Get();
  for (auto _ : state) benchmark::DoNotOptimize(r.scans);
  const StageClock &p = r.paper->clock[s], &m = r.mine->clock[s];
  const double pm = StageClock::Ms(p.total_s, p.calls), mm = StageClock::Ms(m.total_s, m.calls);
  state.SetLabel(kStageNames[s]);
  state.counters["paper_ms"] = pm;
  state.counters["mine_ms"] = mm;
  state.counters["ratio"] = pm > 0 ? mm / pm : 0.0;
  state.counters["first_ms"] = StageClock::Ms(m.first_s, m.first_calls);
  state.counters["last_ms"] = StageClock::Ms(m.last_s, m.last_calls);
  state.counters["calls"] = static_cast<double>(m.calls);
  if (s == kStages - 1) PrintTable(r);
}
BENCHMARK(BM_ScaleReplay)->DenseRange(0, kStages - 1)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace
