// End to end, every exploration planner on the smoke world (scenarios/smoke_ref.yaml: the small
// generated cave, 90 s, LiDAR, OctoMap, D*+, NMPC): no collision, the body never closer to the mesh
// than its radius (the clearance is measured against the mesh, not the map), the mission ends
// in a stated way that is not a failure, and the planner really explored: the known volume grows
// well beyond what the first scans saw from the start, and the vehicle flew. A mission that says
// it homed ends where it started (checked on the trajectory, not on the summary's own flag).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "core/atomic_file.h"
#include "sim/mission.h"
#include "sim/scenario.h"
#include "sim_test_util.h"

namespace cb::sim {
namespace {

/// Rows of a CSV file with a header, as numbers, keyed by column name.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  size_t Col(const std::string& name) const {
    for (size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return i;
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
};

Csv ReadCsv(const std::filesystem::path& p) {
  Csv c;
  std::ifstream in(p);
  std::string line;
  std::getline(in, line);
  std::stringstream hs(line);
  for (std::string f; std::getline(hs, f, ',');) c.header.push_back(f);
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    std::vector<double> row;
    for (std::string f; std::getline(ls, f, ',');) row.push_back(f.empty() ? NAN : std::stod(f));
    c.rows.push_back(std::move(row));
  }
  return c;
}

class PlannerOnSmokeWorld : public ::testing::TestWithParam<std::string> {};

TEST_P(PlannerOnSmokeWorld, ExploresWithoutCollisionAndEndsCleanly) {
  const std::string planner = GetParam();
  const auto dir = testing::FreshDir("smoke_" + planner);
  const LoadedScenario s =
      LoadScenario(std::string(CAVEBENCH_SOURCE_DIR) + "/scenarios/smoke_ref.yaml", {"planner.name=" + planner});
  RunOptions ro;
  ro.out_dir = dir;
  ro.quiet = true;
  const RunSummary r = RunMission(s, ro);
  const double radius = s.scenario.vehicle.radius_m;

  EXPECT_EQ(r.collisions, 0) << r.status_reason;
  EXPECT_NE(r.status, EndStatus::kCollision) << r.status_reason;
  EXPECT_NE(r.status, EndStatus::kStuck) << r.status_reason;
  EXPECT_GE(r.json.at("min_clearance_m").get<double>(), radius);

  const Csv ts = ReadCsv(dir / "timeseries.csv");
  ASSERT_GE(ts.rows.size(), 3u);
  const size_t vol = ts.Col("explored_volume_m3"), clr = ts.Col("clearance_m");
  // What the first second of scans saw from (near) the start, against the end of the run.
  const double first = ts.rows.front()[vol];
  const double last = ts.rows.back()[vol];
  EXPECT_GT(first, 0.0);
  EXPECT_GT(last, 1.5 * first) << "the planner did not explore beyond the start's view";
  EXPECT_NEAR(last, r.explored_volume_m3, 1e-6);
  for (const auto& row : ts.rows) EXPECT_GE(row[clr], radius) << "t=" << row[0];
  EXPECT_GT(r.distance_m, 15.0);

  if (r.json.at("homed").get<bool>()) {
    const Csv tr = ReadCsv(dir / "trajectory.csv");
    ASSERT_GE(tr.rows.size(), 2u);
    const size_t x = tr.Col("x");
    const auto& a = tr.rows.front();
    const auto& b = tr.rows.back();
    const double d = std::hypot(a[x] - b[x], a[x + 1] - b[x + 1], a[x + 2] - b[x + 2]);
    EXPECT_LT(d, 2.0) << "says homed but ended " << d << " m from the start";
  }
}

// Every exploration planner. mbplanner's zig-zag climbs are the hard case here: floor rock below the
// vehicle can lie in unknown or mis-cleared voxels, and the mission's known_space_only body check
// stops a path before the body reaches unknown space above or below.
INSTANTIATE_TEST_SUITE_P(AllExplorationPlanners, PlannerOnSmokeWorld,
                         ::testing::Values("ref-paper", "ref-code", "nearest-frontier", "rapid-frontier", "mbplanner"),
                         [](const auto& param_info) {
                           std::string n = param_info.param;
                           for (char& c : n)
                             if (c == '-') c = '_';
                           return n;
                         });

// timing.parallel_stages runs a scan step's independent parts side by side (the map update beside
// the surface tally; then frontiers, the path planner's grid and the obstacle query). Oracle: the
// same mission with every part run one after another. The simulated results must be the same
// bytes (the wall-clock columns are left out of the files), for a frontier planner (REF, whose
// frontier update is one of the parallel parts) and the sampling planner.
TEST(ParallelStages, SameFilesAsTheSerialLoop) {
  for (const std::string planner : {"ref-paper", "mbplanner"}) {
    std::string files[2][2];
    for (int parallel = 0; parallel < 2; ++parallel) {
      const auto dir = testing::FreshDir("parallel_stages_" + planner + std::to_string(parallel));
      const LoadedScenario s = LoadScenario(
          std::string(CAVEBENCH_SOURCE_DIR) + "/scenarios/smoke_ref.yaml",
          {"planner.name=" + planner, "mission.duration_s=30", "mission.checkpoints_s=[30]",
           "outputs.wall_clock_columns=false", std::string("timing.parallel_stages=") + (parallel ? "true" : "false"),
           "timing.map_pipeline=false"});  // the serial loop
      RunOptions ro;
      ro.out_dir = dir;
      ro.quiet = true;
      const RunSummary r = RunMission(s, ro);
      EXPECT_GT(r.distance_m, 5.0) << planner;
      files[parallel][0] = ReadFile(dir / "timeseries.csv");
      files[parallel][1] = ReadFile(dir / "trajectory.csv");
    }
    EXPECT_EQ(files[0][0], files[1][0]) << planner << ": timeseries.csv";
    EXPECT_EQ(files[0][1], files[1][1]) << planner << ": trajectory.csv";
    EXPECT_GT(files[0][0].size(), 1000u);
  }
}

// timing.map_pipeline runs a scan's map update beside the flight until the loop next reads the
// map, so how long the update takes (the machine, its load, the thread schedule) must not show in
// the results. Oracle: the same mission with each update run in line at its scan
// (parallel_stages false), which finishes it at the same points of the loop: the files must be the
// same bytes. A race between the update and the flight (the scan buffer, the vehicle state, the
// frontier count) would show as a difference here, under ASan as well. And the pipeline is not a
// no-op: its flight differs from the serial loop's, and it does not trade safety for speed (the
// controller sees each scan's returns at once): no collision, for REF and the sampling planner.
TEST(MapPipeline, SameFilesWhetherTheUpdateRunsBesideOrInLine) {
  for (const std::string planner : {"ref-paper", "mbplanner"}) {
    std::string files[3][2];
    for (int mode = 0; mode < 3; ++mode) {  // serial loop; pipeline in line; pipeline beside
      const auto dir = testing::FreshDir("map_pipeline_" + planner + std::to_string(mode));
      const LoadedScenario s = LoadScenario(
          std::string(CAVEBENCH_SOURCE_DIR) + "/scenarios/smoke_ref.yaml",
          {"planner.name=" + planner, "mission.duration_s=30", "mission.checkpoints_s=[30]",
           "outputs.wall_clock_columns=false", std::string("timing.map_pipeline=") + (mode > 0 ? "true" : "false"),
           std::string("timing.parallel_stages=") + (mode == 2 ? "true" : "false")});
      RunOptions ro;
      ro.out_dir = dir;
      ro.quiet = true;
      const RunSummary r = RunMission(s, ro);
      EXPECT_GT(r.distance_m, 5.0) << planner << " mode " << mode;
      EXPECT_EQ(r.collisions, 0) << planner << " mode " << mode;
      files[mode][0] = ReadFile(dir / "timeseries.csv");
      files[mode][1] = ReadFile(dir / "trajectory.csv");
    }
    EXPECT_EQ(files[1][0], files[2][0]) << planner << ": timeseries.csv";
    EXPECT_EQ(files[1][1], files[2][1]) << planner << ": trajectory.csv";
    EXPECT_GT(files[1][0].size(), 1000u);
    EXPECT_NE(files[0][1], files[1][1]) << planner << ": the pipeline flew as the serial loop";
  }
}

// mission.blind_repeat_m: once a goal has been given up at an edge of the known space after the
// vehicle waited there blind_timeout_s, it never waits within blind_repeat_m of that edge again for
// another exploration goal; such goals are given up at once. Oracle: the geometry of the give-ups
// (summary.json blind_stop_events) checked against each other and against the flown trajectory,
// not against counts the mission reports. On the smoke world ref-code (the authors'-code preset)
// hands out goal after goal beyond one edge; with the rule off (0) the same mission waits there
// more than once, so the world discriminates.
TEST(BlindRepeats, NoSecondWaitAtAnEdgeWhereAGoalWasGivenUp) {
  for (const double repeat_m : {1.0, 0.0}) {
    const auto dir = testing::FreshDir("blind_repeats_" + std::to_string(repeat_m > 0));
    const LoadedScenario s =
        LoadScenario(std::string(CAVEBENCH_SOURCE_DIR) + "/scenarios/smoke_ref.yaml",
                     {"planner.name=ref-code", "mission.blind_repeat_m=" + std::to_string(repeat_m),
                      // The goals that keep ref-code waiting at one blind edge here are frontiers
                      // over an unseen floor. With unseen_surfaces (the default) the mission flies
                      // such goals to a cell clear of the floor instead, and the vehicle never
                      // waits at the same edge twice even with the rule off (both checks below
                      // failed so): without it, it does.
                      "path_planner.unseen_surfaces=false",
                      // ref-code with the project's view-limited cleaning and whole-map frontier
                      // set: with the code's every-direction cleaning and frontier list (the
                      // preset) this world hands out too few goals to reach that edge twice.
                      "planner.ref.seen_in_fov=true", "planner.ref.new_frontiers_beyond_r=false"});
    RunOptions ro;
    ro.out_dir = dir;
    ro.quiet = true;
    const RunSummary r = RunMission(s, ro);
    EXPECT_EQ(r.collisions, 0);
    const Csv traj = ReadCsv(dir / "trajectory.csv");
    const size_t ct = traj.Col("t_s"), cx = traj.Col("x"), cy = traj.Col("y"), cz = traj.Col("z");
    auto position_at = [&](double t) {  // the trajectory row nearest t (10 Hz rows)
      size_t best = 0;
      for (size_t i = 0; i < traj.rows.size(); ++i)
        if (std::abs(traj.rows[i][ct] - t) < std::abs(traj.rows[best][ct] - t)) best = i;
      return Vec3(traj.rows[best][cx], traj.rows[best][cy], traj.rows[best][cz]);
    };
    std::vector<Vec3> waits;  // edges given up at after a wait (exploration goals)
    int repeats = 0, close_waits = 0;
    for (const auto& e : r.json.at("blind_stop_events")) {
      const Vec3 edge(e.at("edge")[0].get<double>(), e.at("edge")[1].get<double>(), e.at("edge")[2].get<double>());
      const double t = e.at("t_s").get<double>();
      if (e.at("homing").get<bool>()) continue;
      double nearest = std::numeric_limits<double>::infinity();
      for (const Vec3& w : waits) nearest = std::min(nearest, (w - edge).norm());
      if (e.at("repeat").get<bool>()) {
        ++repeats;
        EXPECT_LE(nearest, repeat_m + 1e-9)
            << "a goal given up at once at t=" << t << " s, away from every earlier wait";
      } else {
        // It waited there: within 1 m of the edge (the wait's condition), give or take a row's flight.
        EXPECT_LT((position_at(t) - edge).norm(), 1.0 + 0.1) << "t=" << t;
        if (nearest <= 1.0) ++close_waits;
        if (repeat_m > 0) {
          EXPECT_GT(nearest, repeat_m) << "waited again at t=" << t << " s at an edge given up before";
        }
        waits.push_back(edge);
      }
    }
    EXPECT_EQ(r.json.at("blind_repeats").get<int>(), repeats);
    if (repeat_m > 0) {
      EXPECT_GT(repeats, 0) << "the rule never engaged: the test world does not exercise it";
    } else {
      EXPECT_EQ(repeats, 0);
      EXPECT_GT(close_waits, 0) << "without the rule no wait repeats an edge: the test world does not discriminate";
    }
  }
}

}  // namespace
}  // namespace cb::sim
