#include "sim/scenario.h"

#include <gtest/gtest.h>

#include <fstream>

#include "core/error.h"
#include "exploration/waypoint_planner.h"
#include "sim/results.h"
#include "sim_test_util.h"

namespace cb::sim {
namespace {

class ScenarioTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::FreshDir(::testing::UnitTest::GetInstance()->current_test_info()->name());
    world_ = testing::WriteRoomWorld(dir_, Vec3(0, 0, 0), Vec3(10, 10, 5), Vec3(5, 5, 2));
  }
  std::string Write(const std::string& body) {
    const auto p = dir_ / "s.yaml";
    std::ofstream(p) << "world: " << world_ << "\nplanner: {name: waypoints, waypoints: [[6, 5, 2]]}\n" << body;
    return p.string();
  }
  std::string ErrorOf(const std::string& body, const std::vector<std::string>& sets = {}) {
    try {
      LoadScenario(Write(body), sets);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
  std::filesystem::path dir_;
  std::string world_;
};

TEST_F(ScenarioTest, DefaultsAndOverrides) {
  const auto s = LoadScenario(Write("map: {resolution_m: 0.3}\n"), {"sensor.model=os1-64", "seed=7"});
  EXPECT_DOUBLE_EQ(s.scenario.map.resolution_m, 0.3);
  EXPECT_EQ(s.scenario.sensor.model, "os1-64");
  EXPECT_EQ(s.scenario.seed, 7u);
  EXPECT_DOUBLE_EQ(s.scenario.vehicle.max_speed_mps, 1.5);  // the paper's speed limit
  EXPECT_EQ(s.world_path.filename(), "room.yaml");
}

TEST_F(ScenarioTest, BadInputNamesFileKeyAndExpectation) {
  std::string e = ErrorOf("map: {resolutin_m: 0.3}\n");
  EXPECT_NE(e.find("s.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("map.resolutin_m"), std::string::npos) << e;
  e = ErrorOf("map: {resolution_m: 0}\n");
  EXPECT_NE(e.find("map.resolution_m"), std::string::npos) << e;
  EXPECT_NE(e.find("a number in (0"), std::string::npos) << e;
  e = ErrorOf("sensor: {max_range_m: -3}\n");
  EXPECT_NE(e.find("sensor.max_range_m"), std::string::npos) << e;
  e = ErrorOf("sensor: {model: custom, channels: 0}\n");
  EXPECT_NE(e.find("sensor."), std::string::npos) << e;
  e = ErrorOf("mission: {duration_s: fast}\n");
  EXPECT_NE(e.find("mission.duration_s"), std::string::npos) << e;
  EXPECT_NE(e.find("a number"), std::string::npos) << e;
  e = ErrorOf("", {"mission.checkpoints_s=[5000]"});
  EXPECT_NE(e.find("mission.checkpoints_s"), std::string::npos) << e;
  e = ErrorOf("", {"vehicle.radius=1"});
  EXPECT_NE(e.find("vehicle.radius"), std::string::npos) << e;
  e = ErrorOf("bogus_block: {}\n");
  EXPECT_NE(e.find("bogus_block"), std::string::npos) << e;
}

// Keys that were removed from the schema (D*+'s radius is vehicle.radius_m; the others were
// tuning of the loop and the search that changed no result or were never set) are refused like
// any unknown key, in the file and as --set, naming the file and the dotted key.
TEST_F(ScenarioTest, RemovedKeysAreRefusedAsUnknown) {
  for (const std::string key :
       {"path_planner.vehicle_radius_m", "path_planner.lazy_reset", "path_planner.restart_g_fraction",
        "path_planner.isolation_probe_cells", "timing.control_beside_map"}) {
    const std::string block = key.substr(0, key.find('.')), leaf = key.substr(key.find('.') + 1);
    for (const bool as_set : {false, true}) {
      const std::string e = as_set ? ErrorOf("", {key + "=0"}) : ErrorOf(block + ": {" + leaf + ": 0}\n");
      EXPECT_NE(e.find("s.yaml"), std::string::npos) << e;
      EXPECT_NE(e.find(key), std::string::npos) << e;
      EXPECT_NE(e.find("unknown key"), std::string::npos) << e;
    }
  }
  const std::string e = ErrorOf("controller: {nmpc: {algorithm: bobyqa}}\n");
  EXPECT_NE(e.find("controller.nmpc.algorithm"), std::string::npos) << e;
  EXPECT_NE(e.find("lbfgs"), std::string::npos) << e;
}

TEST_F(ScenarioTest, MissingWorldAndMissingScenario) {
  std::ofstream(dir_ / "w.yaml") << "world: nowhere/none.yaml\nplanner: {waypoints: [[1, 1, 1]]}\n";
  try {
    LoadScenario((dir_ / "w.yaml").string());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "world");
    EXPECT_NE(std::string(e.what()).find("nowhere/none.yaml"), std::string::npos);
  }
  EXPECT_THROW(LoadScenario((dir_ / "absent.yaml").string()), InputError);
  std::ofstream(dir_ / "broken.yaml") << "map: {resolution_m: [\n";
  try {
    LoadScenario((dir_ / "broken.yaml").string());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("line"), std::string::npos) << e.what();
  }
}

TEST_F(ScenarioTest, SweepBlockKeptRawAndConfigDiff) {
  const auto s = LoadScenario(Write("sweep: {map.resolution_m: [0.3, 0.5]}\n"), {"map.resolution_m=0.7"});
  ASSERT_TRUE(s.sweep.IsMap());
  EXPECT_EQ(s.sweep["map.resolution_m"].size(), 2u);
  const YAML::Node diff = ResolvedConfig(s.scenario, true);
  EXPECT_DOUBLE_EQ(diff["map"]["resolution_m"].as<double>(), 0.7);
  EXPECT_FALSE(diff["sensor"].IsDefined());
  // The full resolved config reads back to the same scenario.
  Scenario back;
  YamlReader::ReadInto(YAML::Load(ToYamlString(ResolvedConfig(s.scenario))), "resolved", "", back);
  EXPECT_DOUBLE_EQ(back.map.resolution_m, 0.7);
  EXPECT_EQ(back.planner.block<exploration::Waypoints>("waypoints").size(), 1u);
}

TEST(Results, TimeseriesRoundTripsAndHeaderStartsWithDesignColumns) {
  const std::string design =
      "t_s,explored_volume_m3,free_volume_m3,occupied_volume_m3,coverage,distance_m,speed_mps,"
      "yaw_rate_abs_rps,clearance_m,frontiers,sensor_ms,mapping_ms,planner_ms,control_ms,wall_s";
  TimeseriesRow r;
  r.t_s = 1;
  r.explored_volume_m3 = 0.1 + 0.2;  // not exactly representable in short decimal
  r.coverage = 1.0 / 3.0;
  r.frontiers = std::nan("");
  const std::string csv = FormatTimeseriesCsv({r, r});
  EXPECT_EQ(csv.rfind(design, 0), 0u);
  const auto dir = testing::FreshDir("results_roundtrip");
  std::ofstream(dir / "ts.csv") << csv;
  const auto rows = ReadTimeseriesCsv(dir / "ts.csv");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].explored_volume_m3, r.explored_volume_m3);  // exact round trip
  EXPECT_EQ(rows[1].coverage, r.coverage);
  EXPECT_TRUE(std::isnan(rows[1].frontiers));
  std::ofstream(dir / "bad.csv") << "t_s,coverage\n1,abc\n";
  EXPECT_THROW(ReadTimeseriesCsv(dir / "bad.csv"), InputError);
}

// Inputs the scenario and sweep fuzz targets found (tests/fuzz/regressions/): each is an
// InputError, not a hang or a crash (ctest's timeout is the limit for a hang).
TEST(FuzzRegressions, ScenarioInputsThrowInputError) {
  namespace fs = std::filesystem;
  const auto dir = testing::FreshDir("fuzz_regressions");
  size_t n = 0;
  for (const char* target : {"fuzz_scenario", "fuzz_sweep"}) {
    const fs::path inputs = fs::path(CAVEBENCH_SOURCE_DIR) / "tests/fuzz/regressions" / target;
    if (!fs::is_directory(inputs)) continue;
    for (const auto& e : fs::directory_iterator(inputs)) {
      ++n;
      const fs::path copy = dir / e.path().filename();
      fs::copy_file(e.path(), copy, fs::copy_options::overwrite_existing);
      EXPECT_THROW(LoadScenario(copy.string()), InputError) << e.path();
    }
  }
  EXPECT_GE(n, 2u) << "no regression inputs found under tests/fuzz/regressions";
}

}  // namespace
}  // namespace cb::sim
