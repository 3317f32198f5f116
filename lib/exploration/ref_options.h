// The `planner.ref:` block: every parameter of REF (the Rapid Exploration Framework) for its two
// presets, planner.name = ref-paper (the paper's formulas) and ref-code (what the authors' public
// code, LTU-RAI/REF, does where it differs from the paper). Light on purpose (no OctoMap):
// planner.h includes it so the scenario schema knows the block.
//
// How presets and user values combine: fields whose right value differs between the presets
// default to a sentinel (-1, or "" for strings) meaning "the preset's value"; Resolve() fills the
// sentinels from the preset, and any value the user wrote wins. Fields shared by both presets carry
// their real default. The values each preset fills are listed in the field comments as
// "paper / code".
//
// Where the paper gives no number (it gives none for k, m, r, H_theta, V_beta or any weight), the
// ref-paper preset takes the authors' code value when one exists and otherwise a value chosen here
// and said so.
#pragma once

#include <string>

#include "core/options.h"

namespace cb::exploration {

struct RefOptions {
  // ---- Safe frontiers (Algorithm 1).
  /// k: minimum unknown voxels among the 26 neighbours (paper / code: 10 / 10. The code's value is
  /// its launch file's (its code default is 18); the paper gives none, so ref-paper takes the
  /// code's). -1: preset.
  int min_unknown_neighbors = -1;
  /// m: risk margin in voxels, no occupied voxel within it (paper / code: 1 / 1; code: "no occupied
  /// neighbour"; the paper gives no value; 1 voxel = 0.5 m at 0.5 m already covers the 0.4 m vehicle
  /// radius, and D*+ keeps its own risk margin; m = 2 rejects nearly every frontier in narrow
  /// passages, such as the small cave's, and exploration ends at once). -1: preset.
  int risk_margin_voxels = -1;
  /// r: cleaning radius (m): frontiers within it of the MAV are "seen" (paper / code: 8 / 8; the
  /// paper only requires r < R, R the map's insertion range (10 m); ref-paper takes the code's
  /// launch value). -1: preset.
  double cleaning_radius_m = -1.0;
  /// Seen frontiers deleted for good: once within r of the MAV at any scan, a frontier is never a
  /// candidate again. true by default, for both presets: the paper's text (Sec. III: "if a frontier
  /// lie inside this sphere, the frontier is marked as seen and such frontier is deleted from F")
  /// and the authors' code (a persistent frontier list; each scan erases the listed frontiers
  /// closer than r to the sensor, and only newly known voxels are added back) both delete for good.
  /// false: a frontier is excluded only while it is within r (a literal reading of Algorithm 1,
  /// which regenerates F from the whole octree each update); then frontiers the LiDAR cannot
  /// resolve (outside its vertical FOV, behind a lip) draw the MAV back again and again once it
  /// has left them, and exploration stalls.
  bool forget_seen = true;
  /// Seen means the sensor looked: a frontier within r counts as seen only when it also lies
  /// inside the sensor's field of view from the MAV (for the VLP-16, within +-15 deg of the
  /// horizontal). The paper marks every frontier within r seen, which assumes the sensor sees all
  /// round within r; a VLP-16 does not see steeply below or above it, so the frontiers at the lip
  /// of a descending ramp or under a chimney would be deleted unseen as the MAV passed over them,
  /// and the branch behind them never explored. Those frontiers stay candidates (Global ones,
  /// outside V_beta) until seen or reached. A goal frontier the MAV reaches is deleted even if it
  /// still borders unknown space, as Yamauchi (1997) lists frontiers it cannot resolve, so one the
  /// sensor cannot resolve from anywhere near draws the MAV at most once. The rule is ours, so it
  /// is off by default (both presets): false is the paper's rule and the code's, which clean every
  /// frontier within r in every direction; true: the project's view-limited rule.
  bool seen_in_fov = false;
  /// Which voxels can become frontiers: as in the authors' code (exploration.cpp:305-334 with the
  /// distance test at :611-617; the paper: "new frontiers will always be generated at distance
  /// R"), a voxel enters the frontier list only at the scan that first makes it known, and only if
  /// it is then a safe frontier farther than r from the sensor; it leaves the list for good when
  /// it is within r or no longer a safe frontier (the list is re-tested at every scan, :294-302).
  /// true by default (both presets). false (ours): every safe frontier of the map is a candidate
  /// until seen, including voxels that become safe frontiers later (an occupied neighbour that
  /// later reads free) or that were first known within r while not yet safe.
  bool new_frontiers_beyond_r = true;

