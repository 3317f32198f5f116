// The exploration-planner seam (STYLE.md rule 5: an interface because there are several
// implementations): REF (presets ref-paper and ref-code), the baselines (mbplanner,
// nearest-frontier, rapid-frontier) and the scripted waypoint list used before and beside them.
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
#include "core/options.h"
#include "exploration/baseline_options.h"
#include "exploration/ref_options.h"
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
  double t_s = 0.0;                       // simulated time (s)
  vehicle::State state;                   // current vehicle state
  Vec3 home = Vec3::Zero();               // mission start (m)
  Aabb bounds;                            // exploration bounds (m)
  const mapping::OccupancyMap* map = nullptr;  // the current map (null when the mission maps nothing)
  double time_left_s = 0.0;               // mission budget left (s)
  bool return_home = true;                // mission.return_home: fly home before the budget ends
  bool goal_reached = false;              // the previous goal was reached since the last call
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
  std::string reason;  // human-readable: why this goal (logged in the planner diagnostics)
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

/// The `planner:` block of a scenario. Each planner reads the fields it uses; the shared ones here.
struct PlannerOptions {
  /// Which planner flies the mission: waypoints (the scripted list below, for tests and before
  /// exploration planners exist), ref-paper, ref-code, mbplanner, nearest-frontier, rapid-frontier.
  std::string name = "waypoints";
  /// Scripted goals for name = waypoints, in world coordinates (m), flown in order.
  std::vector<Eigen::Vector3d> waypoints;
  /// A goal counts as reached within this distance (m).
  double goal_tolerance_m = 1.0;
  /// Upper bound on the time between two planning calls (s).
  double replan_period_s = 1.0;
  /// REF's parameters, for name = ref-paper | ref-code (exploration/ref_options.h).
  RefOptions ref;
  /// mbplanner's parameters (exploration/baseline_options.h).
  MbplannerOptions mbplanner;
  /// nearest-frontier and rapid-frontier parameters (exploration/baseline_options.h).
  FrontierBaselineOptions frontier;
  /// Seed of the planner's sampling (mbplanner); not a YAML key: the mission loop fills it from
  /// the scenario seed.
  uint64_t seed = 1;
  /// The sensor's field of view, in the vehicle's level, yaw-aligned frame; not a YAML key: the
  /// mission loop fills it from the sensor's ray pattern (SensorFovOf). REF uses it to decide
  /// which frontiers the sensor can have seen. The default sees everywhere.
  SensorFov sensor_fov;

  template <class V>
  void Visit(V& v) {
    v("name", name, "exploration planner", Check::OneOf({"waypoints", "ref-paper", "ref-code", "mbplanner", "nearest-frontier", "rapid-frontier"}));
    v("waypoints", waypoints, "scripted goals [x, y, z] (m), for name = waypoints");
    v("goal_tolerance_m", goal_tolerance_m, "goal reached within this distance (m)", Check::Positive());
    v("replan_period_s", replan_period_s, "longest time between planning calls (s)", Check::Positive());
    v("ref", ref, "REF parameters (ref-paper, ref-code); -1 or empty: the preset's value");
    v("mbplanner", mbplanner, "mbplanner parameters (name = mbplanner)");
    v("frontier", frontier, "nearest-frontier and rapid-frontier parameters");
  }
};

/// Builds the planner named in options. Throws InputError for options it cannot use.
std::unique_ptr<ExplorationPlanner> MakePlanner(const PlannerOptions& options);

}  // namespace cb::exploration
