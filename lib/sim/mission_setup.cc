#include "sim/mission_setup.h"

#include "core/log.h"
#include "core/rng.h"
#include "core/timer.h"
#include "exploration/planner_registry.h"
#include "sim/mission.h"

namespace cb::sim {

MissionComponents BuildMission(const LoadedScenario& loaded, StageTimes* st) {
  const Scenario& sc = loaded.scenario;
  // The map cannot say where in a voxel its rock lies. Under path_planner.clearance_from = cell
  // D*+ keeps a body clear of whole voxels (box to box): every cell beside an occupied voxel is
  // impassable whatever the radius, so a body smaller than half a voxel is held as far from the
  // rock as one of half a voxel. Under centre, a body at a cell's centre beside rock clears the
  // rock voxel's face by half a voxel less the radius, which is all the margin the path has there.
  const double half_voxel = 0.5 * sc.map.resolution_m;
  if (sc.vehicle.radius_m < half_voxel && sc.path_planner.clearance_from == "cell")
    CB_WARN(loaded.file << ": vehicle.radius_m " << sc.vehicle.radius_m << " m is less than half of map.resolution_m "
                        << sc.map.resolution_m << " m: the path planner blocks every cell beside an occupied voxel, "
                        << "so a passage needs three free voxels (" << 3.0 * sc.map.resolution_m
                        << " m) between its walls however small the body (path_planner.clearance_from: centre "
                        << "opens the cells whose centre clears the rock)");
  if (sc.vehicle.radius_m < half_voxel && sc.path_planner.clearance_from == "centre")
    CB_WARN(loaded.file << ": vehicle.radius_m " << sc.vehicle.radius_m << " m is less than half of map.resolution_m "
                        << sc.map.resolution_m << " m and path_planner.clearance_from is centre: a path beside an "
                        << "occupied voxel clears its face by " << half_voxel - sc.vehicle.radius_m
                        << " m at the cell centres, and a tracking error or a diagonal segment larger than that "
                        << "touches the rock");
  MissionComponents c;
  Stopwatch setup_watch;
  c.world = world::LoadWorld(loaded.world_path.string());
  c.scene = std::make_unique<world::EmbreeScene>(c.world.mesh);
  c.sensor = sensor::MakeSensor(sc.sensor, *c.scene, DeriveSeed(sc.seed, kSensorStream));
  c.sensor->set_sensor_frame_points(false);  // the loop reads world-frame points only
  c.controller = control::MakeController(sc.controller, sc.vehicle);
  c.sensor_fov = SensorFovOf(c.sensor->pattern());
  exploration::PlannerContext context;
  context.seed = DeriveSeed(sc.seed, kPlannerStream);  // sampling planners (mbplanner)
  context.sensor_fov = c.sensor_fov;
  context.sensor_max_range_m = sc.sensor.max_range_m;
  context.scenario_file = loaded.file;
  c.planner = exploration::MakePlanner(sc.planner, context);
  // D*+ keeps the vehicle's own body clear of mapped rock (its radius is not a key of its own), and
  // paths inside the world's bounds: cells outside them are impassable (open worlds, whose free
  // space the bounds close).
  planning::DStarPlusOptions path_options = sc.path_planner;
  path_options.vehicle_radius_m = sc.vehicle.radius_m;
  path_options.bounds = c.world.bounds;
  c.path_planner = std::make_unique<planning::DStarPlus>(path_options);
  c.initial.p = c.world.start.position();
  c.initial.yaw = c.world.start.yaw;
  // Home is the mission start, set here: left to D*+'s first Plan(), a mission whose first path
  // is the way home (REF's time budget in a short mission) would have no home.
  c.path_planner->SetHome(c.initial.p);
  // The vehicle options are checked here (Quadrotor throws on inconsistent thrust limits), before
  // the ground truth is computed.
  vehicle::Quadrotor check(sc.vehicle, c.initial);
  st->setup = setup_watch.ElapsedSeconds();

  Stopwatch gt_watch;
  c.truth = world::ComputeGroundTruth(c.world, *c.scene, sc.map.resolution_m);
  st->ground_truth = gt_watch.ElapsedSeconds();
  return c;
}

}  // namespace cb::sim
