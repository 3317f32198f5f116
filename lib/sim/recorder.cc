#include "sim/recorder.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/log.h"
#include "exploration/planner.h"
#include "world/ground_truth.h"
#include "world/world.h"

namespace cb::sim {

Recorder::Recorder(const Scenario& scenario, const world::World& world, const world::GroundTruth& truth,
                   const MapStage& map, const exploration::ExplorationPlanner& planner, Profiler* profiler,
                   const Stopwatch& wall, std::filesystem::path out_dir, SnapshotHook snapshot)
    : scenario_(scenario),
      world_(world),
      truth_(truth),
      map_(map),
      planner_(planner),
      profiler_(profiler),
      wall_(wall),
      out_dir_(std::move(out_dir)),
      snapshot_(std::move(snapshot)),
      snapshot_times_(scenario.outputs.snapshots_s) {
  std::sort(snapshot_times_.begin(), snapshot_times_.end());
}

void Recorder::RecordTrajectory(double t, const vehicle::State& s) {
  trajectory_.push_back({t, s.p, s.roll, s.pitch, s.yaw, s.v});
}

void Recorder::FillRow(TimeseriesRow& r) {
  const mapping::OccupancyMap& map = map_.map();
  const mapping::VolumeStats vol = map.TrackedVolumes();
  r.explored_volume_m3 = vol.explored_volume_m3;
  r.free_volume_m3 = vol.free_volume_m3;
  r.occupied_volume_m3 = vol.occupied_volume_m3;
  r.coverage = truth_.reachable_voxels > 0
                   ? static_cast<double>(map_.free_reachable()) / static_cast<double>(truth_.reachable_voxels)
                   : 0.0;
  r.frontiers = static_cast<double>(frontiers_);
  r.surface_volume_m3 = map_.surface().volume_m3();
  r.map_memory_mb = static_cast<double>(map.MemoryBytes()) / (1024.0 * 1024.0);
  r.coverage_known = truth_.reachable_voxels > 0
                         ? static_cast<double>(map_.known_reachable()) / static_cast<double>(truth_.reachable_voxels)
                         : 0.0;
  const std::vector<double>& checkpoints = scenario_.mission.checkpoints_s;
  while (next_checkpoint_ < checkpoints.size() && checkpoints[next_checkpoint_] <= r.t_s + 1e-9) {
    checkpoints_.push_back({{"t_s", checkpoints[next_checkpoint_]},
                            {"explored_volume_m3", r.explored_volume_m3},
                            {"distance_m", r.distance_m},
                            {"coverage", r.coverage},
                            {"reached", true}});
    ++next_checkpoint_;
  }
  if (row_info_s_ >= 0)
    CB_INFO("t=" << row_info_s_ << " s, explored " << r.explored_volume_m3 << " m3, distance " << r.distance_m << " m");
  row_info_s_ = -1;
}

void Recorder::LogRow(double t, bool info, Plant& plant) {
  Stopwatch w;
  SecondTimes& second = profiler_->second;
  const vehicle::State& s = plant.state();
  TimeseriesRow r;
  r.t_s = t;
  r.distance_m = plant.distance_m();
  r.speed_mps = s.v.norm();
  r.yaw_rate_abs_rps = plant.TakeMeanYawRate();
  r.clearance_m = plant.Clearance();
  r.sensor_ms = second.sensor * 1e3;
  r.mapping_ms = second.mapping * 1e3;
  r.planner_ms = second.planner * 1e3;
  r.control_ms = second.control * 1e3;
  r.wall_s = wall_.ElapsedSeconds();
  r.actuation_effort = plant.effort().actuation_effort();
  r.yaw_effort = plant.effort().yaw_effort;
  series_.push_back(r);
  row_info_s_ = info ? static_cast<int64_t>(std::llround(t)) : -1;
  if (map_.pending())
    row_pending_ = true;
  else
    FillRow(series_.back());
  second = SecondTimes{};
  profiler_->stages.logging += w.ElapsedSeconds();
}

void Recorder::OnMapFinished(const MapUpdateTimes& u) {
  frontiers_ = u.frontiers;
  if (row_pending_) {
    // The update belongs to the pending row's second, as a join at the row would have counted it.
    Stopwatch w;
    TimeseriesRow& r = series_.back();
    r.mapping_ms += u.mapping_s() * 1e3;
    r.planner_ms += u.planner_s() * 1e3;
    FillRow(r);
    row_pending_ = false;
    profiler_->stages.logging += w.ElapsedSeconds();
  } else {
    SecondTimes& second = profiler_->second;
    second.mapping += u.mapping_s();
    second.planner += u.planner_s();
  }
}

bool Recorder::SnapshotDue(double t) const {
  return next_snapshot_ < snapshot_times_.size() && snapshot_times_[next_snapshot_] <= t + 1e-9;
}

void Recorder::TakeDueSnapshot(double t) {
  if (snapshot_) Snapshot(t);
  ++next_snapshot_;
}

void Recorder::Snapshot(double t) {
  Stopwatch w;
  std::vector<Vec3> positions;
  std::vector<double> times;
  positions.reserve(trajectory_.size());
  times.reserve(trajectory_.size());
  for (const auto& row : trajectory_) {
    positions.push_back(row.p);
    times.push_back(row.t_s);
  }
  SnapshotContext ctx;
  ctx.t_s = t;
  ctx.world = &world_;
  ctx.map = &map_.map();
  ctx.trajectory = &positions;
  ctx.trajectory_t_s = &times;
  ctx.frontiers = planner_.FrontierPositions();
  char name[64];
  std::snprintf(name, sizeof name, "snapshot_%06.1fs.png", t);
  ctx.png_path = out_dir_ / name;
  ctx.outputs = &scenario_.outputs;
  snapshot_(ctx);
  snapshots_.push_back({{"t_s", t}, {"file", name}});
  snapshot_wall_s_ += w.ElapsedSeconds();
}

void Recorder::Finish(double sim_time, Plant& plant) {
  if (next_snapshot_ < snapshot_times_.size() && snapshot_) Snapshot(sim_time);
  if (series_.empty() || series_.back().t_s < sim_time - 1e-9) LogRow(sim_time, false, plant);
  const std::vector<double>& checkpoints = scenario_.mission.checkpoints_s;
  for (; next_checkpoint_ < checkpoints.size(); ++next_checkpoint_)
    checkpoints_.push_back({{"t_s", checkpoints[next_checkpoint_]},
                            {"explored_volume_m3", series_.back().explored_volume_m3},
                            {"distance_m", series_.back().distance_m},
                            {"coverage", series_.back().coverage},
                            {"reached", false}});
}

}  // namespace cb::sim
