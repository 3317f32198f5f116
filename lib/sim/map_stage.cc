#include "sim/map_stage.h"

#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <limits>

#include "core/timer.h"
#include "exploration/planner.h"
#include "mapping/obstacle_points.h"
#include "planning/dstar_plus.h"
#include "world/ground_truth.h"

namespace cb::sim {

MapStage::MapStage(const Options& options, const mapping::MapOptions& map_options, const Aabb& tracked_bounds,
                   const world::GroundTruth& truth, exploration::ExplorationPlanner* planner,
                   planning::DStarPlus* path_planner, Profiler* profiler)
    : options_(options),
      map_(map_options),
      surface_(0.5),
      truth_(truth),
      planner_(planner),
      path_planner_(path_planner),
      profiler_(profiler) {
  map_.SetTrackedBounds(tracked_bounds);
}

MapStage::~MapStage() {
  try {
    tasks_.wait();
  } catch (...) {
  }
}

void MapStage::Update() {
  MapUpdateTimes& u = times_;
  auto integrate = [&] {
    Stopwatch w;
    changes_ = &map_.Integrate(*scan_);
    u.integrate_s = w.ElapsedSeconds();
  };
  auto tally_surface = [&] {
    Stopwatch w;
    surface_.Add(*scan_);
    u.surface_s = w.ElapsedSeconds();
  };
  auto tally_known = [&] {
    Stopwatch w;
    for (const auto& key : changes_->newly_known)
      if (truth_.At(map_.Center(key)) == world::GroundTruth::kReachable) {
        ++known_reachable_;
        if (map_.State(key) == mapping::VoxelState::kFree) ++free_reachable_;
      }
    // A known voxel that changed state went from occupied to free or back (the lists are disjoint).
    for (const auto& key : changes_->state_changed)
      if (truth_.At(map_.Center(key)) == world::GroundTruth::kReachable)
        free_reachable_ += map_.State(key) == mapping::VoxelState::kFree ? 1 : -1;
    next_obstacles_ = mapping::NearbyOccupied(map_, state_.p, kObstacleHalfEdgeM);
    if (options_.clearance_unknown_half_edge_m > 0.0)
      next_boxes_ = GatherClearanceBoxes(map_, state_.p, kObstacleHalfEdgeM, options_.clearance_unknown_half_edge_m);
    u.tally_s = w.ElapsedSeconds();
  };
  auto update_frontiers = [&] {
    Stopwatch w;
    planner_->OnMapUpdate(map_, *changes_, state_);
    u.frontiers = planner_->num_frontiers();
    u.frontiers_s = w.ElapsedSeconds();
  };
  auto update_path_map = [&] {
    Stopwatch w;
    changed_keys_.clear();
    changed_keys_.insert(changed_keys_.end(), changes_->newly_known.begin(), changes_->newly_known.end());
    changed_keys_.insert(changed_keys_.end(), changes_->state_changed.begin(), changes_->state_changed.end());
    path_planner_->UpdateMap(map_.tree(), changed_keys_);
    // The returns the map inserted as hits (those within the insertion range), for the path
    // planner's clearance from returns in voxels the map calls free.
    if (!path_planner_->options().return_clearance) {
      u.path_map_s = w.ElapsedSeconds();
      return;
    }
    returns_.clear();
    const double range = std::min(map_.options().insert_range_m, map_.options().crop_max_range_m);
    const double min_range = map_.options().crop_min_range_m;
    const Vec3f origin = scan_->origin_world().cast<float>();
    for (size_t i = 0; i < scan_->size(); ++i) {
      if (scan_->hit[i] != PointScan::kReturn) continue;
      const double d2 = (scan_->points_world[i] - origin).squaredNorm();
      if (d2 <= range * range && d2 >= min_range * min_range) returns_.push_back(scan_->points_world[i]);
    }
    path_planner_->AddReturns(map_.tree(), returns_);
    u.path_map_s = w.ElapsedSeconds();
  };
  if (options_.parallel_stages) {
    tbb::parallel_invoke(integrate, tally_surface);
    tbb::parallel_invoke(tally_known, update_frontiers, update_path_map);
  } else {
    integrate();
    tally_surface();
    tally_known();
    update_frontiers();
    update_path_map();
  }
}

void MapStage::Submit(const PointScan& scan, const vehicle::State& state, double t) {
  StageTimes& st = profiler_->stages;
  if (options_.pipeline) {
    // This scan's returns near the vehicle are keyed first (that needs no map), then the previous
    // scan's update is finished (it ran beside the flight since its scan, and beside this raycast),
    // then those voxels join the controller's obstacle points at once, and this scan's map update
    // starts beside the flight.
    {
      ScopedTimer timer(st.control);
      mapping::ScanObstacleCodes(scan, state.p, options_.resolution_m, kObstacleHalfEdgeM, &scan_codes_);
    }
    Join(t, JoinSite::kAtScan);
    {
      ScopedTimer timer(st.control);
      obstacles_ = map_obstacles_;
      mapping::AppendScanObstacles(map_, scan_codes_, state_.p, kObstacleHalfEdgeM, &obstacles_);
    }
    state_ = state;
    scan_ = &scan;
    pending_ = true;
    if (options_.parallel_stages)
      tasks_.run([this] { Update(); });
    else
      Update();  // the same updates in the same order, one after another
    return;
  }
  state_ = state;
  scan_ = &scan;
  Stopwatch group_watch;
  Update();
  pending_ = true;
  Finish(t, group_watch.ElapsedSeconds());
}

void MapStage::Join(double t, JoinSite site) {
  if (!pending_) return;
  Stopwatch w;
  if (options_.parallel_stages) tasks_.wait();
  if (options_.pipeline && options_.parallel_stages) profiler_->stages.AddMapWait(site, w.ElapsedSeconds());
  // Run in line (parallel_stages false), it took the main thread its whole time: no overlap.
  Finish(t, options_.parallel_stages ? w.ElapsedSeconds() : std::numeric_limits<double>::infinity());
}

// `main_s`: the wall time the main thread spent on the update (waiting for it or running it); what
// the update's parts took beyond it ran beside other work (the profile's overlap).
void MapStage::Finish(double t, double main_s) {
  if (!pending_) return;
  pending_ = false;
  (options_.pipeline ? map_obstacles_ : obstacles_).swap(next_obstacles_);
  boxes_.swap(next_boxes_);
  StageTimes& st = profiler_->stages;
  const MapUpdateTimes& u = times_;
  const double task_s = u.integrate_s + u.surface_s + u.tally_s + u.frontiers_s + u.path_map_s;
  st.overlap += std::max(0.0, task_s - main_s);
  st.filter += changes_->filter_s;
  st.mapping += u.integrate_s + u.surface_s + u.tally_s;
  st.frontiers += u.frontiers_s;
  st.path_map += u.path_map_s;
  if (listener_) listener_(t, u);
}

}  // namespace cb::sim