  // ---- Classification (Algorithm 2).
  /// H_theta: full horizontal field of view of the Local set (deg); |alpha| < H_theta / 2 is
  /// Local (paper / code: 80 / 80, the code's half-FOV 40 deg; the paper gives no value). -1: preset.
  double horizontal_fov_deg = -1.0;
  /// V_beta: full vertical field of view of the Local set (deg); our reading of the paper's
  /// ill-defined gamma = acos(h / (2 (f_z - C_z))) is the frontier's elevation seen from the MAV,
  /// gamma = atan2(f_z - C_z, horizontal distance), Local when |gamma| < V_beta / 2 (paper / code:
  /// 30 / 0, the VLP-16's vertical FOV; the code has no vertical test). 0: no test. -1: preset.
  double vertical_fov_deg = -1.0;
  /// Local frontiers must be closer than this (m) (paper / code: 15 / 15; the paper's Alg. 2 limits
  /// candidates by distance, to r, which leaves none; ref-paper takes the code's hard-coded 15 m).
  /// 0: no limit. -1: preset.
  double local_range_m = -1.0;

  // ---- Costs.
  /// Local choice: "cost" = argmin 1/(W_o d_obs) + W_h |alpha| (paper); "sector" = bin Local into
  /// sector_deg sectors of alpha, take the fullest sector, then the smallest |alpha| in it (code).
  /// "": preset.
  std::string local_choice;
  /// Sector width for local_choice = sector (deg).
  double sector_deg = 10.0;
  /// Global choice: "cost" = argmin W_h |alpha| + W_z |f_z - C_z| + W_d ||f - C|| (paper);
  /// "distance" = argmin ||f - C|| plus the z-band penalties below (code). "": preset.
  std::string global_choice;
  /// W_o: avoidance weight (1/m^-1: the avoidance cost is 1/(W_o d_obs)); 1 by default.
  double w_obstacle = 1.0;
  /// W_h: heading weight (per rad); 5 by default, the code's launch `angle_constant`
  /// (frontier_exploration.launch:30; read there, unused by the code's own choice).
  double w_heading = 5.0;
  /// W_z: height-difference weight (per m). The paper writes W_z (f_z - C_z) signed; signed would
  /// reward any descent without bound, so we use |f_z - C_z| (climbing and descending both cost).
  /// 1 by default, the launch's `height_constant` (:29).
  double w_height = 1.0;
  /// W_d: distance weight (per m); 5 by default, the launch's `distance_constant` (:31).
  double w_distance = 5.0;
  /// d_obs is searched up to this radius (m) (mapping's bounded DistanceToObstacle); frontiers
  /// with no obstacle within it count as this far. 3 by default.
  double obstacle_radius_m = 3.0;
  /// The z band of the code's choices (local_choice = sector, global_choice = distance):
  ///   "relative" (ours, the default): the global distance choice adds z_band_penalty_m when the
  ///     height difference |f_z - C_z| exceeds z_band_low_m, and again when it exceeds
  ///     z_band_high_m; the local choice has no band. Ours because the code's band is on the
  ///     frontier's absolute z, which fits only a world whose floor is at z = 0;
  ///   "absolute" (the code, frontier_selection.cpp): the global choice adds
  ///     z_band_global_penalty_m when the frontier's own z is outside [z_band_global_min_m,
  ///     z_band_global_max_m], the local (sector) choice adds z_band_local_penalty (in the units of
  ///     its |alpha| score, rad) when it is outside [z_band_local_min_m, z_band_local_max_m];
  ///   "off": neither.
  std::string z_band = "relative";
  double z_band_low_m = 0.8;
  double z_band_high_m = 2.0;
  double z_band_penalty_m = 5.0;
  double z_band_global_min_m = 1.0;  // the code's [1, 2] m (frontier_selection.cpp:404)
  double z_band_global_max_m = 2.0;
  double z_band_global_penalty_m = 1000.0;  // the code's +1000 (m of distance)
  double z_band_local_min_m = 0.8;          // the code's [0.8, 2] m (frontier_selection.cpp:342)
  double z_band_local_max_m = 2.0;
  double z_band_local_penalty = 10000.0;  // the code's +10000 on the angle score

