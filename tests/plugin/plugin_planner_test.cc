// The plugin adapter against the map it adapts: what a plugin is given (its setup, the scan's
// changed voxels, the map's answers) is compared with the OccupancyMap queried directly, and its
// answers are checked as the mission would take them (a goal exactly on the bounds is inside, a
// NaN or an option the plugin refuses is an InputError naming the plugin and the key). The probe
// plugin (probe_plugin.cc) reports what it received.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "core/error.h"
#include "exploration/planner_registry.h"
#include "exploration/plugin_planner.h"
#include "mapping/analytic_scan.h"
#include "mapping/occupancy_map.h"

namespace cb::exploration {
namespace {

Iso3 At(const Vec3& p) {
  Iso3 T = Iso3::Identity();
  T.translation() = p;
  return T;
}

// A box room scanned once from inside: some voxels known free, the walls occupied.
void ScanRoom(mapping::OccupancyMap& map) {
  mapping::analytic::LidarPattern pat;
  pat.channels = 16;
  pat.min_elevation_deg = -60.0;
  pat.max_elevation_deg = 60.0;
  pat.azimuth_steps = 90;
  pat.max_range_m = 30.0;
  const Aabb room{Vec3(-3, -2, -1.5), Vec3(4, 3, 2.5)};
  map.Integrate(mapping::analytic::ScanBox(room, At(Vec3(0.2, 0.3, 0.1)), mapping::analytic::RayDirections(pat),
                                           pat.max_range_m));
}

PluginOptions Probe(const std::string& options) {
  PluginOptions o;
  o.path = PROBE_PLUGIN_PATH;
  o.options.text = options;
  return o;
}

TEST(PluginPlanner, GivesThePluginItsSetupTheScanChangesAndTheMap) {
  mapping::MapOptions mo;
  mo.resolution_m = 0.5;
  mapping::OccupancyMap map(mo);
  ScanRoom(map);
  const mapping::ChangeSet& changes = map.last_changes();
  ASSERT_GT(changes.newly_known.size(), 10u);

  PlannerContext context;
  context.seed = 4242;
  context.sensor_max_range_m = 30.0;
  context.sensor_fov.half_azimuth_rad = 1.25;
  auto planner = MakePluginPlanner(Probe("{step: 0.5, list: [1, 2], nested: {a: b}}"), context);
  EXPECT_EQ(planner->name(), "probe");

  vehicle::State s;
  s.p = Vec3(0.2, 0.3, 0.1);
  planner->OnMapUpdate(map, changes, s);
  // The changes, in the ChangeSet's order (newly known first), at the map's centres.
  std::vector<Vec3> expected;
  int occupied = 0, free = 0;
  for (const auto* list : {&changes.newly_known, &changes.state_changed})
    for (const octomap::OcTreeKey& k : *list) {
      expected.push_back(map.Center(k));
      (map.State(k) == mapping::VoxelState::kOccupied ? occupied : free) += 1;
    }
  ASSERT_GT(occupied, 0);
  ASSERT_GT(free, 0);
  EXPECT_EQ(planner->num_frontiers(), expected.size());
  const std::vector<Vec3> got = planner->FrontierPositions();
  ASSERT_EQ(got.size(), expected.size());
  for (size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i], expected[i]) << i;

  PlannerInput in;
  in.t_s = 7.5;
  in.state = s;
  in.map = &map;
  in.bounds = Aabb{Vec3(-10, -10, -10), Vec3(10, 10, 10)};
  in.time_left_s = 52.5;
  const Decision d = planner->Plan(in);
  EXPECT_EQ(d.kind, Decision::Kind::kGoal);
  EXPECT_EQ(d.goal, Vec3(0.7, 0.3, 0.1));
  EXPECT_EQ(d.frontiers, expected.size());
  const octomap::OcTreeKey first = changes.newly_known.front();
  const Vec3 c = map.Center(first);
  char map_part[256];
  std::snprintf(map_part, sizeof map_part, " first_state=%d key_state=%d key_same=1 center_back=%.6f,%.6f,%.6f res=0.5",
                static_cast<int>(map.State(c)), static_cast<int>(map.State(first)), c.x(), c.y(), c.z());
  const std::string want = "seed=4242 range=30 half_azimuth=1.25 t=7.5 left=52.5 occupied=" + std::to_string(occupied) +
                           " free=" + std::to_string(free) + " opts=list=[1, 2];nested={a: b};step=0.5;" + map_part;
  EXPECT_EQ(d.reason, want);
}

TEST(PluginPlanner, AGoalOnTheBoundsIsInsideANanGoalIsAnError) {
  PlannerInput in;
  in.state.p = Vec3(9, 0, 0);
  in.bounds = Aabb{Vec3(-10, -10, -10), Vec3(10, 10, 10)};
  auto edge = MakePluginPlanner(Probe("{step: 1}"), {});
  EXPECT_EQ(edge->Plan(in).goal, Vec3(10, 0, 0));
  auto beyond = MakePluginPlanner(Probe("{step: 1.5}"), {});
  try {
    beyond->Plan(in);
    FAIL() << "a goal outside the bounds was taken";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("planner plugin 'probe'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("(10.5, 0, 0), outside the exploration bounds"), std::string::npos)
        << e.what();
  }
  auto nan = MakePluginPlanner(Probe("{goal: nan}"), {});
  EXPECT_THROW(nan->Plan(in), InputError);
}

TEST(PluginPlanner, ARefusedOptionNamesTheScenarioTheKeyAndThePlugin) {
  PlannerContext context;
  context.scenario_file = "dir/scenario.yaml";
  try {
    MakePluginPlanner(Probe("{bad: 1}"), context);
    FAIL() << "the refused option was taken";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "dir/scenario.yaml");
    EXPECT_EQ(e.key(), "planner.plugin.options.bad");
    EXPECT_EQ(e.message(), std::string("planner plugin 'probe' (") + PROBE_PLUGIN_PATH + "): this option is refused");
  }
}

TEST(PluginPlanner, RelativePathsAreTakenFromTheScenarioDirectory) {
  EXPECT_EQ(ResolvePluginPath("lib/x.so", "/a/b/s.yaml"), "/a/b/lib/x.so");
  EXPECT_EQ(ResolvePluginPath("../x.so", "/a/b/s.yaml"), "/a/x.so");
  EXPECT_EQ(ResolvePluginPath("/abs/x.so", "/a/b/s.yaml"), "/abs/x.so");
  PlannerContext context;
  context.scenario_file = "/nonexistent-dir/s.yaml";
  PluginOptions o;
  o.path = "libmine.so";
  try {
    MakePluginPlanner(o, context);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "planner.plugin.path");
    EXPECT_NE(e.message().find("/nonexistent-dir/libmine.so': no such file"), std::string::npos) << e.what();
  }
}

TEST(PluginPlanner, IsRegisteredWithItsOptionBlock) {
  ASSERT_NE(PlannerRegistry::Global().Find("plugin"), nullptr);
  PlannerOptions o;
  o.name = "plugin";
  o.mutable_block<PluginOptions>("plugin") = Probe("{step: 2}");
  auto p = MakePlanner(o, {});
  EXPECT_EQ(p->name(), "probe");
}

}  // namespace
}  // namespace cb::exploration
