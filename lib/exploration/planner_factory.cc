// MakePlanner: the one place that maps planner.name to an implementation. Each planner adds one
// branch here and, if it has options of its own, one sub-block to PlannerOptions (planner.h).
#include "core/error.h"
#include "exploration/frontier_baselines.h"
#include "exploration/mbplanner.h"
#include "exploration/planner.h"
#include "exploration/ref_planner.h"
#include "exploration/waypoint_planner.h"

namespace cb::exploration {

std::unique_ptr<ExplorationPlanner> MakePlanner(const PlannerOptions& options) {
  if (options.name == "waypoints") {
    if (options.waypoints.empty())
      throw InputError("", "planner.waypoints", "planner 'waypoints' needs at least one waypoint");
    return std::make_unique<WaypointPlanner>(options.waypoints, options.goal_tolerance_m);
  }
  if (options.name == "ref-paper" || options.name == "ref-code")
    return std::make_unique<RefPlanner>(options.name, options.ref, options.goal_tolerance_m);
  if (options.name == "mbplanner")
    return std::make_unique<MbPlanner>(options.mbplanner, options.goal_tolerance_m, options.seed);
  if (options.name == "nearest-frontier")
    return std::make_unique<NearestFrontierPlanner>(options.frontier, options.goal_tolerance_m);
  if (options.name == "rapid-frontier")
    return std::make_unique<RapidFrontierPlanner>(options.frontier, options.goal_tolerance_m);
  throw InputError("", "planner.name", "unknown planner '" + options.name + "'");
}

}  // namespace cb::exploration
