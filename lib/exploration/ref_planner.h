// REF, the Rapid Exploration Framework: its paper's Algorithm 2, frontier classification into Local
// and Global and the next best frontier (NBF), on top of the safe frontier set of Algorithm 1
// (exploration/frontiers.h), plus homing. Presets ref-paper and ref-code (exploration/ref_options.h
// says what each fills).
//
// Per planning call:
//   C  = safe frontiers SF (with new_frontiers_beyond_r, only those born as safe frontiers beyond
//        r of the sensor and safe ever since, the code's frontier list), minus the "seen" ones (within the cleaning
//        radius r of the MAV and, with seen_in_fov, inside the sensor's field of view, now or, with forget_seen, at any
//        scan so far), minus goals reached (seen_in_fov), minus those near a goal the path planner could not reach
//        (blacklist), restricted to the exploration bounds;
//   alpha = atan2(f_y - C_y, f_x - C_x) - psi wrapped to [-pi, pi];
//   gamma = atan2(f_z - C_z, horizontal distance) (our reading, see ref_options.h);
//   L  = { f in C : |alpha| < H_theta/2, |gamma| < V_beta/2 (if V_beta > 0), ||f - C|| < local
//        range (if set) }, G = C \ L;
//   NBF = argmin over L of the local cost 1/(W_o d_obs) + W_h |alpha| if L is not empty, else
//        argmin over G of the global cost W_h |alpha| + W_z |f_z - C_z| + W_d ||f - C||;
//        ties broken by key. The ref-code preset replaces both choices (sector / distance), with
//        the z band of planner.ref.z_band.
//   C empty (L and G empty) -> kHome: the mission loop plans home with D*+ and ends there.
// Goal keeping (planner.ref.goal_policy): "hysteresis" keeps a goal (kKeep) while it stays a
// valid candidate, so a slightly better frontier never makes the vehicle turn back and forth, and
// replaces it when reached, no longer a safe frontier, seen (within r) or blacklisted; "accept"
// (the code) replaces it only once the MAV is within goal_acceptance_m of it; "reselect" (the
// paper) takes the argmin at every planning call (kKeep when that is the current goal).
//
// It does not plan paths or fly; it does not know mission.return_home (see budget_home).
#pragma once

#include <string>
#include <unordered_set>
#include <vector>

#include "exploration/frontiers.h"
#include "exploration/planner.h"
#include "exploration/ref_options.h"

namespace cb::exploration {

/// The terms of one frontier's evaluation (for diagnostics and tests).
struct FrontierScore {
  Vec3 position = Vec3::Zero();
  uint64_t key = 0;
  double alpha_rad = 0.0;
  double gamma_rad = 0.0;
  double distance_m = 0.0;
  double d_obs_m = 0.0;  // only evaluated for local cost candidates
  double cost = 0.0;
  bool local = false;
};

/// Sizes and the choice of one selection (Decision.reason prints it).
struct SelectionStats {
  size_t frontiers = 0;    // |F|
  size_t safe = 0;         // |SF|
  size_t candidates = 0;   // |C|
  size_t local = 0;        // |L|
  size_t global = 0;       // |G|
  size_t seen = 0;         // safe frontiers excluded as seen
  size_t blacklisted = 0;  // excluded near unreachable goals
  bool found = false;
  FrontierScore chosen;
};

class RefPlanner final : public ExplorationPlanner {
 public:
  /// `preset` is ref-paper or ref-code; `options` are resolved against it (RefOptions::Resolve).
  /// `fov` is the sensor's field of view (RefOptions::seen_in_fov); the default sees everywhere.
  RefPlanner(const std::string& preset, const RefOptions& options, double goal_tolerance_m,
             const SensorFov& fov = SensorFov());

  Decision Plan(const PlannerInput& input) override;
  std::string name() const override { return preset_; }
  void OnMapUpdate(const mapping::OccupancyMap& map, const mapping::ChangeSet& changes,
                   const vehicle::State& state) override;
  size_t num_frontiers() const override { return frontiers_.num_safe(); }
  /// The safe frontiers' voxel centres (sorted by key), from the map of the last OnMapUpdate.
  std::vector<Vec3> FrontierPositions() const override;

  /// Algorithm 2's selection alone, at the vehicle state, over the current sets (no goal keeping,
  /// no homing). Exposed for tests and the benchmark.
  SelectionStats Select(const mapping::OccupancyMap& map, const vehicle::State& state, const Aabb& bounds,
                        double t_s) const;
  /// The same selection over an explicit safe-frontier list (packed keys, e.g. the whole-map pass
  /// FrontierSet::WholeMap(map, options, true): the paper's regenerate-every-update mode, the
  /// benchmark's plain alternative). |F| and |SF| in the stats are the list's size.
  SelectionStats SelectFrom(const mapping::OccupancyMap& map, const std::vector<uint64_t>& safe_keys,
                            const vehicle::State& state, const Aabb& bounds, double t_s) const;

  /// Recomputes the frontier set from a map built without this planner's OnMapUpdate (tests).
  /// Such a map has no scan history, so every safe frontier counts as born beyond r
  /// (RefOptions::new_frontiers_beyond_r).
  void RebuildFrontiers(const mapping::OccupancyMap& map) {
    map_ = &map;
    frontiers_.Rebuild(map);
    born_.clear();
    for (uint64_t k : frontiers_.SafeFrontiers()) born_.insert(k);
  }
  const FrontierSet& frontiers() const { return frontiers_; }
  const RefOptions& options() const { return options_; }

 private:
  bool IsCandidate(const mapping::OccupancyMap& map, uint64_t key, const Vec3& p, const vehicle::State& state,
                   const Aabb& bounds, double t_s, SelectionStats* stats) const;
  // Within the cleaning radius and (seen_in_fov) inside the sensor's field of view.
  bool Sees(const Vec3& p, const vehicle::State& state) const;
  double LocalCost(const FrontierScore& s) const;
  // The selection core: `for_each(fn)` calls fn(const octomap::OcTreeKey&) for each safe frontier.
  template <class ForEach>
  SelectionStats SelectImpl(const mapping::OccupancyMap& map, ForEach&& for_each, const vehicle::State& state,
                            const Aabb& bounds, double t_s) const;

  struct Blacklisted {
    Vec3 p;
    double until_s;
  };

  std::string preset_;
  RefOptions options_;
  double goal_tolerance_m_;
  SensorFov fov_;
  FrontierSet frontiers_;
  const mapping::OccupancyMap* map_ = nullptr;  // the map of the last OnMapUpdate
  std::unordered_set<uint64_t> seen_;           // forget_seen: frontiers once seen (Sees)
  std::unordered_set<uint64_t> reached_;        // seen_in_fov: goal frontiers the MAV reached
  // new_frontiers_beyond_r: the code's frontier list, the voxels that were safe frontiers beyond r
  // of the sensor at the scan that first made them known, and have been ever since.
  std::unordered_set<uint64_t> born_;
  std::vector<Blacklisted> blacklist_;
  bool have_goal_ = false;
  uint64_t goal_key_ = 0;
  Vec3 goal_ = Vec3::Zero();
  bool homing_ = false;
  int home_failures_ = 0;
  static constexpr int kHomeRetries = 5;
  size_t decisions_ = 0;
};

}  // namespace cb::exploration