  // ---- Goals.
  /// When a new goal is chosen:
  ///   "hysteresis" (ours): a goal is kept until reached (planner.goal_tolerance_m), no longer a
  ///     safe frontier, seen (within r), or unreachable;
  ///   "accept" (the code, frontier_selection.cpp:277-312): a new goal only once the MAV is within
  ///     goal_acceptance_m of the current one (or it was reached or is unreachable);
  ///   "reselect" (the paper, Alg. 2: the argmin at each update): a new argmin at every planning
  ///     call.
  /// "": preset (ref-paper reselect, ref-code accept). An explicit goal_acceptance_m > 0 with
  /// goal_policy unset means accept.
  std::string goal_policy;
  /// For goal_policy = accept: the acceptance distance (m) (paper / code: 0 / 3). -1: preset.
  double goal_acceptance_m = -1.0;
  /// Frontiers within this distance (m) of a goal reported unreachable are skipped ...
  double blacklist_radius_m = 1.5;
  /// ... for this long (s).
  double blacklist_duration_s = 60.0;

  // ---- Homing on budget (mission.return_home).
  /// Go home when the time left is below home_path_factor * |p - home| / home_speed_mps +
  /// home_reserve_s. Set false when mission.return_home is false (the planner does not see it).
  bool budget_home = true;
  double home_speed_mps = 1.0;    // planning speed for the estimate (m/s), below v_max on purpose
  double home_path_factor = 2.0;  // path length over straight-line distance in a cave
  double home_reserve_s = 10.0;   // margin (s)

