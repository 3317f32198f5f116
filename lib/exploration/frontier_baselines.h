// Two classic frontier baselines, run through the same ExplorationPlanner interface,
// frontier set, D*+ and controller as REF so that only the choice of goal differs:
//   - nearest-frontier (Yamauchi 1997, "A frontier-based approach for autonomous exploration"):
//     fly to the frontier with the lowest path cost from the vehicle;
//   - rapid-frontier (Cieslewski, Kaufmann, Scaramuzza 2017, "Rapid exploration with multi-rotors:
//     a frontier selection method for high speed flight"): among the frontiers in the field of
//     view, fly to the one that needs the least change of velocity; when none is in view, fall
//     back to the nearest frontier.
//
// Frontiers are REF's safe frontier set (frontiers.h, kept incrementally in OnMapUpdate), built
// with planner.frontier's k and m.
//
// Path costs (our choice, justified): a Dijkstra over known free voxels from the vehicle's voxel
// (26-connected, edge length in metres; voxels whose nearest occupied voxel centre is closer than
// clearance_m are excluded; bounded at max_path_length_m). One search from the vehicle gives the
// cost to every frontier at once and can stop at the first frontier it pops, which is exactly the
// nearest one; D*+ is rooted at the goal and would need one search per candidate. The cost is path
// length through known free space, not D*+'s risk-weighted cost; D*+ then flies the chosen goal.
//
// Velocity change for rapid-frontier (our reading of Cieslewski et al.'s "minimum change of
// velocity"): at constant speed |v|, reaching frontier f means turning v into |v|·(f − p)/‖f − p‖,
// a change of 2|v|·sin(α/2) with α the angle between v and f − p; it is monotone in α, so the
// choice is the frontier of smallest α (ties: nearer, then lower key). The field of view is the
// cone of half-angle fov_half_angle_deg around the flight direction (velocity, or heading when
// slower than min_speed_mps) within fov_range_m, and the frontier must be reachable (finite
// Dijkstra cost) so that a frontier behind a thin wall is not chosen.
//
// What they are not: no information gain, no yaw planning, no global tour.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "core/geometry.h"
#include "exploration/baseline_options.h"
#include "exploration/frontiers.h"
#include "exploration/planner.h"

namespace cb::mapping {
class OccupancyMap;
}

namespace cb::exploration {

/// Bounded Dijkstra over the known free voxels of an OccupancyMap, from one start point.
class FreeSpaceDijkstra {
 public:
  FreeSpaceDijkstra(double clearance_m, double max_path_length_m)
      : clearance_m_(clearance_m), max_length_m_(max_path_length_m) {}

  /// Runs from `start` (its voxel is admitted even if not clear). When stop(packed_key) returns
  /// true for a popped voxel, the search stops and returns that key; otherwise it runs to the bound
  /// and returns UINT64_MAX. Pops in (cost, packed key) order, so the result is deterministic.
  uint64_t Run(const mapping::OccupancyMap& map, const Aabb& bounds, const Vec3& start,
               const std::function<bool(uint64_t)>& stop);
  /// Same without a stop rule: costs to everything within the bound.
  void RunAll(const mapping::OccupancyMap& map, const Aabb& bounds, const Vec3& start) {
    Run(map, bounds, start, [](uint64_t) { return false; });
  }
  /// Path length (m) to a voxel settled by the last run; +inf if not reached.
  double Cost(uint64_t packed_key) const;
  size_t settled() const { return settled_.size(); }

 private:
  bool Passable(const mapping::OccupancyMap& map, const Aabb& bounds, const octomap::OcTreeKey& k);
  double clearance_m_, max_length_m_;
  std::unordered_map<uint64_t, float> settled_;
  std::unordered_map<uint64_t, uint8_t> passable_;  // per run
};

/// Shared machinery of both baselines: the frontier set, blacklisting, homing.
class FrontierBaseline : public ExplorationPlanner {
 public:
  FrontierBaseline(const FrontierBaselineOptions& options, double goal_tolerance_m);
  void OnMapUpdate(const mapping::OccupancyMap& map, const mapping::ChangeSet& changes,
                   const vehicle::State& state) override;
  size_t num_frontiers() const override { return frontiers_.num_safe(); }
  const FrontierSet& frontiers() const { return frontiers_; }

  /// The nearest frontier by path cost (packed key), UINT64_MAX if none is reachable.
  uint64_t NearestFrontier(const PlannerInput& in);

 protected:
  bool Candidate(const mapping::OccupancyMap& map, const Aabb& bounds, const Vec3& p, uint64_t key) const;
  /// Common front part of Plan(): homing, blacklisting, keeping the goal. Returns true when `d` is
  /// the answer.
  bool Preamble(const PlannerInput& in, Decision* d);
  Decision GoTo(const PlannerInput& in, uint64_t key, const std::string& why);

  FrontierBaselineOptions opt_;
  double goal_tolerance_m_;
  FrontierSet frontiers_;
  FreeSpaceDijkstra dijkstra_;
  std::unordered_set<uint64_t> blacklist_;  // frontiers the path planner could not reach, or reached
  std::vector<Vec3> unreachable_;           // unreachable goals (blacklist_radius_m around each)
  bool have_goal_ = false, homing_ = false;
  uint64_t goal_key_ = 0;
};

class NearestFrontierPlanner final : public FrontierBaseline {
 public:
  using FrontierBaseline::FrontierBaseline;
  Decision Plan(const PlannerInput& input) override;
  std::string name() const override { return "nearest-frontier"; }
};

class RapidFrontierPlanner final : public FrontierBaseline {
 public:
  using FrontierBaseline::FrontierBaseline;
  Decision Plan(const PlannerInput& input) override;
  std::string name() const override { return "rapid-frontier"; }
  /// The frontier in view needing the least velocity change (packed key), UINT64_MAX if none.
  uint64_t InViewFrontier(const PlannerInput& in);
  /// Flight direction used for the field of view (unit).
  Vec3 FlightDirection(const vehicle::State& s) const;
};

}  // namespace cb::exploration
