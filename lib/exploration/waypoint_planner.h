// A scripted planner: flies a fixed list of waypoints (planner.waypoints) in order, then goes
// home. A test and demo tool: it exercises the whole sensing-mapping-control pipeline with a known
// route. It explores nothing on purpose.
#pragma once

#include <vector>

#include "exploration/planner.h"

namespace cb::exploration {

/// The planner.waypoints block: goals [x, y, z] in world coordinates (m).
using Waypoints = std::vector<Eigen::Vector3d>;

class WaypointPlanner final : public ExplorationPlanner {
 public:
  WaypointPlanner(std::vector<Vec3> waypoints, double goal_tolerance_m);
  Decision Plan(const PlannerInput& input) override;
  std::string name() const override { return "waypoints"; }

 private:
  std::vector<Vec3> waypoints_;
  double tolerance_m_;
  size_t next_ = 0;
  std::vector<size_t> skipped_;  // waypoints dropped because no path reached them
  bool homing_ = false;
};

}  // namespace cb::exploration
