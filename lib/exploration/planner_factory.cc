// MakePlanner: the one place that maps planner.name to an implementation. Each planner adds one
// branch here and, if it has options of its own, one sub-block to PlannerOptions (planner.h).
#include <cmath>

#include "core/error.h"
#include "exploration/frontier_baselines.h"
#include "exploration/mbplanner.h"
#include "exploration/planner.h"
#include "exploration/ref_planner.h"
#include "exploration/waypoint_planner.h"

namespace cb::exploration {

bool SensorFov::Contains(const Vec3& d, double yaw_rad) const {
  const double horiz = std::hypot(d.x(), d.y());
  const double elevation = std::atan2(d.z(), horiz);
  if (elevation < min_elevation_rad || elevation > max_elevation_rad) return false;
  if (half_azimuth_rad >= kPi || horiz == 0.0) return true;
  return std::abs(WrapAngle(std::atan2(d.y(), d.x()) - yaw_rad)) <= half_azimuth_rad;
}

std::unique_ptr<ExplorationPlanner> MakePlanner(const PlannerOptions& options) {
  if (options.name == "waypoints") {
    if (options.waypoints.empty())
      throw InputError("", "planner.waypoints", "planner 'waypoints' needs at least one waypoint");
    return std::make_unique<WaypointPlanner>(options.waypoints, options.goal_tolerance_m);
  }
  if (options.name == "ref-paper" || options.name == "ref-code")
    return std::make_unique<RefPlanner>(options.name, options.ref, options.goal_tolerance_m, options.sensor_fov);
  if (options.name == "mbplanner")
    return std::make_unique<MbPlanner>(options.mbplanner, options.goal_tolerance_m, options.seed);
  if (options.name == "nearest-frontier")
    return std::make_unique<NearestFrontierPlanner>(options.frontier, options.goal_tolerance_m);
  if (options.name == "rapid-frontier")
    return std::make_unique<RapidFrontierPlanner>(options.frontier, options.goal_tolerance_m);
  throw InputError("", "planner.name", "unknown planner '" + options.name + "'");
}

}  // namespace cb::exploration
