#include "exploration/waypoint_planner.h"

#include "core/error.h"
#include "exploration/planner_registry.h"

namespace cb::exploration {

WaypointPlanner::WaypointPlanner(std::vector<Vec3> waypoints, double goal_tolerance_m)
    : waypoints_(std::move(waypoints)), tolerance_m_(goal_tolerance_m) {}

Decision WaypointPlanner::Plan(const PlannerInput& in) {
  Decision d;
  const Vec3 p = in.state.p;
  // A waypoint the path planner could not reach is skipped, not retried forever.
  if (in.goal_unreachable && next_ < waypoints_.size() && (in.last_goal - waypoints_[next_]).norm() < 1e-9) {
    skipped_.push_back(next_);
    ++next_;
  }
  // Skip every waypoint already within tolerance (the first one may be the start itself).
  while (next_ < waypoints_.size() && (waypoints_[next_] - p).norm() < tolerance_m_) ++next_;
  if (next_ < waypoints_.size()) {
    d.kind = Decision::Kind::kGoal;
    d.goal = waypoints_[next_];
    d.reason = "scripted waypoint " + std::to_string(next_ + 1) + " of " + std::to_string(waypoints_.size());
    if (!skipped_.empty()) d.reason += " (" + std::to_string(skipped_.size()) + " skipped: no path)";
    return d;
  }
  if ((in.home - p).norm() < tolerance_m_ && homing_) {
    d.kind = Decision::Kind::kFinished;
    d.reason = "all waypoints flown and back home";
    return d;
  }
  homing_ = true;
  d.kind = Decision::Kind::kHome;
  d.goal = in.home;
  d.reason = "all waypoints flown: returning home";
  return d;
}

namespace {

const RegisterOptionBlock<Waypoints> kWaypointsBlock("waypoints", "scripted goals [x, y, z] (m), for name = waypoints");

const RegisterPlanner kWaypoints({
    .name = "waypoints",
    .description = "a scripted list of goals flown in order, then home (tests and demos; explores nothing)",
    .options_key = "waypoints",
    .make = [](const PlannerOptions& o, const PlannerContext&) -> std::unique_ptr<ExplorationPlanner> {
      return std::make_unique<WaypointPlanner>(o.block<Waypoints>("waypoints"), o.goal_tolerance_m);
    },
    .validate =
        [](const PlannerOptions& o, const std::string& file) {
          if (o.block<Waypoints>("waypoints").empty())
            throw InputError(file, "planner.waypoints", "planner 'waypoints' needs at least one waypoint");
        },
});

}  // namespace

}  // namespace cb::exploration
