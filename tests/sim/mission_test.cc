// End-to-end missions in a closed box room, where the right answers are known: the route the
// waypoints describe, the room's volume, where the walls are.
#include "sim/mission.h"

#include <gtest/gtest.h>

#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "planning/dstar_plus.h"
#include "sim/mission_setup.h"
#include "sim/results.h"
#include "sim_test_util.h"

namespace cb::sim {
namespace {

// Room [0,20]x[0,10]x[0,6]; start at (3,5,2).
struct RoomMission {
  std::filesystem::path dir;
  LoadedScenario scenario;
};

// `world_extra`: more keys of the world file (for example bounds larger than the room).
RoomMission MakeRoomMission(const std::string& name, const std::vector<std::string>& sets,
                            const std::string& world_extra = "") {
  RoomMission m;
  m.dir = testing::FreshDir(name);
  const std::string world = testing::WriteRoomWorld(m.dir, Vec3(0, 0, 0), Vec3(20, 10, 6), Vec3(3, 5, 2));
  if (!world_extra.empty()) std::ofstream(world, std::ios::app) << world_extra << "\n";
  std::ofstream(m.dir / "s.yaml") << "world: " << world << "\n"
                                  << "mission: {duration_s: 60, checkpoints_s: [10, 30]}\n"
                                  << "planner: {name: waypoints, waypoints: [[15, 5, 2], [15, 7, 3]]}\n";
  m.scenario = LoadScenario((m.dir / "s.yaml").string(), sets);
  return m;
}

RunSummary RunRoom(const RoomMission& m, const std::string& sub = "run") {
  RunOptions ro;
  ro.out_dir = m.dir / sub;
  ro.quiet = true;
  return RunMission(m.scenario, ro);
}

class RoomMissionTest : public ::testing::TestWithParam<std::string> {};

TEST_P(RoomMissionTest, FliesTheRouteHomeWithoutCollisionAndWritesItsFiles) {
  const RoomMission m = MakeRoomMission("route_" + GetParam(), {"controller.name=" + GetParam()});
  const RunSummary s = RunRoom(m);
  EXPECT_EQ(s.status, EndStatus::kCompleted) << s.status_reason;
  EXPECT_EQ(s.collisions, 0);
  // Oracle: the polyline start -> waypoints -> home. Flying it cannot be shorter, and with the
  // goal tolerance (1 m) at each of 3 goals it may be at most that much shorter per goal.
  const double route = (Vec3(15, 5, 2) - Vec3(3, 5, 2)).norm() + (Vec3(15, 7, 3) - Vec3(15, 5, 2)).norm() +
                       (Vec3(3, 5, 2) - Vec3(15, 7, 3)).norm();
  EXPECT_GT(s.distance_m, route - 3.0);
  EXPECT_LT(s.distance_m, route * 1.3);
  const nlohmann::json j = nlohmann::json::parse(ReadFile(m.dir / "run" / "summary.json"));
  for (const char* key : {"planner", "world", "seed", "voxel_res_m", "duration_s", "explored_volume_m3", "distance_m",
                          "coverage", "collisions", "min_clearance_m", "completed", "completion_time_s", "homed",
                          "real_time_factor", "checkpoints", "stage_times", "config", "provenance"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_TRUE(j["homed"].get<bool>());
  // Both checkpoints are reported; a mission that ended before one carries its final values there.
  ASSERT_EQ(j["checkpoints"].size(), 2u);
  EXPECT_DOUBLE_EQ(j["checkpoints"][1]["t_s"].get<double>(), 30.0);
  if (s.sim_time_s < 30.0) {
    EXPECT_FALSE(j["checkpoints"][1]["reached"].get<bool>());
    EXPECT_DOUBLE_EQ(j["checkpoints"][1]["explored_volume_m3"].get<double>(), s.explored_volume_m3);
  }
  EXPECT_GT(j["min_clearance_m"].get<double>(), m.scenario.scenario.vehicle.radius_m);
  // The room's free volume bounds the mapped free volume (the map cannot see outside the room;
  // voxels cut by a wall count whole, so allow one voxel layer around it).
  const double res = m.scenario.scenario.map.resolution_m;
  const double shell = (20 + 2 * res) * (10 + 2 * res) * (6 + 2 * res);
  EXPECT_LT(j["free_volume_m3"].get<double>(), shell);
  EXPECT_GT(s.coverage, 0.3);  // a 30 m VLP-16 in a 20 m room sees much of it in a minute
  EXPECT_LE(s.coverage, shell / (20.0 * 10.0 * 6.0));

  const auto rows = ReadTimeseriesCsv(m.dir / "run" / "timeseries.csv");
  ASSERT_GE(rows.size(), 5u);
  for (size_t i = 0; i + 1 < rows.size(); ++i) {
    EXPECT_NEAR(rows[i].t_s, static_cast<double>(i + 1), 1e-9);
    EXPECT_LE(rows[i].explored_volume_m3, rows[i + 1].explored_volume_m3 + 1e-9);  // never forgets
    EXPECT_NEAR(rows[i].explored_volume_m3, rows[i].free_volume_m3 + rows[i].occupied_volume_m3, 1e-6);
    EXPECT_LE(rows[i].speed_mps, m.scenario.scenario.vehicle.max_speed_mps * 1.15);
  }
}

INSTANTIATE_TEST_SUITE_P(Controllers, RoomMissionTest, ::testing::Values("pd", "nmpc"));

// The field of view handed to the planners, against the sensor models' specifications: the VLP-16
// spins all round with channels from -15 to +15 deg; the pinhole camera sees +-hfov/2 across and,
// with square pixels, atan(tan(hfov/2) h / w) at its top and bottom edge centres (corners reach
// a little less elevation per unit of depth but are farther off axis, so the extreme lies between;
// the bound below is the corner's, exact for a pinhole: atan(tan(v) / hypot(1, tan(h))) <= e <= v).
TEST(SensorFov, FromTheRayPatternOfEachModel) {
  sensor::SensorOptions lidar;
  lidar.model = "vlp16";
  const exploration::SensorFov v = SensorFovOf(sensor::MakeLidarPattern(lidar.Resolved()));
  EXPECT_NEAR(v.min_elevation_rad, DegToRad(-15.0), 1e-6);
  EXPECT_NEAR(v.max_elevation_rad, DegToRad(15.0), 1e-6);
  EXPECT_EQ(v.half_azimuth_rad, kPi);
  EXPECT_TRUE(v.Contains(Vec3(-1, 0, -0.2), 0.0));   // behind, 11 deg down
  EXPECT_FALSE(v.Contains(Vec3(1, 0, -0.3), 0.0));   // ahead, 16.7 deg down
  EXPECT_FALSE(v.Contains(Vec3(0, 0.5, 0.5), 1.0));  // 45 deg up

  sensor::SensorOptions cam;
  cam.model = "depth-camera";
  const sensor::SensorOptions rc = cam.Resolved();
  const exploration::SensorFov c = SensorFovOf(sensor::MakeDepthCameraPattern(rc));
  const double th = std::tan(DegToRad(rc.horizontal_fov_deg / 2));
  const double tv = th * rc.height_px / rc.width_px;
  EXPECT_LT(c.half_azimuth_rad, DegToRad(rc.horizontal_fov_deg / 2));
  EXPECT_GT(c.half_azimuth_rad, DegToRad(rc.horizontal_fov_deg / 2) - DegToRad(1.0));
  EXPECT_LE(c.max_elevation_rad, std::atan(tv) + 1e-6);
  EXPECT_GE(c.max_elevation_rad, std::atan(tv / std::hypot(1.0, th)) - DegToRad(1.0));
  EXPECT_NEAR(c.min_elevation_rad, -c.max_elevation_rad, 1e-6);
  EXPECT_TRUE(c.Contains(Vec3(std::cos(0.5), std::sin(0.5), 0), 0.0));   // 29 deg left
  EXPECT_FALSE(c.Contains(Vec3(std::cos(0.5), std::sin(0.5), 0), kPi));  // heading the other way
  EXPECT_FALSE(c.Contains(Vec3(-1, 0, 0), 0.0));
}

TEST(RoomMission, UnreachableWaypointIsSkippedAndTheMissionEndsHome) {
  // (25, 5, 2) lies inside the world's bounds but beyond the room's wall at x = 20: D*+ finds no
  // path once the wall is mapped.
  const RoomMission m =
      MakeRoomMission("unreachable", {"controller.name=pd", "planner.waypoints=[[25, 5, 2], [10, 5, 2]]"},
                      "bounds: {min: [0, 0, 0], max: [30, 10, 6]}");
  const RunSummary s = RunRoom(m);
  EXPECT_EQ(s.collisions, 0);
  const nlohmann::json j = nlohmann::json::parse(ReadFile(m.dir / "run" / "summary.json"));
  EXPECT_GE(j["unreachable_goals"].get<int>(), 1);
  EXPECT_EQ(j["status"], "completed") << j["status_reason"];
}

// A mission whose first path is the way home: REF's time budget in a mission too short to
// explore sends it home at once. The home is the mission start from the first step (left to
// D*+'s first Plan(), this mission would have no home and end "no path home").
TEST(RoomMission, HomingFromTheStartIsHomedAtOnce) {
  const RoomMission m =
      MakeRoomMission("home_first", {"planner.name=ref-paper", "mission.duration_s=5", "mission.checkpoints_s=[5]"});
  const RunSummary s = RunRoom(m);
  EXPECT_EQ(s.status, EndStatus::kCompleted) << s.status_reason;
  const nlohmann::json j = nlohmann::json::parse(ReadFile(m.dir / "run" / "summary.json"));
  EXPECT_TRUE(j["homed"].get<bool>()) << j["status_reason"];
  EXPECT_EQ(j["unreachable_goals"].get<int>(), 0) << j["status_reason"];
}

// The main thread's wait for the map update is part of the wall time in the pipeline, and there is
// none in the serial loop (the update runs in line there, inside the scan step). Its parts by join
// site (the next scan, planning calls, path plans, elsewhere) are not negative and add up to it.
TEST(RoomMission, MapWaitIsWithinTheWallTimeAndOnlyInThePipeline) {
  for (const bool pipeline : {true, false}) {
    const RoomMission m = MakeRoomMission(pipeline ? "map_wait_pipe" : "map_wait_serial",
                                          {std::string("timing.map_pipeline=") + (pipeline ? "true" : "false"),
                                           "mission.duration_s=10", "mission.checkpoints_s=[10]"});
    RunRoom(m);
    const nlohmann::json j = nlohmann::json::parse(ReadFile(m.dir / "run" / "summary.json"));
    const double wait = j["stage_times"]["map_wait_s"].get<double>();
    double parts = 0.0;
    for (const char* site : {"scan", "planning", "path_planning", "other"}) {
      const double w = j["stage_times"][std::string("map_wait_") + site + "_s"].get<double>();
      EXPECT_GE(w, 0.0) << site;
      parts += w;
    }
    EXPECT_NEAR(parts, wait, 1e-9 * std::max(1.0, wait));
    if (pipeline) {
      EXPECT_GT(j["stage_times"]["map_wait_scan_s"].get<double>(), 0.0);  // most scans' updates are joined there
      EXPECT_GT(wait, 0.0);  // every scan's update is joined, waited for or not
      EXPECT_LT(wait, j["wall_time_s"].get<double>());
    } else {
      EXPECT_EQ(wait, 0.0);
    }
  }
}

// With timing.map_pipeline a log row's map columns are filled once the update of the row's last
// scan is finished (the row falls while it still runs beside the flight). Oracle: the serial loop,
// which integrates each scan within its step and fills every row at once. On this route the
// controller never has a map point within reach (the room's walls are over 2 m away), so both
// loops fly the same trajectory (checked first) and must then log the same rows: a row filled a
// scan early or late, or with another row's stage of the map, shows as a difference. The second
// case has a scan every 4 s and a planning call every 10 s, so that two rows fall beside one
// update (the first must not be left unfilled).
TEST(RoomMission, PipelinedRowsAreTheSerialLoopsOnTheSameFlight) {
  const std::vector<std::vector<std::string>> cases = {{}, {"sensor.rate_hz=0.25", "planner.replan_period_s=10"}};
  for (size_t c = 0; c < cases.size(); ++c) {
    std::string files[2][2];
    for (const bool pipeline : {true, false}) {
      std::vector<std::string> sets = cases[c];
      sets.push_back(std::string("timing.map_pipeline=") + (pipeline ? "true" : "false"));
      sets.push_back("outputs.wall_clock_columns=false");
      const RoomMission m =
          MakeRoomMission(std::string(pipeline ? "rows_pipe_" : "rows_serial_") + std::to_string(c), sets);
      const RunSummary s = RunRoom(m);
      EXPECT_EQ(s.status, EndStatus::kCompleted) << s.status_reason;
      files[pipeline][0] = ReadFile(m.dir / "run" / "trajectory.csv");
      files[pipeline][1] = ReadFile(m.dir / "run" / "timeseries.csv");
    }
    ASSERT_EQ(files[0][0], files[1][0]) << "case " << c << ": the loops flew differently, the rows cannot be compared";
    EXPECT_GT(files[1][1].size(), 1000u) << "case " << c;
    EXPECT_EQ(files[0][1], files[1][1]) << "case " << c;
  }
}

TEST(RoomMission, AVehicleThatCannotBrakeInTimeCollides) {
  // The PD controller brakes along sqrt(2 * 0.6 m/s^2 * d); with its tilt limited to 0.02 rad the
  // vehicle decelerates at about g * tan(0.02) + drag, some 0.35 m/s^2 at 1.5 m/s, so it overshoots
  // a goal 1 m from the wall x = 20 by more than the 0.6 m between the body and the wall there.
  const RoomMission m = MakeRoomMission(
      "collision", {"controller.name=pd", "vehicle.max_tilt_rad=0.02", "planner.waypoints=[[19, 5, 2]]"});
  const RunSummary s = RunRoom(m);
  EXPECT_EQ(s.status, EndStatus::kCollision) << s.status_reason;
  EXPECT_GE(s.collisions, 1);
  const nlohmann::json j = nlohmann::json::parse(ReadFile(m.dir / "run" / "summary.json"));
  EXPECT_EQ(j["status"], "collision");
  EXPECT_FALSE(j["completed"].get<bool>());
  EXPECT_LT(j["min_clearance_m"].get<double>(), 0.4);
  EXPECT_GT(s.sim_time_s, 2.0);  // in flight, not at the start
}

// D*+ keeps the vehicle's own body clear: its radius is vehicle.radius_m, not a key of its own.
TEST(RoomMission, ThePathPlannersBodyRadiusIsTheVehicles) {
  for (const double r : {0.25, 0.4, 0.9}) {
    const RoomMission m = MakeRoomMission("radius", {"vehicle.radius_m=" + std::to_string(r)});
    StageTimes st;
    const MissionComponents c = BuildMission(m.scenario, &st);
    EXPECT_EQ(c.path_planner->options().vehicle_radius_m, r);
  }
}

// outputs.save_map: the final map lands in the run directory in the asked format, OctoMap reads it
// back, and its known leaves clipped to the room hold the summary's final explored volume.
TEST(RoomMission, SaveMapWritesTheFinalMapInBothFormats) {
  for (const std::string format : {"bt", "ot"}) {
    const RoomMission m =
        MakeRoomMission("save_map_" + format, {"controller.name=pd", "mission.duration_s=8", "mission.checkpoints_s=[]",
                                               "outputs.save_map=true", "outputs.map_format=" + format});
    const RunSummary s = RunRoom(m);
    const std::filesystem::path file = m.dir / "run" / ("map." + format);
    ASSERT_TRUE(std::filesystem::exists(file)) << file;
    std::unique_ptr<octomap::OcTree> tree;
    if (format == "bt") {
      tree = std::make_unique<octomap::OcTree>(0.1);
      ASSERT_TRUE(tree->readBinary(file.string()));
    } else {
      tree.reset(dynamic_cast<octomap::OcTree*>(octomap::AbstractOcTree::read(file.string())));
      ASSERT_NE(tree, nullptr);
    }
    EXPECT_DOUBLE_EQ(tree->getResolution(), m.scenario.scenario.map.resolution_m);
    double known = 0;
    for (auto it = tree->begin_leafs(), end = tree->end_leafs(); it != end; ++it) {
      const double h = 0.5 * it.getSize();
      const octomap::point3d c = it.getCoordinate();
      const double lo[3] = {0, 0, 0}, hi[3] = {20, 10, 6};
      double v = 1;
      for (int a = 0; a < 3; ++a)
        v *= std::max(0.0, std::min<double>(c(a) + h, hi[a]) - std::max<double>(c(a) - h, lo[a]));
      known += v;
    }
    EXPECT_GT(known, 100.0);
    EXPECT_NEAR(known, s.explored_volume_m3, 1e-5 * s.explored_volume_m3) << format;  // float leaf centres
  }
}

TEST(RoomMission, SameSeedSameResultsDifferentNoiseSeedDifferent) {
  // outputs.wall_clock_columns=false leaves the measured times out of timeseries.csv, so the files
  // themselves must be byte-identical: nothing is stripped before comparing.
  const std::vector<std::string> sets = {"controller.name=pd", "sensor.noise_std_m=0.03", "mission.duration_s=15",
                                         "mission.checkpoints_s=[10]", "outputs.wall_clock_columns=false"};
  const RoomMission a = MakeRoomMission("determinism", sets);
  RunRoom(a, "a");
  RunRoom(a, "b");
  auto seeded = sets;
  seeded.push_back("seed=2");
  const RoomMission c = MakeRoomMission("determinism_seed2", seeded);
  RunRoom(c, "c");
  const std::string ts_a = ReadFile(a.dir / "a" / "timeseries.csv");
  EXPECT_EQ(ts_a, ReadFile(a.dir / "b" / "timeseries.csv"));
  EXPECT_EQ(ReadFile(a.dir / "a" / "trajectory.csv"), ReadFile(a.dir / "b" / "trajectory.csv"));
  // Another noise seed: other scans, another map, so other volumes (the columns compared are all
  // simulated ones: the wall-clock ones are empty in both).
  EXPECT_NE(ts_a, ReadFile(c.dir / "c" / "timeseries.csv"));
  // The files hold rows and the wall-clock columns are there, empty.
  const auto rows = ReadTimeseriesCsv(a.dir / "a" / "timeseries.csv");
  ASSERT_GE(rows.size(), 10u);
  for (const auto& r : rows) {
    EXPECT_TRUE(std::isnan(r.sensor_ms) && std::isnan(r.mapping_ms) && std::isnan(r.planner_ms) &&
                std::isnan(r.control_ms) && std::isnan(r.wall_s));
    EXPECT_FALSE(std::isnan(r.explored_volume_m3));
  }
  EXPECT_NE(ts_a.substr(0, ts_a.find('\n')).find("sensor_ms,mapping_ms,planner_ms,control_ms,wall_s"),
            std::string::npos);
}

TEST(Timeseries, WithoutWallClockColumnsOnlyThoseFieldsAreEmpty) {
  TimeseriesRow r;
  r.t_s = 1;
  r.explored_volume_m3 = 2.5;
  r.sensor_ms = 3.25;
  r.mapping_ms = 4;
  r.planner_ms = 5;
  r.control_ms = 6;
  r.wall_s = 7;
  r.coverage_known = 0.5;
  // Oracle: the same row with NaN (written empty) in the five wall-clock columns.
  TimeseriesRow blank = r;
  blank.sensor_ms = blank.mapping_ms = blank.planner_ms = blank.control_ms = blank.wall_s = std::nan("");
  EXPECT_EQ(FormatTimeseriesCsv({r}, false), FormatTimeseriesCsv({blank}, true));
  EXPECT_NE(FormatTimeseriesCsv({r}, false), FormatTimeseriesCsv({r}, true));
  EXPECT_EQ(TimeseriesWallClockColumns(),
            (std::vector<std::string>{"sensor_ms", "mapping_ms", "planner_ms", "control_ms", "wall_s"}));
}

TEST(RoomMission, WallClockColumnsAreMeasuredByDefault) {
  const RoomMission m =
      MakeRoomMission("wall_clock_default", {"controller.name=pd", "mission.duration_s=5", "mission.checkpoints_s=[]"});
  RunRoom(m);
  const auto rows = ReadTimeseriesCsv(m.dir / "run" / "timeseries.csv");
  ASSERT_GE(rows.size(), 3u);
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_GE(rows[i].sensor_ms, 0.0);  // NaN (an empty field) fails these
    EXPECT_GE(rows[i].mapping_ms, 0.0);
    EXPECT_GE(rows[i].planner_ms, 0.0);
    EXPECT_GE(rows[i].control_ms, 0.0);
    EXPECT_GT(rows[i].wall_s, 0.0);
    if (i > 0) {
      EXPECT_GE(rows[i].wall_s, rows[i - 1].wall_s);  // elapsed wall time never decreases
    }
  }
}

}  // namespace
}  // namespace cb::sim

namespace cb::sim {
namespace {

TEST(RoomMission, ClosedRoomSeenFromEverywhereHasCoverageNearOne) {
  // An 8 x 8 x 4 m room, visited at two heights in all four corners: every interior voxel is crossed
  // by some ray, so the mapped free volume approaches the ground-truth reachable volume.
  const auto dir = testing::FreshDir("coverage");
  const std::string world = testing::WriteRoomWorld(dir, Vec3(0, 0, 0), Vec3(8, 8, 4), Vec3(4, 4, 2));
  std::ofstream(dir / "s.yaml")
      << "world: " << world << "\n"
      << "mission: {duration_s: 120, checkpoints_s: []}\n"
      << "controller: {name: pd}\n"
      << "planner: {name: waypoints, goal_tolerance_m: 0.5, waypoints: [[1.5, 1.5, 1], [6.5, 1.5, 1], "
         "[6.5, 6.5, 1], [1.5, 6.5, 1], [1.5, 6.5, 3], [6.5, 6.5, 3], [6.5, 1.5, 3], [1.5, 1.5, 3]]}\n"
      << "vehicle: {radius_m: 0.3}\n"
      << "path_planner: {risk_voxels: 0}\n";
  const LoadedScenario s = LoadScenario((dir / "s.yaml").string());
  RunOptions ro;
  ro.out_dir = dir / "run";
  ro.quiet = true;
  const RunSummary r = RunMission(s, ro);
  EXPECT_EQ(r.collisions, 0);
  EXPECT_EQ(r.status, EndStatus::kCompleted) << r.status_reason;
  const nlohmann::json j = nlohmann::json::parse(ReadFile(dir / "run" / "summary.json"));
  // Every reachable voxel of the truth is known to the map.
  EXPECT_GT(j["coverage_known"].get<double>(), 0.97);
  EXPECT_LE(j["coverage_known"].get<double>(), 1.0);
  // Mapped free volume over true free volume: below 1 by at most the wall layer (the voxels holding
  // the walls' surface are occupied in the map): the interior shrunk by one voxel per face.
  const double res = s.scenario.map.resolution_m;
  const double inner = (8 - 2 * res) * (8 - 2 * res) * (4 - 2 * res) / (8.0 * 8.0 * 4.0);
  EXPECT_GT(r.coverage, inner * 0.97);
  EXPECT_LT(r.coverage, 1.0 + 1e-9);
}

}  // namespace
}  // namespace cb::sim
