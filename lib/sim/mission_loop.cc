#include "sim/mission_loop.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/log.h"
#include "mapping/occupancy_map.h"

namespace cb::sim {

namespace {

bool BodyClearanceOn(const Scenario& sc) { return sc.mission.safety == "body_clearance"; }

BodyClearance::Options BodyClearanceOptions(const Scenario& sc, const exploration::SensorFov& fov) {
  BodyClearance::Options o;
  o.reach_m = sc.vehicle.radius_m + sc.controller.apf.margin_m + sc.controller.apf.influence_m;
  o.resolution_m = sc.map.resolution_m;
  o.vertical_half_fov_rad = std::min(-fov.min_elevation_rad, fov.max_elevation_rad);
  o.unseen_space = sc.mission.safety_unseen_space;
  return o;
}

MapStage::Options MapStageOptions(const Scenario& sc, const exploration::SensorFov& fov) {
  MapStage::Options o;
  o.pipeline = sc.timing.map_pipeline;
  o.parallel_stages = sc.timing.parallel_stages;
  o.resolution_m = sc.map.resolution_m;
  if (BodyClearanceOn(sc))
    o.clearance_unknown_half_edge_m = BodyClearanceOptions(sc, fov).reach_m + BodyClearance::kSlackM;
  return o;
}

Navigator::Options NavigatorOptions(const Scenario& sc, const exploration::SensorFov& fov) {
  Navigator::Options o;
  o.known_space_only = sc.mission.known_space_only;
  o.blind_timeout_s = sc.mission.blind_timeout_s;
  o.blind_repeat_m = sc.mission.blind_repeat_m;
  o.retrace = sc.mission.retrace;
  o.goal_shift_m = sc.mission.goal_shift_m;
  o.progress_timeout_s = sc.mission.progress_timeout_s;
  o.goal_tolerance_m = sc.planner.goal_tolerance_m;
  o.unseen_surfaces = sc.path_planner.unseen_surfaces;
  o.body_radius_m = sc.vehicle.radius_m;
  o.max_speed_mps = sc.vehicle.max_speed_mps;
  o.vertical_half_fov_rad = std::min(-fov.min_elevation_rad, fov.max_elevation_rad);
  // body_clearance keeps the body off unknown space above and below at every control step, the
  // vehicle's own climb included.
  o.own_climb_check = !BodyClearanceOn(sc);
  o.blind_probe_surfaces = sc.mission.blind_probe_surfaces;
  return o;
}

GoalStage::Options GoalStageOptions(const Scenario& sc) {
  GoalStage::Options o;
  o.goal_tolerance_m = sc.planner.goal_tolerance_m;
  o.replan_period_s = sc.planner.replan_period_s;
  o.measured_latency = sc.timing.mode == "measured";
  o.planner_latency_s = sc.timing.planner_latency_s;
  o.duration_s = sc.mission.duration_s;
  o.return_home = sc.mission.return_home;
  return o;
}

}  // namespace

MissionLoop::MissionLoop(const LoadedScenario& loaded, MissionComponents& c, const RunOptions& ro, Profiler* profiler,
                         const Stopwatch& wall)
    : scenario_(loaded.scenario),
      c_(c),
      run_options_(ro),
      profiler_(profiler),
      schedule_(Schedule::Of(scenario_.vehicle.integration_step_s, c.sensor->rate_hz(),
                             scenario_.mission.control_rate_hz, scenario_.mission.trajectory_rate_hz,
                             scenario_.mission.duration_s)),
      map_(MapStageOptions(scenario_, c.sensor_fov), scenario_.map, c.world.bounds, c.truth, c.planner.get(),
           c.path_planner.get(), profiler),
      navigator_(NavigatorOptions(scenario_, c.sensor_fov), c.path_planner.get(), &map_, profiler, c.initial.p),
      plant_(scenario_.vehicle, c.initial, *c.scene, scenario_.mission.stuck_timeout_s,
             !scenario_.mission.stop_on_collision),
      recorder_(scenario_, c.world, c.truth, map_, *c.planner, profiler, wall, ro.out_dir, ro.snapshot),
      goals_(GoalStageOptions(scenario_), c.planner.get(), &map_, &navigator_, &recorder_, profiler, c.initial.p,
             c.world.bounds),
      body_on_(BodyClearanceOn(scenario_)),
      body_(BodyClearanceOptions(scenario_, c.sensor_fov)) {
  map_.set_listener([this](double t, const MapUpdateTimes& times) {
    recorder_.OnMapFinished(times);
    navigator_.OnScanFinished(t, plant_.state(), map_.map());
  });
}

double MissionLoop::Run() {
  recorder_.RecordTrajectory(0.0, plant_.state());
  int64_t k = 0;
  for (; k < schedule_.total_steps; ++k) {
    const StepEnd e = Step(k);
    if (e == StepEnd::kEndNow) break;
    if (e == StepEnd::kEndAfterStep) {
      ++k;
      break;
    }
  }
  const double sim_time = schedule_.TimeOf(k);
  map_.Join(sim_time);
  recorder_.Finish(sim_time, plant_);
  return sim_time;
}

void MissionLoop::Sense(double t, const vehicle::State& s) {
  PointScan& scan = map_.ScanBuffer(scan_index_);
  {
    ScopedTimer timer(profiler_->stages.sensor);
    Stopwatch w;
    Iso3 T_world_sensor = Iso3::Identity();
    T_world_sensor.linear() = RotationRPY(s.roll, s.pitch, s.yaw);
    T_world_sensor.translation() = s.p;
    c_.sensor->ScanInto(T_world_sensor, t, scan_index_++, &scan);
    if (run_options_.profile) {
      scan_poses_.push_back({T_world_sensor, t});
      profiler_->at_scan.push_back(profiler_->stages);
    }
    profiler_->second.sensor += w.ElapsedSeconds();
  }
  if (body_on_) {
    ScopedTimer timer(profiler_->stages.control);
    body_.AddScan(scan, s.p);
  }
  map_.Submit(scan, s, t);
}

const std::vector<Vec3>& MissionLoop::ControllerPoints() const { return body_on_ ? body_points_ : map_.obstacles(); }

MissionLoop::StepEnd MissionLoop::Step(int64_t k) {
  const double t = schedule_.TimeOf(k);
  if (run_options_.stop_flag && run_options_.stop_flag->load(std::memory_order_relaxed)) {
    end_.status = EndStatus::kInterrupted;
    end_.reason = "interrupted by a signal";
    return StepEnd::kEndNow;
  }
  const vehicle::State& s = plant_.state();
  if (Schedule::Due(k, schedule_.sensor_every)) Sense(t, s);
  if (goals_.Tick(t, s, &end_)) return StepEnd::kEndNow;
  navigator_.SuperviseBlindEdge(t, s);
  if (navigator_.TakeGoalDropped()) goals_.PlanNow(t);
  navigator_.PlanIfNeeded(t, s);
  if (navigator_.TakeGoalDropped()) goals_.PlanNow(t);
  if (Schedule::Due(k, schedule_.control_every)) {
    ScopedTimer timer(profiler_->stages.control);
    Stopwatch w;
    if (body_on_) body_.Points(s.p, map_.clearance_boxes(), &body_points_);
    command_ = c_.controller->Compute(s, navigator_.reference(), ControllerPoints(), t);
    profiler_->second.control += w.ElapsedSeconds();
  }
  const StepEnd result = Fly(t);
  const int64_t k1 = k + 1;
  const double t1 = schedule_.TimeOf(k1);
  if (Schedule::Due(k1, schedule_.traj_every)) recorder_.RecordTrajectory(t1, plant_.state());
  while (recorder_.SnapshotDue(t1)) {
    map_.Join(t1);  // with or without a renderer: the same results
    recorder_.TakeDueSnapshot(t1);
  }
  if (Schedule::Due(k1, schedule_.log_every)) {
    // A row still pending (a sensor slower than 1 Hz: two rows beside one update) is filled first.
    if (recorder_.row_pending()) map_.Join(t1);
    recorder_.LogRow(t1, !run_options_.quiet && k1 % (60 * schedule_.log_every) == 0, plant_);
  }
  return result;
}

MissionLoop::StepEnd MissionLoop::Fly(double t) {
  ScopedTimer timer(profiler_->stages.dynamics);
  const double dt = schedule_.dt;
  const Plant::StepResult r = plant_.Step(command_, t, dt);
  const vehicle::State& after = plant_.state();
  navigator_.AddToTrail(after.p);
  if (r.collision) {
    if (GlobalLogLevel() == LogLevel::kDebug) TraceContact(t + dt, r.clearance_m);
    if (r.contact_began) RecordContact(t + dt);
    if (scenario_.mission.stop_on_collision) {
      end_.status = EndStatus::kCollision;
      char buf[160];
      std::snprintf(buf, sizeof buf, "collision at t=%.2f s, (%.2f, %.2f, %.2f), clearance %.3f m", t + dt, after.p.x(),
                    after.p.y(), after.p.z(), r.clearance_m);
      end_.reason = buf;
      return StepEnd::kEndAfterStep;
    }
  }
  if (r.stuck) {
    end_.status = EndStatus::kStuck;
    end_.reason = "moved less than 0.5 m in mission.stuck_timeout_s";
    return StepEnd::kEndAfterStep;
  }
  return StepEnd::kContinue;
}

// A contact's record for summary.json: the plant's Contact, and what the map held around it (the
// pending update is finished first, so the record shows the map the vehicle flew on next): the
// state of the rock point's voxel and of the vehicle's, the states of the 27 voxels around the rock
// point, whether the path planner called the vehicle's cell passable, the rock's elevation seen
// from the body (the sensor's vertical view is limited) and the nearest controller obstacle point.
void MissionLoop::RecordContact(double t_after) {
  const Contact& contact = plant_.contacts().back();
  map_.Join(t_after);
  const mapping::OccupancyMap& map = map_.map();
  const double res = map.resolution_m();
  int free = 0, occupied = 0, unknown = 0;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        switch (map.State(contact.rock + res * Vec3(dx, dy, dz))) {
          case mapping::VoxelState::kFree:
            ++free;
            break;
          case mapping::VoxelState::kOccupied:
            ++occupied;
            break;
          default:
            ++unknown;
            break;
        }
      }
  double near_m = std::numeric_limits<double>::infinity();
  for (const Vec3& o : ControllerPoints()) near_m = std::min(near_m, (o - contact.p).norm());
  const Vec3 d = contact.rock - contact.p;
  auto vec = [](const Vec3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); };
  nlohmann::json j;
  j["t_s"] = contact.t_s;
  j["position"] = vec(contact.p);
  j["velocity"] = vec(contact.v);
  j["clearance_m"] = contact.clearance_m;
  j["rock_point"] = vec(contact.rock);
  j["normal"] = vec(contact.normal);
  j["surface"] = contact.surface;
  j["rock_elevation_deg"] = std::atan2(d.z(), d.head<2>().norm()) * 180.0 / M_PI;
  j["rock_voxel"] = mapping::ToString(map.State(contact.rock));
  j["vehicle_voxel"] = mapping::ToString(map.State(contact.p));
  j["voxels_around_rock"] = {{"free", free}, {"occupied", occupied}, {"unknown", unknown}};
  j["path_cell_passable"] = std::isfinite(c_.path_planner->CellCostAt(contact.p));
  j["nearest_obstacle_point_m"] = std::isfinite(near_m) ? nlohmann::json(near_m) : nlohmann::json(nullptr);
  j["goal"] = navigator_.has_goal() ? (navigator_.going_home() ? "home" : "goal") : "none";
  contact_records_.push_back(j);
}