  template <class V>
  void Visit(V& v) {
    v("min_unknown_neighbors", min_unknown_neighbors, "k: unknown neighbours of 26 (-1: ref-paper 10, ref-code 10)",
      Check::Range(1, 26).OrUnset());
    v("risk_margin_voxels", risk_margin_voxels, "m: risk margin in voxels (-1: ref-paper 1, ref-code 1)",
      Check::Range(0, 16).OrUnset());
    v("cleaning_radius_m", cleaning_radius_m, "r: cleaning radius (m) (-1: ref-paper 8, ref-code 8)",
      Check::NonNegative().OrUnset());
    v("forget_seen", forget_seen,
      "frontiers seen within r are deleted for good, as the paper and the authors' code do; false = ablation: "
      "excluded only while within r (a literal reading of Algorithm 1)");
    v("seen_in_fov", seen_in_fov,
      "project's own rule: seen = within r and inside the sensor's field of view, and a reached goal is deleted; "
      "false (default) = the paper's and the code's rule (every frontier within r is seen)");
    v("new_frontiers_beyond_r", new_frontiers_beyond_r,
      "the code's frontier list: a voxel becomes a frontier only at the scan that first makes it known, as a safe "
      "frontier beyond r, and leaves for good once within r or unsafe; false = ours: any safe frontier of the map");
    v("horizontal_fov_deg", horizontal_fov_deg, "H_theta: Local horizontal FOV (deg) (-1: preset 80/80)",
      Check::OpenClosed(0.0, 360.0).OrUnset());
    v("vertical_fov_deg", vertical_fov_deg, "V_beta: Local vertical FOV (deg), 0 = no test (-1: preset 30/0)",
      Check::Range(0.0, 180.0).OrUnset());
    v("local_range_m", local_range_m, "Local frontiers closer than this (m), 0 = any (-1: preset 15/15)",
      Check::NonNegative().OrUnset());
    v("local_choice", local_choice, "cost (paper) | sector (code); empty: preset",
      Check::OneOf({"", "cost", "sector"}));
    v("sector_deg", sector_deg, "sector width for local_choice = sector (deg)", Check::OpenClosed(0.0, 360.0));
    v("global_choice", global_choice, "cost (paper) | distance (code); empty: preset",
      Check::OneOf({"", "cost", "distance"}));
    v("w_obstacle", w_obstacle, "W_o: avoidance weight", Check::Positive());
    v("w_heading", w_heading, "W_h: heading weight (1/rad)", Check::NonNegative());
    v("w_height", w_height, "W_z: height-difference weight (1/m), on |f_z - C_z|", Check::NonNegative());
    v("w_distance", w_distance, "W_d: distance weight (1/m)", Check::NonNegative());
    v("obstacle_radius_m", obstacle_radius_m, "d_obs search radius (m)", Check::Positive());
    v("z_band", z_band,
      "z band of the code's sector/distance choices: relative (ours: on |f_z - C_z|, global only) | absolute (the "
      "code: on the frontier's z, global and local) | off",
      Check::OneOf({"relative", "absolute", "off"}));
    v("z_band_low_m", z_band_low_m, "relative z band: penalty above this height difference (m)", Check::NonNegative());
    v("z_band_high_m", z_band_high_m, "relative z band: double penalty above this (m)", Check::NonNegative());
    v("z_band_penalty_m", z_band_penalty_m, "relative z band penalty (m of distance)", Check::NonNegative());
    v("z_band_global_min_m", z_band_global_min_m, "absolute z band, global: lower bound of the frontier's z (m)");
    v("z_band_global_max_m", z_band_global_max_m, "absolute z band, global: upper bound of the frontier's z (m)");
    v("z_band_global_penalty_m", z_band_global_penalty_m, "absolute z band, global: penalty outside (m of distance)",
      Check::NonNegative());
    v("z_band_local_min_m", z_band_local_min_m, "absolute z band, local: lower bound of the frontier's z (m)");
    v("z_band_local_max_m", z_band_local_max_m, "absolute z band, local: upper bound of the frontier's z (m)");
    v("z_band_local_penalty", z_band_local_penalty, "absolute z band, local: penalty outside (added to |alpha|, rad)",
      Check::NonNegative());
    v("goal_policy", goal_policy,
      "when a new goal is chosen: hysteresis (ours: keep until reached, seen, unsafe or unreachable) | accept (the "
      "code: once within goal_acceptance_m) | reselect (the paper: argmin at every planning call); empty: preset",
      Check::OneOf({"", "hysteresis", "accept", "reselect"}));
    v("goal_acceptance_m", goal_acceptance_m,
      "goal_policy accept: new goal only within this of the last (m) (-1: preset 0/3)", Check::NonNegative().OrUnset());
    v("blacklist_radius_m", blacklist_radius_m, "skip frontiers this close to an unreachable goal (m)",
      Check::NonNegative());
    v("blacklist_duration_s", blacklist_duration_s, "for this long (s)", Check::NonNegative());
    v("budget_home", budget_home, "go home when the time left nearly covers the way home");
    v("home_speed_mps", home_speed_mps, "speed of the homing estimate (m/s)", Check::Positive());
    v("home_path_factor", home_path_factor, "path length / straight distance of the estimate", Check::AtLeast(1.0));
    v("home_reserve_s", home_reserve_s, "homing margin (s)", Check::NonNegative());
  }

  /// The options with every sentinel replaced by the preset's value; preset is "ref-paper" or
  /// "ref-code". Throws cb::InputError (key planner.name) for another preset name.
  RefOptions Resolve(const std::string& preset) const;
};

}  // namespace cb::exploration
