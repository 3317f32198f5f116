// The exploration-planner seam, an interface because there are several implementations: REF
// (presets ref-paper and ref-code), the baselines (mbplanner, nearest-frontier, rapid-frontier)
// and the scripted waypoint list. Each registers itself by name (exploration/planner_registry.h);
// this header holds the interface only.
// A planner reads the map (with the voxels the last scans changed), the vehicle state and the
// time, and answers with a goal and the reason for it, or that exploration is finished. It does
// not fly the vehicle and does not plan paths: the mission loop hands the goal to the D*+ path
// planner and the controller. Like OMPL's Planner, one core pure-virtual method.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/geometry.h"
#include "vehicle/quadrotor.h"

namespace cb::mapping {
class OccupancyMap;
struct ChangeSet;
}  // namespace cb::mapping

namespace cb::exploration {

/// Where a sensor looks: elevations in [min_elevation_rad, max_elevation_rad] above the horizontal
/// and azimuths within half_azimuth_rad of the vehicle's heading (pi: all round).
struct SensorFov {
  double min_elevation_rad = -1.5707963267948966;
  double max_elevation_rad = 1.5707963267948966;
  double half_azimuth_rad = 3.141592653589793;
  /// Whether the direction d (world frame, from the sensor) lies inside, for heading yaw_rad.
  bool Contains(const Vec3& d, double yaw_rad) const;
};

/// What a planner sees at a planning call.
struct PlannerInput {
  double t_s = 0.0;                            // simulated time (s)
  vehicle::State state;                        // current vehicle state
  Vec3 home = Vec3::Zero();                    // mission start (m)
  Aabb bounds;                                 // exploration bounds (m)
  const mapping::OccupancyMap* map = nullptr;  // the current map (null when the mission maps nothing)
  double time_left_s = 0.0;                    // mission budget left (s)
  bool return_home = true;                     // mission.return_home: fly home before the budget ends
  bool goal_reached = false;                   // the previous goal was reached since the last call
  // The path planner found no path to the previous goal (unreachable, blocked): the planner should
  // choose another one. last_goal is that goal.
  bool goal_unreachable = false;
  Vec3 last_goal = Vec3::Zero();
};

/// A planner's answer.
struct Decision {
  enum class Kind {
    kGoal,      // fly to `goal`
    kHome,      // exploration over or budget nearly spent: fly home, then end the mission
    kFinished,  // nothing left to do (already home, or no goal at all)
    kKeep,      // keep the current goal (no new decision; costs nothing)
  };
  Kind kind = Kind::kKeep;
  Vec3 goal = Vec3::Zero();
  double goal_yaw_rad = 0.0;
  bool has_yaw = false;
  std::string reason;    // human-readable: why this goal (logged in the planner diagnostics)
  size_t frontiers = 0;  // size of the frontier set the decision was taken over (timeseries.csv)
};

class ExplorationPlanner {
 public:
  virtual ~ExplorationPlanner() = default;
  /// Decides the next goal. Called event-driven by the mission loop (goal reached, goal no longer
  /// useful, path blocked) and at least every planner.replan_period_s. Deterministic for its input.
  virtual Decision Plan(const PlannerInput& input) = 0;
  virtual std::string name() const = 0;

  /// Called after every scan is integrated, with the voxels it changed (valid during the call
  /// only) and the vehicle state at the scan: incremental structures (the frontier set) update
  /// here, so Plan never scans the whole map. The mission loop charges its time to the frontier
  /// stage. Default: nothing.
  virtual void OnMapUpdate(const mapping::OccupancyMap& map, const mapping::ChangeSet& changes,
                           const vehicle::State& state) {}

  /// Size of the planner's current frontier set (timeseries.csv `frontiers`); 0 if it has none.
  virtual size_t num_frontiers() const { return 0; }

  /// Positions of the current frontier set (world frame, m), for snapshots; empty if none.
  virtual std::vector<Vec3> FrontierPositions() const { return {}; }
};

/// What a mission gives a planner besides its options: runtime context, not YAML keys.
struct PlannerContext {
  /// The planner's own random stream of the run seed (sampling planners: mbplanner).
  uint64_t seed = 1;
  /// The sensor's field of view, in the vehicle's level, yaw-aligned frame (the mission derives it
  /// from the sensor's ray pattern). REF uses it to decide which frontiers the sensor can have
  /// seen. The default sees everywhere.
  SensorFov sensor_fov;
  /// The sensor's range (m; 0: not given).
  double sensor_max_range_m = 0.0;
  /// The scenario file the planner's options came from ("" when none): a plugin's relative library
  /// path is taken from its directory.
  std::string scenario_file;
};

}  // namespace cb::exploration
