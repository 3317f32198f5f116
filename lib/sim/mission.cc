#include "sim/mission.h"

#include <embree3/rtcore.h>
#include <octomap/octomap.h>
#include <tbb/parallel_invoke.h>
#include <tbb/task_group.h>

#include <Eigen/Core>
#include <cmath>
#include <algorithm>
#include <cstdio>
#include <limits>
#include <sys/resource.h>

#include "control/controller.h"
#include "control/polyline.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"
#include "core/rng.h"
#include "core/timer.h"
#include "exploration/planner.h"
#include "mapping/occupancy_map.h"
#include "mapping/voxel_walk.h"
#include "planning/dstar_plus.h"
#include "sensor/sensor.h"
#include "sim/results.h"
#include "sim/trail.h"
#include "vehicle/collision.h"
#include "vehicle/quadrotor.h"
#include "world/embree_scene.h"
#include "world/ground_truth.h"
#include "world/world.h"

namespace cb::sim {

const char* ToString(EndStatus s) {
  switch (s) {
    case EndStatus::kCompleted: return "completed";
    case EndStatus::kTimeLimit: return "time_limit";
    case EndStatus::kStuck: return "stuck";
    case EndStatus::kCollision: return "collision";
    case EndStatus::kInterrupted: return "interrupted";
  }
  return "unknown";
}

namespace {

// Sub-stream ids for DeriveSeed: each consumer of randomness gets its own stream of the run seed.
constexpr uint64_t kSensorStream = 1;
constexpr uint64_t kPlannerStream = 2;

// Logged clearance saturates here (m): beyond it the exact value does not matter to anyone.
constexpr double kClearanceCapM = 10.0;
constexpr int kRetraceTries = 200;      // distinct trail cells tried when leaving a pocket
constexpr double kRetraceDoneM = 0.75;  // a retrace is done this close to its last breadcrumb
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Obstacle points handed to the controller: occupied voxel centres in a cube of this half-edge
// around the vehicle (m). Larger than any APF influence radius plus a control period of travel.
constexpr double kObstacleHalfEdgeM = 3.0;
// How far ahead along its path the vehicle re-checks, after each scan, that its climb does not
// enter an unknown voxel beside mapped rock (more than the stopping distance at 1.5 m/s).
constexpr double kRecheckHorizonM = 4.0;
// The vehicle's own climb is checked this far ahead in time (s), when it climbs or descends faster
// than kMinClimbMps (m/s) and steeper than the sensor's vertical field of view.
constexpr double kClimbLookaheadS = 0.5;
constexpr double kMinClimbMps = 0.2;
// A goal in a cell the path planner keeps clear is moved to the nearest passable cell within this
// distance (m): two cells at 0.5 m, enough to step off an unseen floor's cell and its clearance.
constexpr double kGoalShiftM = 1.5;

int StepsPer(double period_s, double dt_s) {
  return std::max(1, static_cast<int>(std::lround(period_s / dt_s)));
}

std::vector<Vec3> NearbyOccupied(const mapping::OccupancyMap& map, const Vec3& p) {
  std::vector<Vec3> out;
  const auto& tree = map.tree();
  const octomap::point3d lo(static_cast<float>(p.x() - kObstacleHalfEdgeM),
                            static_cast<float>(p.y() - kObstacleHalfEdgeM),
                            static_cast<float>(p.z() - kObstacleHalfEdgeM));
  const octomap::point3d hi(static_cast<float>(p.x() + kObstacleHalfEdgeM),
                            static_cast<float>(p.y() + kObstacleHalfEdgeM),
                            static_cast<float>(p.z() + kObstacleHalfEdgeM));
  for (auto it = tree.begin_leafs_bbx(lo, hi), end = tree.end_leafs_bbx(); it != end; ++it)
    if (tree.isNodeOccupied(*it)) out.emplace_back(it.getX(), it.getY(), it.getZ());
  return out;
}

// timing.map_pipeline: the controller sees a scan's returns before the map has them. The voxels
// of the scan's returns within kObstacleHalfEdgeM of p, each once (sorted codes), keyed as the map
// keys them (voxel::KeyOf is OctoMap's coordToKeyChecked of the float point; tests/mapping
// VoxelWalk.KeyOfIsOctomapsCoordToKeyChecked). Reads only the scan, so the pipeline runs it before
// it joins the pending map update: on the main thread it fills part of what was a wait.
void ScanObstacleCodes(const PointScan& scan, const Vec3& p, double resolution_m, std::vector<uint64_t>* codes) {
  codes->clear();
  const double inv_res = 1.0 / resolution_m;  // OctoMap's resolution_factor
  const size_t n = std::min(scan.points_world.size(), scan.hit.size());
  uint64_t last = ~uint64_t{0};  // neighbouring returns of a ring mostly share a voxel
  for (size_t i = 0; i < n; ++i) {
    if (scan.hit[i] != PointScan::kReturn) continue;
    const Vec3f& q = scan.points_world[i];
    // The box test in double, as the map's key: a NaN coordinate fails it.
    if (!(std::abs(static_cast<double>(q.x()) - p.x()) <= kObstacleHalfEdgeM &&
          std::abs(static_cast<double>(q.y()) - p.y()) <= kObstacleHalfEdgeM &&
          std::abs(static_cast<double>(q.z()) - p.z()) <= kObstacleHalfEdgeM))
      continue;
    int k[3];
    if (!mapping::voxel::KeyOf(inv_res, q.x(), &k[0]) || !mapping::voxel::KeyOf(inv_res, q.y(), &k[1]) ||
        !mapping::voxel::KeyOf(inv_res, q.z(), &k[2]))
      continue;
    const uint64_t code = (uint64_t(k[0]) << 32) | (uint64_t(k[1]) << 16) | uint64_t(k[2]);
    if (code == last) continue;
    last = code;
    codes->push_back(code);
  }
  std::sort(codes->begin(), codes->end());
  codes->erase(std::unique(codes->begin(), codes->end()), codes->end());
}

// Appends to `out` the centres of the voxels of ScanObstacleCodes, the way the map will mark them
// occupied, except those the map already holds as occupied inside the box around `map_box_center`
// that NearbyOccupied drew `out`'s map points from (a point in both would take two of the
// controller's max_points). Reads the map: no update may be running.
void AppendScanObstacles(const mapping::OccupancyMap& map, const std::vector<uint64_t>& codes,
                         const Vec3& map_box_center, std::vector<Vec3>* out) {
  for (const uint64_t code : codes) {
    const octomap::OcTreeKey key(static_cast<uint16_t>(code >> 32), static_cast<uint16_t>(code >> 16),
                                 static_cast<uint16_t>(code));
    const Vec3 c = map.Center(key);
    if ((c - map_box_center).cwiseAbs().maxCoeff() <= kObstacleHalfEdgeM &&
        map.State(key) == mapping::VoxelState::kOccupied)
      continue;
    out->push_back(c);
  }
}

nlohmann::json LibraryVersions() {
  nlohmann::json j;
  j["embree"] = RTC_VERSION_STRING;
  j["eigen"] = std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) + "." +
               std::to_string(EIGEN_MINOR_VERSION);
  j["octomap"] = CAVEBENCH_OCTOMAP_VERSION;
  j["pcl"] = CAVEBENCH_PCL_VERSION;
  j["nlopt"] = CAVEBENCH_NLOPT_VERSION;
  j["assimp"] = CAVEBENCH_ASSIMP_VERSION;
  return j;
}

/// Peak resident set size of this process so far (MB), from getrusage (ru_maxrss is in KiB on Linux).
double PeakRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

// Per-stage wall-time totals (s).
struct StageTimes {
  // mapping includes filter (the range crop and PCL VoxelGrid inside OccupancyMap::Integrate).
  double setup = 0, ground_truth = 0, sensor = 0, filter = 0, mapping = 0, frontiers = 0, path_map = 0,
         planner = 0, path_planning = 0, control = 0, dynamics = 0, logging = 0, rendering = 0;
  // Stage time that ran beside other stages (timing.parallel_stages): the stages' sum less the
  // wall time of the groups they ran in.
  double overlap = 0;
  // timing.map_pipeline: the wall time the main thread spent joining the map update (waiting for
  // it, or helping with its parallel parts): the flight's share of the critical path the map holds.
  double map_wait = 0;
  // map_wait by where the loop joined the update: the next scan (the update had the scan period
  // beside the flight), a planning call, a path plan (in the benchmark mostly at a scan's own step,
  // where the update has had next to nothing beside it), and everywhere else (snapshots, a
  // retrace, the end of the mission).
  enum JoinSite { kAtScan, kAtPlanning, kAtPathPlan, kElsewhere, kJoinSites };
  double map_wait_at[kJoinSites] = {0, 0, 0, 0};
  nlohmann::json ToJson() const {
    return {{"setup_s", setup},           {"ground_truth_s", ground_truth},
            {"sensor_s", sensor},         {"filter_s", filter},
            {"mapping_s", mapping},
            {"frontiers_s", frontiers},
            {"path_map_s", path_map},     {"planner_s", planner},
            {"path_planning_s", path_planning}, {"control_s", control},
            {"dynamics_s", dynamics},     {"logging_s", logging},
            {"rendering_s", rendering},   {"overlap_s", overlap},
            {"map_wait_s", map_wait},
            {"map_wait_scan_s", map_wait_at[kAtScan]},
            {"map_wait_planning_s", map_wait_at[kAtPlanning]},
            {"map_wait_path_planning_s", map_wait_at[kAtPathPlan]},
            {"map_wait_other_s", map_wait_at[kElsewhere]}};
  }
};

}  // namespace