// What the vehicle touched and what it knew of it (--verbose): the nearest rock point and its
// elevation seen from the body (a VLP-16 sees +-15 deg), the map's state of its voxel (not while
// an update runs beside the flight), the controller's nearest obstacle point, the velocity and the
// reference.
void MissionLoop::TraceContact(double t_after, double clearance_m) const {
  const vehicle::State& after = plant_.state();
  Vec3 rock = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  c_.scene->ClosestDistance(after.p, Plant::kClearanceCapM, &rock);
  double near_m = std::numeric_limits<double>::infinity();
  Vec3 near_o = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  const std::vector<Vec3>& obstacles = ControllerPoints();
  for (const Vec3& o : obstacles)
    if ((o - after.p).norm() < near_m) near_m = (o - after.p).norm(), near_o = o;
  const Vec3 d = rock - after.p;
  const double elevation_deg = std::atan2(d.z(), d.head<2>().norm()) * 180.0 / M_PI;
  const char* state = map_.pending() ? "(map update pending)" : mapping::ToString(map_.map().State(rock));
  const control::Reference& reference = navigator_.reference();
  const Vec3 first =
      reference.path.empty() ? Vec3::Constant(std::numeric_limits<double>::quiet_NaN()) : reference.path.front();
  CB_DEBUG("t=" << t_after << " s: collision at (" << after.p.transpose() << ") v=(" << after.v.transpose()
                << "), clearance " << clearance_m << " m; rock (" << rock.transpose() << ") at elevation "
                << elevation_deg << " deg, its voxel " << state << "; nearest controller point (" << near_o.transpose()
                << ") at " << near_m << " m of " << obstacles.size() << "; reference " << reference.path.size()
                << " points from (" << first.transpose() << "), goal " << (navigator_.has_goal() ? "yes" : "no")
                << (navigator_.going_home() ? " (home)" : ""));
}

}  // namespace cb::sim
