// The map stage of the mission loop: a scan's map update and everything that reads the updated map,
// in two groups of tasks that write only their own state:
//  1. the occupancy update (filter, ray casting into the octree) | the surface-volume tally, which
//     reads the scan only;
//  2. with the updated map, read-only: the reachable voxels newly known or free and the controller's
//     obstacle points | the exploration planner's frontiers (ExplorationPlanner::OnMapUpdate) |
//     the path planner's grid (DStarPlus::UpdateMap).
// timing.parallel_stages runs each group side by side (the results are the same). Without
// timing.map_pipeline the update is finished within the scan's step; with it, it runs beside the
// flight and is finished where its results are next read (Join, at the next scan, a planning call,
// a path plan, a log row, a snapshot or the end), so results depend only on where the reads are,
// never on how long the update took. Until then the controller flies on the previous map plus the
// new scan's returns near the vehicle.
//
// A finished update is handed to the listener (the loop's: the recorder's pending row and the
// navigator's per-scan path checks), which runs on the main thread at the join.
#pragma once

#include <tbb/task_group.h>

#include <functional>
#include <vector>

#include "core/geometry.h"
#include "core/point_scan.h"
#include "mapping/occupancy_map.h"
#include "sim/body_clearance.h"
#include "sim/profiler.h"
#include "vehicle/quadrotor.h"

namespace cb::exploration {
class ExplorationPlanner;
}
namespace cb::planning {
class DStarPlus;
}
namespace cb::world {
struct GroundTruth;
}

namespace cb::sim {

/// The wall times of one finished update's parts (s), for the log row they belong to.
struct MapUpdateTimes {
  double integrate_s = 0, surface_s = 0, tally_s = 0, frontiers_s = 0, path_map_s = 0;
  size_t frontiers = 0;  // the planner's frontier count after the update
  double mapping_s() const { return integrate_s + surface_s + tally_s; }
  double planner_s() const { return frontiers_s + path_map_s; }
};

class MapStage {
 public:
  struct Options {
    bool pipeline = true;         // timing.map_pipeline
    bool parallel_stages = true;  // timing.parallel_stages
    double resolution_m = 0.5;    // map.resolution_m
    // mission.safety = body_clearance: the update also gathers the boxes the body keeps clear of
    // (sim/body_clearance.h), the unknown ones within this distance of the vehicle (m; 0: none).
    double clearance_unknown_half_edge_m = 0.0;
  };
  // Obstacle points handed to the controller: occupied voxel centres in a cube of this half-edge
  // around the vehicle (m). Larger than any potential field's influence radius plus a control
  // period of travel.
  static constexpr double kObstacleHalfEdgeM = 3.0;

  /// Called with each finished update, on the main thread: the time of the join and the update's
  /// parts' wall times.
  using Listener = std::function<void(double t, const MapUpdateTimes& times)>;

  /// The planner, the path planner and the ground truth must outlive the stage.
  MapStage(const Options& options, const mapping::MapOptions& map_options, const Aabb& tracked_bounds,
           const world::GroundTruth& truth, exploration::ExplorationPlanner* planner, planning::DStarPlus* path_planner,
           Profiler* profiler);
  /// Waits for an update still running (an exception that leaves the loop must not destroy the
  /// state it works on under it).
  ~MapStage();
  MapStage(const MapStage&) = delete;
  MapStage& operator=(const MapStage&) = delete;

  void set_listener(Listener listener) { listener_ = std::move(listener); }

  /// The buffer the next scan is cast into: with the pipeline, not the one a pending update reads.
  PointScan& ScanBuffer(uint64_t scan_index) { return scans_[options_.pipeline ? scan_index % 2 : 0]; }

  /// Submits a scan taken with the vehicle in `state` at t. Without the pipeline the update is
  /// finished before this returns; with it the previous update is joined first and this one
  /// starts beside the flight.
  void Submit(const PointScan& scan, const vehicle::State& state, double t);

  /// Finishes the pending update, if any (map_pipeline). Called wherever the loop next reads what
  /// the update writes (the map, the frontiers, the path planner's grid, the volume tallies).
  void Join(double t, JoinSite site = JoinSite::kElsewhere);
  bool pending() const { return pending_; }

  /// Read only with no update pending (Join first).
  const mapping::OccupancyMap& map() const { return map_; }
  const mapping::SurfaceVolume& surface() const { return surface_; }
  /// Ground-truth reachable voxels the map knows (coverage_known).
  int64_t known_reachable() const { return known_reachable_; }
  /// Ground-truth reachable voxels the map holds free (coverage).
  int64_t free_reachable() const { return free_reachable_; }
  /// The controller's obstacle points: the map's occupied voxels near the vehicle at the last
  /// finished update, plus (with the pipeline) the newest scan's returns near it.
  const std::vector<Vec3>& obstacles() const { return obstacles_; }
  /// With Options::clearance_unknown_half_edge_m: the occupied leaves and the unknown voxels on the
  /// free space's boundary around the vehicle at the last finished update (GatherClearanceBoxes).
  const std::vector<ClearanceBox>& clearance_boxes() const { return boxes_; }

 private:
  void Update();                         // the two groups of tasks
  void Finish(double t, double main_s);  // applies what they found

  Options options_;
  mapping::OccupancyMap map_;
  mapping::SurfaceVolume surface_;
  const world::GroundTruth& truth_;
  exploration::ExplorationPlanner* planner_;
  planning::DStarPlus* path_planner_;
  Profiler* profiler_;
  Listener listener_;

  PointScan scans_[2];
  int64_t known_reachable_ = 0;
  int64_t free_reachable_ = 0;
  std::vector<Vec3> obstacles_, next_obstacles_;
  std::vector<ClearanceBox> boxes_, next_boxes_;
  std::vector<Vec3> map_obstacles_;   // map_pipeline: the map's obstacle points after the last joined scan
  std::vector<uint64_t> scan_codes_;  // map_pipeline: the voxels of this scan's returns near the vehicle
  std::vector<octomap::OcTreeKey> changed_keys_;
  std::vector<Vec3f> returns_;  // the scan's returns within the insertion range
  // The update in flight: its scan, the vehicle at the scan (a copy: with the pipeline the flight
  // goes on), its change set and its parts' times.
  const PointScan* scan_ = nullptr;
  vehicle::State state_;
  const mapping::ChangeSet* changes_ = nullptr;
  MapUpdateTimes times_;
  bool pending_ = false;  // Update() ran (or runs) and Finish() has not
  tbb::task_group tasks_;
};

}  // namespace cb::sim