exploration::SensorFov SensorFovOf(const sensor::RayPattern& pattern) {
  exploration::SensorFov fov;
  if (pattern.size() == 0) return fov;
  fov.min_elevation_rad = kPi;
  fov.max_elevation_rad = -kPi;
  fov.half_azimuth_rad = 0.0;
  for (const Vec3f& d : pattern.directions_sensor) {
    const double elevation = std::atan2(double(d.z()), std::hypot(double(d.x()), double(d.y())));
    fov.min_elevation_rad = std::min(fov.min_elevation_rad, elevation);
    fov.max_elevation_rad = std::max(fov.max_elevation_rad, elevation);
    fov.half_azimuth_rad = std::max(fov.half_azimuth_rad, std::abs(std::atan2(double(d.y()), double(d.x()))));
  }
  // A spinning LiDAR's columns stop half a step short of +-pi: treat it as all round.
  if (pattern.column_major && pattern.cols > 0 && fov.half_azimuth_rad >= kPi * (1.0 - 2.0 / pattern.cols))
    fov.half_azimuth_rad = kPi;
  return fov;
}

RunSummary RunMission(const LoadedScenario& loaded, const RunOptions& ro) {
  namespace fs = std::filesystem;
  const Scenario& sc = loaded.scenario;
  Stopwatch wall;
  StageTimes st;

  // ---- Set-up: everything that can fail on bad input fails here, before any file is written.
  Stopwatch setup_watch;
  const world::World world = world::LoadWorld(loaded.world_path.string());
  const world::EmbreeScene scene(world.mesh);
  auto sensor = sensor::MakeSensor(sc.sensor, scene, DeriveSeed(sc.seed, kSensorStream));
  sensor->set_sensor_frame_points(false);  // the loop reads world-frame points only
  mapping::OccupancyMap map(sc.map);
  map.SetTrackedBounds(world.bounds);
  mapping::SurfaceVolume surface(0.5);
  auto controller = control::MakeController(sc.controller, sc.vehicle);
  exploration::PlannerOptions planner_options = sc.planner;
  planner_options.seed = DeriveSeed(sc.seed, kPlannerStream);  // sampling planners (mbplanner)
  planner_options.sensor_fov = SensorFovOf(sensor->pattern());
  // known_space_only: segments steeper than this climb or descend into the sensor's blind cone.
  const double vertical_half_fov_rad =
      std::min(-planner_options.sensor_fov.min_elevation_rad, planner_options.sensor_fov.max_elevation_rad);
  auto planner = exploration::MakePlanner(planner_options);
  planning::DStarPlus path_planner(sc.path_planner);
  vehicle::State initial;
  initial.p = world.start.position();
  initial.yaw = world.start.yaw;
  // Home is the mission start, set here: left to D*+'s first Plan(), a mission whose first path
  // was the way home (REF's time budget in a 5 s mission) had no home and ended "no path home".
  path_planner.SetHome(initial.p);
  vehicle::Quadrotor quad(sc.vehicle, initial);
  const vehicle::CollisionChecker collision(scene, sc.vehicle.radius_m);
  // The clearance at every step, through its Lipschitz bound: a closest-point query only at the
  // steps where the minimum or a collision could change, and at the logged rows.
  vehicle::ClearanceMonitor clearance(collision, kClearanceCapM);
  st.setup = setup_watch.ElapsedSeconds();

  Stopwatch gt_watch;
  const world::GroundTruth truth = world::ComputeGroundTruth(world, scene, sc.map.resolution_m);
  st.ground_truth = gt_watch.ElapsedSeconds();

  fs::create_directories(ro.out_dir);

  // ---- Rates, as whole numbers of dynamics steps so simulated time never drifts.
  const double dt = sc.vehicle.integration_step_s;
  const int sensor_every = StepsPer(1.0 / sensor->rate_hz(), dt);
  const int control_every = StepsPer(1.0 / sc.mission.control_rate_hz, dt);
  const int log_every = StepsPer(1.0, dt);
  const int traj_every = StepsPer(1.0 / sc.mission.trajectory_rate_hz, dt);
  const int64_t total_steps = static_cast<int64_t>(std::llround(sc.mission.duration_s / dt));

  std::vector<TimeseriesRow> series;
  std::vector<TrajectoryRow> trajectory;
  nlohmann::json checkpoints = nlohmann::json::array();
  size_t next_checkpoint = 0;

  uint64_t scan_index = 0;
  // --profile: every scan's pose and time, to cast the same scans again with nothing else done
  // (the raycast-only bound on the real-time factor).
  struct ScanPose {
    Iso3 T_world_sensor;
    double t_s;
  };
  std::vector<ScanPose> scan_poses;
  std::vector<Vec3> obstacles, next_obstacles;
  bool control_now = false;  // this step's control solve ran beside the map update
  std::vector<octomap::OcTreeKey> changed_keys;
  bool replan_path = false;       // re-plan the path to the current goal (blocked, or periodic)
  bool goal_unreachable = false;  // the last goal had no path (told to the planner)
  int unreachable_goals = 0;
  int escapes = 0;  // paths planned from a nearby passable cell (start too close to a wall)
  int goal_shifts = 0;  // paths planned to a nearby clear cell (goal near rock or an unseen surface)
  int retraces = 0;  // paths that first fly back along the trail out of a pocket
  int blind_stops = 0;  // goals given up at the edge of the known space (known_space_only)
  // Where a goal was given up after the vehicle had waited blind_timeout_s at the edge of the
  // known space and no retrace helped: from there the vehicle has seen what it will see. A later
  // goal whose path stops within mission.blind_repeat_m of such an edge is given up at once (counted
  // in blind_stops and in blind_repeats), not flown to and waited at again: on the paper cave at
  // 0.3 m REF handed out goal after goal beyond one such edge, the vehicle waited 5 s at it for
  // each, and the mission ended "stuck" at 662.7 s (at 0.5 m, twelve goals in a row, 60 s).
  // Homing is exempt: the way home is never given up for this.
  std::vector<Vec3> dead_edges;
  int blind_repeats = 0;
  nlohmann::json blind_stop_events = nlohmann::json::array();  // every blind stop: t_s, edge, repeat
  Vec3 blind_edge = Vec3::Constant(kNaN);  // where the current path stops at unknown space
  double blind_arrived_s = -1.0;  // when the vehicle came within 1 m of blind_edge (-1: not yet)
  // While the vehicle flies back along its trail (a retrace), the path is not re-planned until it
  // is within kRetraceDoneM of the retrace's last breadcrumb, or the goal changes: the trail is
  // flown space, which the planner's margin may call impassable (that is why it is flown).
  Vec3 retrace_end = Vec3::Constant(kNaN);
  Trail trail;
  int64_t known_reachable = 0;  // ground-truth reachable voxels the map knows (coverage_known)

  control::Reference reference;
  vehicle::Command command = vehicle::Command::Hover();
  bool have_goal = false, going_home = false;
  // Where the path leads: the goal, or the passable cell nearest to it when D*+ keeps the goal's
  // own cell clear (path planning below); arrival is judged here.
  Vec3 path_goal = Vec3::Constant(kNaN);
  Vec3 goal = initial.p;
  exploration::Decision pending_decision;
  double decision_ready_s = -1.0;  // when the pending decision takes effect (latency)
  double next_plan_s = 0.0;
  bool goal_reached_event = false;
  double last_progress_s = 0.0;
  Vec3 last_progress_p = initial.p;
  size_t frontiers = 0;

  double distance_m = 0.0;
  int collisions = 0;
  EndStatus status = EndStatus::kTimeLimit;
  std::string status_reason = "mission.duration_s reached";
  bool homed = false;
  double completion_time_s = std::numeric_limits<double>::quiet_NaN();
  // Per-second accumulators of stage wall time (ms in the row).
  double sec_sensor = 0, sec_mapping = 0, sec_planner = 0, sec_control = 0;
  double yaw_rate_abs_acc = 0.0;
  int yaw_rate_samples = 0;
  double prev_yaw = initial.yaw;

  // ---- The map update of a scan and everything that reads the updated map, in two groups of
  // tasks that write only their own state (timing.parallel_stages runs each group side by side;
  // the results are the same):
  //  1. the occupancy update (filter, ray casting into the octree) | the surface-volume tally,
  //     which reads the scan only;
  //  2. with the updated map, read-only: newly known reachable voxels and the controller's
  //     obstacle points | the exploration planner's frontiers | the path planner's grid.
  // finish_map() then applies what they found (obstacle points, frontier count, stage times) and
  // runs the per-scan checks of the path. Without timing.map_pipeline that happens within the scan
  // step; with it the update runs beside the flight and join_map() finishes it where its results
  // are next needed (see TimingOptions::map_pipeline).
  const bool pipeline = sc.timing.map_pipeline;
  PointScan scans[2];
  std::vector<Vec3> map_obstacles;  // map_pipeline: the map's obstacle points after the last joined scan
  std::vector<uint64_t> scan_codes;  // map_pipeline: the voxels of this scan's returns near the vehicle
  struct MapUpdate {
    const PointScan* scan = nullptr;
    vehicle::State state;  // the vehicle at the scan (a copy: with map_pipeline the flight goes on)
    const mapping::ChangeSet* changes = nullptr;
    size_t frontiers = 0;
    double integrate_s = 0, surface_s = 0, tally_s = 0, frontiers_s = 0, path_map_s = 0, control_s = 0;
  } map_update;
  bool map_pending = false;  // update_map() ran (or runs) and finish_map() has not
  tbb::task_group map_tasks;
  // An exception that leaves the loop with an update still running (a planner's error, say) must
  // not destroy the state the update works on under it, nor a task_group that was not waited for.
  struct WaitOnExit {
    tbb::task_group& tasks;
    ~WaitOnExit() {
      try {
        tasks.wait();
      } catch (...) {
      }
    }
  } wait_on_exit{map_tasks};
  auto update_map = [&] {
    MapUpdate& u = map_update;
    auto integrate = [&] {
      Stopwatch w;
      u.changes = &map.Integrate(*u.scan);
      u.integrate_s = w.ElapsedSeconds();
    };
    auto tally_surface = [&] {
      Stopwatch w;
      surface.Add(*u.scan);
      u.surface_s = w.ElapsedSeconds();
    };
    auto tally_known = [&] {
      Stopwatch w;
      for (const auto& key : u.changes->newly_known)
        if (truth.At(map.Center(key)) == world::GroundTruth::kReachable) ++known_reachable;
      next_obstacles = NearbyOccupied(map, u.state.p);
      u.tally_s = w.ElapsedSeconds();
    };
    auto update_frontiers = [&] {
      Stopwatch w;
      planner->OnMapUpdate(map, *u.changes, u.state);
      u.frontiers = planner->num_frontiers();
      u.frontiers_s = w.ElapsedSeconds();
    };
    auto update_path_map = [&] {
      Stopwatch w;
      changed_keys.clear();
      changed_keys.insert(changed_keys.end(), u.changes->newly_known.begin(), u.changes->newly_known.end());
      changed_keys.insert(changed_keys.end(), u.changes->state_changed.begin(), u.changes->state_changed.end());
      path_planner.UpdateMap(map.tree(), changed_keys);
      u.path_map_s = w.ElapsedSeconds();
    };
    if (sc.timing.parallel_stages) {
      tbb::parallel_invoke(integrate, tally_surface);
      tbb::parallel_invoke(tally_known, update_frontiers, update_path_map);
    } else {
      integrate();
      tally_surface();
      tally_known();
      update_frontiers();
      update_path_map();
    }
  };
  // The map's columns of a log row (volumes, frontiers, tallies, memory) and the checkpoints it
  // reaches, read once the map holds every scan up to the row's time.
  //
  // map_pipeline: a row falls at the end of a scan period, when the update of that period's scan
  // has had only the period's control solves to run beside (the next raycast comes after the
  // row). Joining it there made the main thread wait at every row: 3.7 s of the 12.6 s it waited
  // in the 1200 s REF benchmark. So log_row takes the flight's columns at once and leaves the
  // row's map columns pending; finish_map fills them when that update is finished, before the
  // next update starts, where the map holds exactly the scans it held at the row. The row is the
  // same as a join at the row gives; only when it is filled differs.
  bool row_pending = false;
  int64_t row_info_s = -1;  // the row's progress line (not --quiet), printed once the row is filled
  auto fill_row = [&](TimeseriesRow& r) {
    const mapping::VolumeStats vol = map.TrackedVolumes();
    r.explored_volume_m3 = vol.explored_volume_m3;
    r.free_volume_m3 = vol.free_volume_m3;
    r.occupied_volume_m3 = vol.occupied_volume_m3;
    r.coverage = truth.volume_m3 > 0 ? vol.free_volume_m3 / truth.volume_m3 : 0.0;
    r.frontiers = static_cast<double>(frontiers);
    r.surface_volume_m3 = surface.volume_m3();
    r.map_memory_mb = static_cast<double>(map.MemoryBytes()) / (1024.0 * 1024.0);
    r.coverage_known = truth.reachable_voxels > 0
                           ? static_cast<double>(known_reachable) / static_cast<double>(truth.reachable_voxels)
                           : 0.0;
    while (next_checkpoint < sc.mission.checkpoints_s.size() &&
           sc.mission.checkpoints_s[next_checkpoint] <= r.t_s + 1e-9) {
      checkpoints.push_back({{"t_s", sc.mission.checkpoints_s[next_checkpoint]},
                             {"explored_volume_m3", r.explored_volume_m3},
                             {"distance_m", r.distance_m},
                             {"coverage", r.coverage},
                             {"reached", true}});
      ++next_checkpoint;
    }
    if (row_info_s >= 0)
      CB_INFO("t=" << row_info_s << " s, explored " << r.explored_volume_m3 << " m3, distance " << r.distance_m
                   << " m");
    row_info_s = -1;
  };
  // `main_s`: the wall time the main thread spent on the update (waiting for it or running it);
  // what the update's stages took beyond it ran beside other work (the profile's overlap).
  auto finish_map = [&](double t, double main_s) {
    if (!map_pending) return;
    map_pending = false;
    const MapUpdate& u = map_update;
    (pipeline ? map_obstacles : obstacles).swap(next_obstacles);
    frontiers = u.frontiers;
    const double task_s = u.integrate_s + u.surface_s + u.tally_s + u.frontiers_s + u.path_map_s + u.control_s;
    st.overlap += std::max(0.0, task_s - main_s);
    st.filter += u.changes->filter_s;
    st.mapping += u.integrate_s + u.surface_s + u.tally_s;
    st.frontiers += u.frontiers_s;
    st.path_map += u.path_map_s;
    st.control += u.control_s;
    if (row_pending) {
      // The update belongs to the pending row's second, as a join at the row would have counted it.
      Stopwatch w;
      TimeseriesRow& r = series.back();
      r.mapping_ms += (u.integrate_s + u.surface_s + u.tally_s) * 1e3;
      r.planner_ms += (u.frontiers_s + u.path_map_s) * 1e3;
      r.control_ms += u.control_s * 1e3;
      fill_row(r);
      row_pending = false;
      st.logging += w.ElapsedSeconds();
    } else {
      sec_mapping += u.integrate_s + u.surface_s + u.tally_s;
      sec_planner += u.frontiers_s + u.path_map_s;
      sec_control += u.control_s;
    }
    const vehicle::State& s = quad.state();
    // A path that a scan has made impassable is re-planned now, not at the next planning call.
    if (have_goal && !std::isfinite(path_planner.PolylineCost(reference.path))) replan_path = true;
    // known_space_only between plans: a scan can map rock beside an unknown voxel the body's
    // climb is about to enter (CutAtUnknown's suspected rock; its other cases cannot appear
    // later, known voxels stay known). After each scan, two checks (a retrace flies the trail,
    // known to be clear, and is not checked):
    //  - the next few metres of the path, from the vehicle's projection on it (the check at
    //    planning time covers the rest): cut there;
    //  - the vehicle's own climb over the next kClimbLookaheadS: its tracking error can take the
    //    body off the path. On the smoke world mbplanner's zig-zag climb at 0.8 m/s, cutting a
    //    corner 0.25 m off its path, met a rock ceiling in an unknown voxel right at the radius
    //    (clearance 0.397 m) where the path's own probes were clear. The vehicle stops there.
    if (sc.mission.known_space_only && have_goal && !replan_path && !retrace_end.allFinite() &&
        !reference.path.empty()) {
      Vec3 edge = Vec3::Constant(kNaN);
      if (reference.path.size() >= 2) {
        const control::Polyline line(reference.path);
        const double at = line.Project(s.p);
        std::vector<Vec3> rest = {line.PointAt(at)};
        for (size_t i = line.NextVertex(at); i < line.points().size(); ++i) rest.push_back(line.points()[i]);
        edge = CutAtUnknown(map, &rest, sc.vehicle.radius_m, vertical_half_fov_rad, kRecheckHorizonM);
        if (edge.allFinite()) {
          CB_DEBUG("t=" << t << " s: a scan mapped rock beside unknown space ahead of the climb; path cut at ("
                         << edge.transpose() << ")");
          reference.path = rest;
        }
      }
      if (!edge.allFinite() && ClimbMeetsSuspectedRock(map, s.p, s.v, sc.vehicle.radius_m, vertical_half_fov_rad,
                                                       kMinClimbMps, kClimbLookaheadS)) {
        CB_DEBUG("t=" << t << " s: climbing into an unknown voxel beside rock; stopping at (" << s.p.transpose()
                       << ")");
        edge = s.p;
        reference.path = {s.p};
      }
      if (edge.allFinite() && (!(blind_edge - edge).allFinite() || (blind_edge - edge).norm() > 1.0)) {
        blind_edge = edge;
        blind_arrived_s = -1.0;
      }
    }
  };
  // map_pipeline: finishes the pending map update, if any. Called wherever the loop next reads
  // what the update writes (the map, the frontiers, the path planner's grid, the volume tallies),
  // so the results do not depend on how long the update took, only on where the reads are.
  auto join_map = [&](double t, StageTimes::JoinSite site = StageTimes::kElsewhere) {
    if (!map_pending) return;
    Stopwatch w;
    if (sc.timing.parallel_stages) map_tasks.wait();
    if (pipeline && sc.timing.parallel_stages) {
      const double waited = w.ElapsedSeconds();
      st.map_wait += waited;
      st.map_wait_at[site] += waited;
    }
    // Run in line (parallel_stages false), it took the main thread its whole time: no overlap.
    finish_map(t, sc.timing.parallel_stages ? w.ElapsedSeconds() : std::numeric_limits<double>::infinity());
  };

  // A row of timeseries.csv at t: the flight's columns now, the map's now or, with an update
  // still running beside the flight, when it is finished (fill_row). `info`: also print the
  // progress line.
  auto log_row = [&](double t, bool info = false) {
    // A row still pending (a sensor slower than 1 Hz: two rows beside one update) is filled first.
    if (row_pending) join_map(t);
    Stopwatch w;
    const vehicle::State& s = quad.state();
    TimeseriesRow r;
    r.t_s = t;
    r.distance_m = distance_m;
    r.speed_mps = s.v.norm();
    r.yaw_rate_abs_rps = yaw_rate_samples ? yaw_rate_abs_acc / yaw_rate_samples : 0.0;
    r.clearance_m = clearance.Clearance();
    r.sensor_ms = sec_sensor * 1e3;
    r.mapping_ms = sec_mapping * 1e3;
    r.planner_ms = sec_planner * 1e3;
    r.control_ms = sec_control * 1e3;
    r.wall_s = wall.ElapsedSeconds();
    r.actuation_effort = quad.effort().actuation_effort();
    r.yaw_effort = quad.effort().yaw_effort;
    series.push_back(r);
    row_info_s = info ? static_cast<int64_t>(std::llround(t)) : -1;
    if (map_pending)
      row_pending = true;
    else
      fill_row(series.back());
    sec_sensor = sec_mapping = sec_planner = sec_control = 0;
    yaw_rate_abs_acc = 0;
    yaw_rate_samples = 0;
    st.logging += w.ElapsedSeconds();
  };

  auto record_trajectory = [&](double t) {
    const vehicle::State& s = quad.state();
    trajectory.push_back({t, s.p, s.roll, s.pitch, s.yaw, s.v});
  };

  // Snapshots at outputs.snapshots_s, through the callback the caller installed.
  std::vector<double> snapshot_times = sc.outputs.snapshots_s;
  std::sort(snapshot_times.begin(), snapshot_times.end());
  size_t next_snapshot = 0;
  nlohmann::json snapshots = nlohmann::json::array();
  double snapshot_wall_s = 0.0;
  auto take_snapshot = [&](double t) {
    join_map(t);
    Stopwatch w;
    std::vector<Vec3> positions;
    std::vector<double> times;
    positions.reserve(trajectory.size());
    times.reserve(trajectory.size());
    for (const auto& row : trajectory) {
      positions.push_back(row.p);
      times.push_back(row.t_s);
    }
    SnapshotContext ctx;
    ctx.t_s = t;
    ctx.world = &world;
    ctx.map = &map;
    ctx.trajectory = &positions;
    ctx.trajectory_t_s = &times;
    ctx.frontiers = planner->FrontierPositions();
    char name[64];
    std::snprintf(name, sizeof name, "snapshot_%06.1fs.png", t);
    ctx.png_path = ro.out_dir / name;
    ctx.outputs = &sc.outputs;
    ro.snapshot(ctx);
    snapshots.push_back({{"t_s", t}, {"file", name}});
    snapshot_wall_s += w.ElapsedSeconds();
  };

  record_trajectory(0.0);
  bool ended = false;
  int64_t k = 0;
  for (; k < total_steps && !ended; ++k) {
    const double t = static_cast<double>(k) * dt;
    if (ro.stop_flag && ro.stop_flag->load(std::memory_order_relaxed)) {
      status = EndStatus::kInterrupted;
      status_reason = "interrupted by a signal";
      break;
    }
    const vehicle::State& s = quad.state();
    control_now = false;

    // Sensing and mapping.
    if (k % sensor_every == 0) {
      // timing.map_pipeline: the scan goes into the buffer the pending map update does not read.
      PointScan& scan = scans[pipeline ? scan_index % 2 : 0];
      {
        ScopedTimer timer(st.sensor);
        Stopwatch w;
        Iso3 T_world_sensor = Iso3::Identity();
        T_world_sensor.linear() = RotationRPY(s.roll, s.pitch, s.yaw);
        T_world_sensor.translation() = s.p;
        sensor->ScanInto(T_world_sensor, t, scan_index++, &scan);
        if (ro.profile) scan_poses.push_back({T_world_sensor, t});
        sec_sensor += w.ElapsedSeconds();
      }
      if (pipeline) {
        // This scan's returns near the vehicle are keyed first (that needs no map), then the
        // previous scan's update is finished (it ran beside the flight since its scan, and beside
        // this raycast), then those voxels join the controller's obstacle points at once, and
        // this scan's map update starts beside the flight.
        {
          ScopedTimer timer(st.control);
          ScanObstacleCodes(scan, s.p, sc.map.resolution_m, &scan_codes);
        }
        join_map(t, StageTimes::kAtScan);
        {
          ScopedTimer timer(st.control);
          obstacles = map_obstacles;
          AppendScanObstacles(map, scan_codes, map_update.state.p, &obstacles);
        }
        map_update.state = s;
        map_update.scan = &scan;
        map_update.control_s = 0.0;
        map_pending = true;
        if (sc.timing.parallel_stages)
          map_tasks.run([&] { update_map(); });
        else
          update_map();  // the same updates in the same order, one after another
      } else {
        // With timing.control_beside_map the control solve of this step runs beside the map
        // update, on the reference and obstacle points from before this scan (they are swapped in
        // after it).
        control_now = sc.timing.control_beside_map && k % control_every == 0;
        map_update.state = s;
        map_update.scan = &scan;
        map_update.control_s = 0.0;
        auto solve_control = [&] {
          Stopwatch w;
          command = controller->Compute(s, reference, obstacles, t);
          map_update.control_s = w.ElapsedSeconds();
        };
        Stopwatch group_watch;
        if (sc.timing.parallel_stages) {
          tbb::task_group beside;
          if (control_now) beside.run(solve_control);
          update_map();
          beside.wait();
        } else {
          if (control_now) solve_control();
          update_map();
        }
        map_pending = true;
        finish_map(t, group_watch.ElapsedSeconds());
      }
    }

    // Exploration planning: event-driven, at least every replan_period_s, answered after the
    // planning latency. While a decision is pending the vehicle flies its last reference.
    const bool reached = have_goal && ((s.p - goal).norm() < sc.planner.goal_tolerance_m ||
                                       (s.p - path_goal).norm() < sc.planner.goal_tolerance_m);
    if (reached && !goal_reached_event) {
      goal_reached_event = true;
      if (going_home) {
        homed = true;
        status = EndStatus::kCompleted;
        status_reason = "exploration finished and homed";
        completion_time_s = t;
        ended = true;
        break;
      }
    }
    if (decision_ready_s < 0 && (t >= next_plan_s || goal_reached_event || !have_goal)) {
      join_map(t, StageTimes::kAtPlanning);
      ScopedTimer timer(st.planner);
      Stopwatch w;
      exploration::PlannerInput in;
      in.t_s = t;
      in.state = s;
      in.home = initial.p;
      in.bounds = world.bounds;
      in.map = &map;
      in.time_left_s = sc.mission.duration_s - t;
      in.return_home = sc.mission.return_home;
      in.goal_reached = goal_reached_event;
      in.goal_unreachable = goal_unreachable;
      in.last_goal = goal;
      pending_decision = planner->Plan(in);
      CB_DEBUG("t=" << t << " s: planner " << planner->name() << ": " << pending_decision.reason);
      const double call_s = w.ElapsedSeconds();
      sec_planner += call_s;
      const double latency = sc.timing.mode == "measured" ? call_s : sc.timing.planner_latency_s;
      decision_ready_s = t + latency;
      next_plan_s = t + sc.planner.replan_period_s;
      replan_path = have_goal;
      goal_reached_event = false;
      goal_unreachable = false;
    }
    if (decision_ready_s >= 0 && t + 1e-12 >= decision_ready_s) {
      decision_ready_s = -1.0;
      const auto& d = pending_decision;
      if (d.frontiers > 0) frontiers = d.frontiers;
      using Kind = exploration::Decision::Kind;
      if (d.kind == Kind::kGoal || (d.kind == Kind::kHome && sc.mission.return_home)) {
        const Vec3 next_goal = d.kind == Kind::kHome ? initial.p : d.goal;
        if (!have_goal || (next_goal - goal).norm() > 1e-9) {
          retrace_end = Vec3::Constant(kNaN);
          path_goal = Vec3::Constant(kNaN);  // until the path to the new goal is planned
        }
        goal = next_goal;
        going_home = d.kind == Kind::kHome;
        have_goal = true;
        reference.has_yaw = d.has_yaw;
        reference.desired_yaw_rad = d.goal_yaw_rad;
        reference.max_speed_mps = sc.vehicle.max_speed_mps;
        replan_path = true;
      } else if (d.kind == Kind::kHome || d.kind == Kind::kFinished) {
        status = EndStatus::kCompleted;
        status_reason = d.reason.empty() ? "planner finished" : d.reason;
        completion_time_s = t;
        homed = (s.p - initial.p).norm() < sc.planner.goal_tolerance_m;
        ended = true;
        break;
      }
    }

    // known_space_only: a path that keeps stopping at the same edge of the known space, with the
    // vehicle waiting there, cannot be flown on from here. First way out: back along the trail to
    // the latest breadcrumb from which the planned path stays clear of unknown space all the way;
    // failing that, the goal is reported unreachable.
    auto BlindRetrace = [&]() {
      join_map(t);
      std::vector<Vec3> back;
      planning::PlanResult out;
      auto clear_plan = [&](const Vec3& b) {
        const Vec3 to = path_goal.allFinite() ? path_goal : goal;
        planning::PlanResult r = going_home ? path_planner.PlanHome(b) : path_planner.Plan(b, to);
        std::vector<Vec3> wp = r.waypoints;
        if (r.found() && CutAtUnknown(map, &wp, sc.vehicle.radius_m, vertical_half_fov_rad).allFinite()) {
          r.status = planning::PlanResult::kUnreachable;  // blind from there too: walk on back
          r.start_isolated = true;
        }
        return r;
      };
      if (!trail.Retrace(map, s.p, clear_plan, kRetraceTries, &out, &back)) return false;
      CB_DEBUG("t=" << t << " s: the path to (" << goal.transpose() << ") stops at unknown space; flying back "
                     << back.size() << " breadcrumbs along the trail to a clear path");
      reference.path = back;
      reference.path.insert(reference.path.end(), out.waypoints.begin(), out.waypoints.end());
      retrace_end = back.back();
      return true;
    };
    // mission.blind_repeat_m: an edge near one where a goal was already given up (dead_edges).
    auto at_dead_edge = [&](const Vec3& edge) {
      return sc.mission.blind_repeat_m > 0.0 && !going_home &&
             std::any_of(dead_edges.begin(), dead_edges.end(),
                         [&](const Vec3& e) { return (e - edge).norm() <= sc.mission.blind_repeat_m; });
    };
    auto give_up_at_dead_edge = [&](const Vec3& edge) {
      CB_DEBUG("t=" << t << " s: the path to (" << goal.transpose() << ") stops at unknown space near ("
                     << edge.transpose() << "), where an earlier goal was given up; goal reported unreachable");
      blind_stop_events.push_back(
          {{"t_s", t}, {"edge", {edge.x(), edge.y(), edge.z()}}, {"repeat", true}, {"homing", false}});
      ++blind_stops;
      ++blind_repeats;
      ++unreachable_goals;
      have_goal = false;
      goal_unreachable = true;
      reference.path = {s.p};  // hold position until the planner answers
      next_plan_s = t;
      retrace_end = Vec3::Constant(kNaN);
      blind_edge = Vec3::Constant(kNaN);
      blind_arrived_s = -1.0;
    };
    if (have_goal && blind_edge.allFinite() && (s.p - blind_edge).norm() < 1.0) {
      if (blind_arrived_s < 0.0 && at_dead_edge(blind_edge)) {
        give_up_at_dead_edge(blind_edge);  // an edge a scan cut the path at (finish_map)
      } else if (blind_arrived_s < 0.0) {
        blind_arrived_s = t;
      } else if (t - blind_arrived_s > sc.mission.blind_timeout_s && BlindRetrace()) {
        ++retraces;
        blind_edge = Vec3::Constant(kNaN);
        blind_arrived_s = -1.0;
      } else if (t - blind_arrived_s > sc.mission.blind_timeout_s) {
        CB_DEBUG("t=" << t << " s: the path to (" << goal.transpose() << ") has stopped at unknown space near ("
                       << blind_edge.transpose() << ") for " << sc.mission.blind_timeout_s
                       << " s; goal reported unreachable");
        ++blind_stops;
        ++unreachable_goals;
        blind_stop_events.push_back({{"t_s", t}, {"edge", {blind_edge.x(), blind_edge.y(), blind_edge.z()}},
                                     {"repeat", false}, {"homing", going_home}});
        if (!going_home) dead_edges.push_back(blind_edge);
        have_goal = false;
        going_home = false;
        goal_unreachable = true;
        reference.path = {s.p};
        next_plan_s = t;
        blind_edge = Vec3::Constant(kNaN);
        blind_arrived_s = -1.0;
      }
    }

    // Path planning (D*+): on a new goal, when a scan blocked the path, and at every planning call
    // (a repair of the same search, cheap). An unreachable goal is dropped and reported to the
    // exploration planner at its next call, which is brought forward to now.
    if (replan_path && retrace_end.allFinite()) {
      if ((s.p - retrace_end).norm() > kRetraceDoneM)
        replan_path = false;
      else
        retrace_end = Vec3::Constant(kNaN);
    }
    if (have_goal && replan_path) join_map(t, StageTimes::kAtPathPlan);  // the map and grid the path is planned on
    if (have_goal && replan_path) {
      ScopedTimer timer(st.path_planning);
      Stopwatch w;
      replan_path = false;
      // path_planner.unseen_surfaces: a goal within the vehicle radius of an unseen floor or
      // ceiling (a frontier voxel over unknown space beside rock is one, and the sensor never
      // clears it) or of rock is flown to the nearest known free cell clear of both within
      // kGoalShiftM instead, failing that (a goal within the radius of rock) to the nearest
      // passable one; from there the sensor sees what the goal would show it. Homing keeps its
      // goal. Without the option a goal in an impassable cell is reported unreachable, as before
      // it (the shift is measured only together with the rule).
      path_goal = goal;
      if (sc.path_planner.unseen_surfaces && !going_home &&
          (!std::isfinite(path_planner.CellCostAt(goal)) || path_planner.NearUnseenSurface(goal))) {
        Vec3 shifted;
        if (NearestPassableCell(path_planner, goal, kGoalShiftM, &shifted, &map.tree()) ||
            (!std::isfinite(path_planner.CellCostAt(goal)) &&
             NearestPassableCell(path_planner, goal, kGoalShiftM, &shifted))) {
          path_goal = shifted;
          ++goal_shifts;
          CB_DEBUG("t=" << t << " s: goal (" << goal.transpose() << ") lies near rock or an unseen surface; path to ("
                        << shifted.transpose() << ") instead");
        } else {
          CB_DEBUG("t=" << t << " s: goal (" << goal.transpose()
                        << ") lies near rock or an unseen surface, with no clear cell within " << kGoalShiftM << " m");
        }
      }
      planning::PlanResult plan =
          going_home ? path_planner.PlanHome(s.p) : path_planner.Plan(s.p, path_goal);
      // No fresh-plan check after a repair: the repair agrees with a fresh plan (D*+'s g and rhs
      // are doubles; tests/planning: RepairedSearchAgreesWithFreshPlanOverRandomMissions).
      Vec3 escape;
      if (plan.status == planning::PlanResult::kStartBlocked &&
          NearestPassableCell(path_planner, s.p, 2.0, &escape)) {
        plan = going_home ? path_planner.PlanHome(escape) : path_planner.Plan(escape, path_goal);
        if (plan.found()) plan.waypoints.insert(plan.waypoints.begin(), s.p);
        ++escapes;
      }
      std::vector<Vec3> retrace;
      if ((plan.start_isolated || plan.status == planning::PlanResult::kStartBlocked) &&
          trail.Retrace(
              map, s.p,
              [&](const Vec3& b) { return going_home ? path_planner.PlanHome(b) : path_planner.Plan(b, path_goal); },
              kRetraceTries, &plan, &retrace)) {
        CB_DEBUG("t=" << t << " s: the way to (" << goal.transpose() << ") is cut off here; flying back "
                       << retrace.size() << " breadcrumbs along the trail first");
        ++retraces;
      } else {
        retrace.clear();
      }
      CB_DEBUG("t=" << t << " s: path plan " << (going_home ? "home" : "to goal") << ": "
                     << planning::ToString(plan.status) << ", " << plan.expansions << " expansions, "
                     << (plan.repaired ? "repaired" : plan.policy_restart ? "restarted by policy" : "new search")
                     << ", " << w.ElapsedSeconds() * 1e3 << " ms");
      bool dead_edge = false;  // the path stops at an edge already waited at (dead_edges)
      Vec3 dead_edge_at;
      if (plan.found()) {
        reference.path = plan.waypoints;
        // The cut applies to the planned part only: the retrace is the flown trail, safe as flown.
        if (sc.mission.known_space_only) {
          const Vec3 edge = CutAtUnknown(map, &reference.path, sc.vehicle.radius_m, vertical_half_fov_rad);
          if (edge.allFinite()) {
            dead_edge = at_dead_edge(edge);
            if (dead_edge) {
              dead_edge_at = edge;
            } else if (!(blind_edge - edge).allFinite() || (blind_edge - edge).norm() > 1.0) {
              blind_edge = edge;
              blind_arrived_s = -1.0;
            }
          } else {
            blind_edge = Vec3::Constant(kNaN);
          }
        }
        reference.path.insert(reference.path.begin(), retrace.begin(), retrace.end());
        if (!retrace.empty()) retrace_end = retrace.back();
      }
      // A dead edge where the vehicle already is (a blind stop that no retrace helped, or a climb
      // stopped there) cuts every path that leaves it upwards or downwards: the paths to the next
      // goals are first tried back along the trail, as at a blind stop. On the smoke world with
      // path_planner.unseen_surfaces, REF was otherwise handed 16-20 goals in a row there, gave
      // each up at once, and ended its exploration with half the volume.
      if (dead_edge && (s.p - dead_edge_at).norm() < 1.0 && BlindRetrace()) {
        ++retraces;
        dead_edge = false;
        blind_edge = Vec3::Constant(kNaN);
        blind_arrived_s = -1.0;
      }
      if (dead_edge) {
        give_up_at_dead_edge(dead_edge_at);
      } else if (!plan.found()) {
        ++unreachable_goals;
        have_goal = false;
        goal_unreachable = true;
        reference.path = {s.p};  // hold position until the planner answers
        next_plan_s = t;
        CB_DEBUG("t=" << t << " s: no path from (" << s.p.transpose() << ") to (" << goal.transpose()
                       << "): " << planning::ToString(plan.status) << " " << plan.message);
        if (going_home) {
          going_home = false;
        }
      }
      sec_planner += w.ElapsedSeconds();
    }

    // Control (unless it ran beside this step's map update: timing.control_beside_map).
    if (k % control_every == 0 && !control_now) {
      ScopedTimer timer(st.control);
      Stopwatch w;
      command = controller->Compute(s, reference, obstacles, t);
      sec_control += w.ElapsedSeconds();
    }

    // Dynamics.
    {
      ScopedTimer timer(st.dynamics);
      const Vec3 before = quad.state().p;
      quad.Step(command, dt);
      const vehicle::State& after = quad.state();
      distance_m += (after.p - before).norm();
      trail.Add(after.p);
      yaw_rate_abs_acc += std::abs(WrapAngle(after.yaw - prev_yaw)) / dt;
      ++yaw_rate_samples;
      prev_yaw = after.yaw;
      if (clearance.Step(after.p)) {
        const double last_clearance = clearance.Clearance();
        ++collisions;
        if (GlobalLogLevel() == LogLevel::kDebug) {
          // What the vehicle touched and what it knew of it (--verbose): the nearest rock point and
          // its elevation seen from the body (a VLP-16 sees +-15 deg), the map's state of its voxel
          // (not while an update runs beside the flight), the controller's nearest obstacle point,
          // the velocity and the reference.
          Vec3 rock = Vec3::Constant(kNaN);
          scene.ClosestDistance(after.p, kClearanceCapM, &rock);
          double near_m = std::numeric_limits<double>::infinity();
          Vec3 near_o = Vec3::Constant(kNaN);
          for (const Vec3& o : obstacles)
            if ((o - after.p).norm() < near_m) near_m = (o - after.p).norm(), near_o = o;
          const Vec3 d = rock - after.p;
          const double elevation_deg = std::atan2(d.z(), d.head<2>().norm()) * 180.0 / M_PI;
          const char* state = map_pending ? "(map update pending)" : mapping::ToString(map.State(rock));
          const Vec3 first = reference.path.empty() ? Vec3::Constant(kNaN) : reference.path.front();
          CB_DEBUG("t=" << t + dt << " s: collision at (" << after.p.transpose() << ") v=(" << after.v.transpose()
                        << "), clearance " << last_clearance << " m; rock (" << rock.transpose() << ") at elevation "
                        << elevation_deg << " deg, its voxel " << state << "; nearest controller point ("
                        << near_o.transpose() << ") at " << near_m << " m of " << obstacles.size() << "; reference "
                        << reference.path.size() << " points from (" << first.transpose() << "), goal "
                        << (have_goal ? "yes" : "no") << (going_home ? " (home)" : ""));
        }
        if (sc.mission.stop_on_collision) {
          status = EndStatus::kCollision;
          char buf[160];
          std::snprintf(buf, sizeof buf, "collision at t=%.2f s, (%.2f, %.2f, %.2f), clearance %.3f m",
                        t + dt, after.p.x(), after.p.y(), after.p.z(), last_clearance);
          status_reason = buf;
          ended = true;
        }
      }
      if ((after.p - last_progress_p).norm() > 0.5) {
        last_progress_p = after.p;
        last_progress_s = t;
      } else if (t - last_progress_s > sc.mission.stuck_timeout_s && !ended) {
        status = EndStatus::kStuck;
        status_reason = "moved less than 0.5 m in mission.stuck_timeout_s";
        ended = true;
      }
    }

    const int64_t k1 = k + 1;
    if (k1 % traj_every == 0) record_trajectory(static_cast<double>(k1) * dt);
    while (next_snapshot < snapshot_times.size() && snapshot_times[next_snapshot] <= static_cast<double>(k1) * dt + 1e-9) {
      join_map(static_cast<double>(k1) * dt);  // with or without a renderer: the same results
      if (ro.snapshot) take_snapshot(static_cast<double>(k1) * dt);
      ++next_snapshot;
    }
    if (k1 % log_every == 0) log_row(static_cast<double>(k1) * dt, !ro.quiet && k1 % (60 * log_every) == 0);
  }
  const double sim_time = static_cast<double>(k) * dt;
  join_map(sim_time);
  // Snapshots asked for after the mission ended (completed early, collision) become one snapshot
  // of the final state, at the time it ended.
  if (next_snapshot < snapshot_times.size() && ro.snapshot) take_snapshot(sim_time);
  if (series.empty() || series.back().t_s < sim_time - 1e-9) log_row(sim_time);
  // A mission that ended early (completed, collision, stuck) keeps its final values at the later
  // checkpoints, as the paper's table does for a planner that has finished; marked not reached.
  for (; next_checkpoint < sc.mission.checkpoints_s.size(); ++next_checkpoint)
    checkpoints.push_back({{"t_s", sc.mission.checkpoints_s[next_checkpoint]},
                           {"explored_volume_m3", series.back().explored_volume_m3},
                           {"distance_m", series.back().distance_m},
                           {"coverage", series.back().coverage},
                           {"reached", false}});

  // ---- Outputs: data files first, summary.json last (its presence marks a finished run).
  WriteFileAtomic(ro.out_dir / "timeseries.csv", FormatTimeseriesCsv(series, sc.outputs.wall_clock_columns));
  WriteFileAtomic(ro.out_dir / "trajectory.csv", FormatTrajectoryCsv(trajectory));
  if (sc.outputs.save_map) map.Save((ro.out_dir / ("map." + sc.outputs.map_format)).string());

  st.rendering = snapshot_wall_s;
  const double wall_s = wall.ElapsedSeconds();
  const mapping::VolumeStats vol = map.TrackedVolumes();
  RunSummary out;
  out.status = status;
  out.status_reason = status_reason;
  out.sim_time_s = sim_time;
  out.wall_time_s = wall_s;
  out.explored_volume_m3 = vol.explored_volume_m3;
  out.distance_m = distance_m;
  out.coverage = truth.volume_m3 > 0 ? vol.free_volume_m3 / truth.volume_m3 : 0.0;
  out.collisions = collisions;

  nlohmann::json& j = out.json;
  j["planner"] = sc.planner.name;
  j["world"] = world.name;
  j["world_file"] = loaded.world_path.string();
  j["scenario_file"] = loaded.file;
  j["seed"] = sc.seed;
  j["voxel_res_m"] = sc.map.resolution_m;
  j["duration_s"] = sim_time;
  j["mission_duration_s"] = sc.mission.duration_s;
  j["status"] = ToString(status);
  j["status_reason"] = status_reason;
  j["explored_volume_m3"] = vol.explored_volume_m3;
  j["free_volume_m3"] = vol.free_volume_m3;
  j["occupied_volume_m3"] = vol.occupied_volume_m3;
  j["surface_volume_m3"] = surface.volume_m3();
  j["ground_truth_free_volume_m3"] = truth.volume_m3;
  j["distance_m"] = distance_m;
  j["coverage"] = out.coverage;
  j["coverage_known"] = series.back().coverage_known;
  j["collisions"] = collisions;
  j["min_clearance_m"] = clearance.min_clearance();
  j["completed"] = status == EndStatus::kCompleted;
  j["completion_time_s"] = std::isnan(completion_time_s) ? nlohmann::json(nullptr) : nlohmann::json(completion_time_s);
  j["homed"] = homed;
  j["real_time_factor"] = wall_s > 0 ? sim_time / wall_s : 0.0;
  j["wall_time_s"] = wall_s;
  j["peak_rss_mb"] = PeakRssMb();
  j["checkpoints"] = checkpoints;
  j["actuation_effort"] = quad.effort().actuation_effort();
  j["yaw_effort"] = quad.effort().yaw_effort;
  {
    // Controller figures (issue 6): solve time median and 99th percentile, fallbacks.
    std::vector<double> times = controller->solve_times_ms();
    nlohmann::json c;
    c["name"] = controller->name();
    c["computes"] = controller->computes();
    c["fallbacks"] = controller->fallbacks();
    if (!times.empty()) {
      std::sort(times.begin(), times.end());
      auto pct = [&](double q) { return times[std::min(times.size() - 1, static_cast<size_t>(q * times.size()))]; };
      c["solve_ms_median"] = pct(0.5);
      c["solve_ms_p99"] = pct(0.99);
      c["solve_ms_max"] = times.back();
    }
    j["controller"] = c;
  }
  j["scans"] = scan_index;
  j["unreachable_goals"] = unreachable_goals;
  j["start_escapes"] = escapes;
  j["goal_shifts"] = goal_shifts;
  j["trail_retraces"] = retraces;
  j["blind_stops"] = blind_stops;
  j["blind_repeats"] = blind_repeats;
  j["blind_stop_events"] = blind_stop_events;
  j["snapshots"] = snapshots;
  if (!snapshot_times.empty() && !ro.snapshot) j["snapshots_skipped"] = "no renderer installed";
  j["map_memory_mb"] = static_cast<double>(map.MemoryBytes()) / (1024.0 * 1024.0);
  j["stage_times"] = st.ToJson();
  j["config"] = YamlToJson(ResolvedConfig(sc));
  j["overrides"] = loaded.overrides;
  nlohmann::json prov = Provenance();
  prov["libraries"] = LibraryVersions();
  j["provenance"] = prov;
  WriteFileAtomic(ro.out_dir / "summary.json", j.dump(2) + "\n");

  if (ro.profile) {
    // The raycast-only bound: the same scans (poses, times, scan indices: the same rays and noise)
    // cast again with nothing else done, in this run, on this machine.
    PointScan again;
    Stopwatch cast_watch;
    for (size_t i = 0; i < scan_poses.size(); ++i)
      sensor->ScanInto(scan_poses[i].T_world_sensor, scan_poses[i].t_s, i, &again);
    const double cast_s = cast_watch.ElapsedSeconds();
    const double rtf = wall_s > 0 ? sim_time / wall_s : 0.0;
    const double bound = cast_s > 0 ? sim_time / cast_s : 0.0;
    std::printf("profile: %.1f simulated s in %.2f wall s, real-time factor %.1f\n", sim_time, wall_s, rtf);
    std::printf("  raycast-only bound: the same %zu scans cast again in %.2f s, real-time factor %.1f "
                "(this run reached %.0f %% of it)\n",
                scan_poses.size(), cast_s, bound, bound > 0 ? 100.0 * rtf / bound : 0.0);
    std::printf("  peak memory (RSS): %.0f MB; map %.1f MB\n", PeakRssMb(),
                static_cast<double>(map.MemoryBytes()) / (1024.0 * 1024.0));
    const std::pair<const char*, double> rows[] = {{"setup", st.setup},
                                                   {"ground truth", st.ground_truth},
                                                   {"sensor", st.sensor},
                                                   {"filter", st.filter},
                                                   {"map update", st.mapping - st.filter},
                                                   {"frontiers", st.frontiers},
                                                   {"path map", st.path_map},
                                                   {"planning", st.planner},
                                                   {"path planning", st.path_planning},
                                                   {"control", st.control},
                                                   {"dynamics", st.dynamics},
                                                   {"logging", st.logging},
                                                   {"rendering", st.rendering}};
    double listed = 0.0;
    for (const auto& [name, secs] : rows) {
      listed += secs;
      std::printf("  %-14s %9.3f s  %5.1f %%\n", name, secs, wall_s > 0 ? 100.0 * secs / wall_s : 0.0);
    }
    // Stages that ran side by side (timing.parallel_stages) count in full above; the overlap is
    // what they saved, so listed - overlap + other = wall.
    std::printf("  %-14s %9.3f s  %5.1f %%\n", "overlap", -st.overlap, wall_s > 0 ? -100.0 * st.overlap / wall_s : 0.0);
    const double other = wall_s - listed + st.overlap;
    std::printf("  %-14s %9.3f s  %5.1f %%\n", "other", other, wall_s > 0 ? 100.0 * other / wall_s : 0.0);
    if (pipeline && sc.timing.parallel_stages)
      std::printf(
          "  the main thread waited %.3f s (%.1f %%) for the map update beside the flight: %.3f s at the next scan, "
          "%.3f s at planning calls, %.3f s at path plans, %.3f s elsewhere\n",
          st.map_wait, wall_s > 0 ? 100.0 * st.map_wait / wall_s : 0.0, st.map_wait_at[StageTimes::kAtScan],
          st.map_wait_at[StageTimes::kAtPlanning], st.map_wait_at[StageTimes::kAtPathPlan],
          st.map_wait_at[StageTimes::kElsewhere]);
  }
  return out;
}

}  // namespace cb::sim
