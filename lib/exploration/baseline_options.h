// The option blocks of the baseline planners: `planner.mbplanner:` (MbplannerOptions, for
// planner.name = mbplanner, see mbplanner.h) and `planner.frontier:` (FrontierBaselineOptions, for
// nearest-frontier and rapid-frontier, see frontier_baselines.h). Light on purpose (no OctoMap):
// planner.h includes it so the scenario schema knows the blocks. Not the planners themselves.
#pragma once

#include "core/geometry.h"
#include "core/options.h"

namespace cb::exploration {

/// The `planner.mbplanner:` block. Defaults: mbplanner_ros cave config unless stated.
struct MbplannerOptions {
  /// Level-1 acceleration samples (`sample_steps`); 15.
  int samples = 15;
  /// Samples per vertex at levels 2..branch_limit (`later_iter_samples`); 2.
  int later_samples = 2;
  /// Tree depth (`iterations`); 7.
  int iterations = 7;
  /// Levels up to which a vertex gets later_samples children; 1 beyond (`branch_limit`); 4.
  int branch_limit = 4;
  /// Duration of one primitive (s) (`t`); 1.5.
  double primitive_time_s = 1.5;
  /// Integration step of a primitive (s) (`dt`); 0.25.
  double dt_s = 0.25;
  /// Speed limit of the primitives (m/s); 1.5, the REF paper's speed ("both planners at similar
  /// velocity"); the cave config says 2.0.
  double max_speed_mps = 1.5;
  /// Horizontal acceleration magnitude bound (m/s²) (`ay_max` with use_angles); 2.0.
  double max_accel_mps2 = 2.0;
  /// Vertical acceleration bound (m/s²) (`az_min/az_max`); 0.3.
  double max_vertical_accel_mps2 = 0.3;
  /// Half-width of the direction cone around the parent's acceleration at later levels (rad)
  /// (`a_cone`); 1.5.
  double accel_cone_rad = 1.5;
  /// A primitive blocked before this many integration steps is rejected (`min_edge_length`); 3.
  int min_edge_steps = 3;
  /// Rejected samples allowed per vertex before giving up on it (`max_sampling_iters`); 90.
  int max_attempts_per_vertex = 90;
  /// New vertices closer than this to an existing one are rejected (m) (`min_vertex_separation`).
  double min_vertex_separation_m = 0.25;
  /// Cap on tree vertices (our choice, bounds the planning time); 600.
  int max_vertices = 600;
  /// No occupied voxel centre closer than this to a primitive's step (m). Our choice: the
  /// vehicle radius 0.4 plus a 0.6 margin (the cave config's robot box is 1.4 m + 0.5 m).
  double safety_distance_m = 1.0;
  /// Let primitives enter unknown voxels (the public code requires free: false).
  bool allow_unknown = false;

  /// Gain model: LiDAR ray set from each vertex.
  // The cave config's VLP16 gain sensor (mbplanner_cave_config.yaml:78-82).
  double gain_range_m = 20.0;  // `max_range` 20
  /// The project's own translation: the gain rays end at min(gain_range_m, map.insert_range_m),
  /// so a view counts only voxels the shared map would fill from there. mbplanner_ros counts 20 m
  /// inside a map that integrates rays to 50 m, so every voxel it counts is one its map fills;
  /// the shared map inserts to 10 m, and beyond that a view's unknown voxels stay unknown.
  /// true by default (docs/fidelity.md, section 2, "Gain model"); false: the rays run the whole
  /// gain_range_m.
  bool gain_within_insert_range = true;
  double gain_horizontal_step_deg = 5.0;  // `resolution` [5 deg, 3 deg]
  double gain_vertical_fov_deg = 10.0;    // `fov` [2 pi, pi/18]
  double gain_vertical_step_deg = 3.0;
  double unknown_voxel_gain = 50.0;  // `unknown_voxel_gain`
  double free_voxel_gain = 1.0;      // `free_voxel_gain`
  double occupied_voxel_gain = 0.0;  // `occupied_voxel_gain`
  /// λ of gain × exp(−λ·path length) (1/m) (`path_length_penalty`); 0.
  double path_length_penalty_per_m = 0.0;

  /// Receding horizon: the goal is the first best-path vertex this far from the root (m)
  /// (straight line; ours). Used when max_traverse_length_m is 0.
  double min_goal_distance_m = 2.0;
  /// The code's receding horizon (mbtree.cpp getBestPath, `max_traverse_length`): the best
  /// branch is followed from the root, integration step by integration step, until this much
  /// path length (m); the goal is the step where it is reached, or the leaf. 0: off
  /// (min_goal_distance_m instead). 10, the cave config's.
  double max_traverse_length_m = 10.0;  // mbplanner_cave_config.yaml:65
  /// A tree whose best unknown-voxel gain (unknown count × unknown_voxel_gain) is below this is
  /// a low-gain tree; 1000 = 20 unknown voxels at the default weight. Our choice.
  double low_gain_threshold = 1000.0;
  /// Consecutive low-gain trees before repositioning; 2.
  int low_gain_iterations = 2;
  /// Repositioning to archived places (ours; mbplanner_ros's automatic mode runs the local planner
  /// only, planner_control_interface.cpp:314-321): after low_gain_iterations low-gain trees, and,
  /// with zero_gain = reposition, after a tree with zero gain. false: never; then a tree with
  /// nothing unknown in view is flown on its free-voxel gain as the code does, not ended. false by
  /// default (the code's automatic mode).
  bool reposition = false;
  /// A tree with zero gain (no traversable leaf, or a best path score of 0):
  ///   "reposition" (ours): to the best archived place (when `reposition`), failing that home;
  ///   "safety_path" (mbplanner.cpp:197-247): back along the previously flown best path, one
  ///     vertex further back at each zero-gain tree; with no previous path, hover where it is.
  ///     safety_path by default (the code's).
  std::string zero_gain = "safety_path";
  /// Archive thinning: an archived place within this distance of a better one is dropped (m).
  double archive_spacing_m = 2.0;
  /// λ of gain × exp(−λ·distance) when choosing where to reposition (1/m); 0.05.
  double reposition_penalty_per_m = 0.05;
  /// Go home when time_left < distance_home × home_path_factor / max_speed_mps + home_margin_s.
  double home_path_factor = 1.5;
  double home_margin_s = 15.0;

  template <class V>
  void Visit(V& v) {
    v("samples", samples, "level-1 acceleration samples", Check::Range(1, 1000));
    v("later_samples", later_samples, "samples per vertex at levels 2..branch_limit", Check::Range(1, 100));
    v("iterations", iterations, "tree depth (levels)", Check::Range(1, 50));
    v("branch_limit", branch_limit, "levels with later_samples children; 1 beyond", Check::Range(1, 50));
    v("primitive_time_s", primitive_time_s, "duration of one primitive (s)", Check::Positive());
    v("dt_s", dt_s, "primitive integration step (s)", Check::Positive());
    v("max_speed_mps", max_speed_mps, "primitive speed limit (m/s)", Check::Positive());
    v("max_accel_mps2", max_accel_mps2, "horizontal acceleration bound (m/s^2)", Check::Positive());
    v("max_vertical_accel_mps2", max_vertical_accel_mps2, "vertical acceleration bound (m/s^2)", Check::NonNegative());
    v("accel_cone_rad", accel_cone_rad, "direction cone around the parent's acceleration (rad)",
      Check::Range(0.0, kPi));
    v("min_edge_steps", min_edge_steps, "primitive blocked before this many steps is rejected", Check::Range(1, 1000));
    v("max_attempts_per_vertex", max_attempts_per_vertex, "rejected samples allowed per vertex",
      Check::Range(1, 100000));
    v("min_vertex_separation_m", min_vertex_separation_m, "minimum distance between vertices (m)",
      Check::NonNegative());
    v("max_vertices", max_vertices, "cap on tree vertices", Check::Range(1, 1000000));
    v("safety_distance_m", safety_distance_m, "no occupied voxel closer to a primitive (m)", Check::Positive());
    v("allow_unknown", allow_unknown, "let primitives enter unknown voxels");
    v("gain_range_m", gain_range_m, "gain ray length (m)", Check::Positive());
    v("gain_within_insert_range", gain_within_insert_range,
      "project's own: gain rays end at min(gain_range_m, map.insert_range_m), the range a view fills");
    v("gain_horizontal_step_deg", gain_horizontal_step_deg, "gain ray azimuth step (deg)",
      Check::Interval(0.0, 360.0, true, false));
    v("gain_vertical_fov_deg", gain_vertical_fov_deg, "gain ray vertical FOV (deg)", Check::Range(0.0, 180.0));
    v("gain_vertical_step_deg", gain_vertical_step_deg, "gain ray elevation step (deg)",
      Check::Interval(0.0, 180.0, true, false));
    v("unknown_voxel_gain", unknown_voxel_gain, "gain per unknown voxel seen", Check::NonNegative());
    v("free_voxel_gain", free_voxel_gain, "gain per free voxel seen", Check::NonNegative());
    v("occupied_voxel_gain", occupied_voxel_gain, "gain per occupied voxel seen", Check::NonNegative());
    v("path_length_penalty_per_m", path_length_penalty_per_m, "lambda of exp(-lambda * path length) (1/m)",
      Check::NonNegative());
    v("min_goal_distance_m", min_goal_distance_m,
      "receding-horizon goal distance from the root (m, straight line; ours), when max_traverse_length_m is 0",
      Check::NonNegative());
    v("max_traverse_length_m", max_traverse_length_m,
      "the code's receding horizon: follow the best branch this much path length (m); 0 = off (min_goal_distance_m)",
      Check::NonNegative());
    v("low_gain_threshold", low_gain_threshold, "best vertex gain below this is low", Check::NonNegative());
    v("low_gain_iterations", low_gain_iterations, "consecutive low-gain trees before repositioning",
      Check::Range(1, 1000));
    v("reposition", reposition,
      "project's own rule: reposition to archived places after low-gain trees (and zero-gain ones with "
      "zero_gain = reposition); false = never, as mbplanner_ros's automatic mode");
    v("zero_gain", zero_gain,
      "a tree with zero gain: reposition (ours: archive, else home) | safety_path (the code: back along the "
      "previous best path)",
      Check::OneOf({"reposition", "safety_path"}));
    v("archive_spacing_m", archive_spacing_m, "archive thinning distance (m)", Check::NonNegative());
    v("reposition_penalty_per_m", reposition_penalty_per_m, "lambda of the reposition choice (1/m)",
      Check::NonNegative());
    v("home_path_factor", home_path_factor, "path length home / straight-line distance estimate", Check::AtLeast(1.0));
    v("home_margin_s", home_margin_s, "time reserve when deciding to go home (s)", Check::NonNegative());
  }
};

/// The `planner.frontier:` block, shared by nearest-frontier (Yamauchi 1997) and rapid-frontier
/// (Cieslewski et al. 2017). The frontier definition is REF's safe frontier set (frontiers.h), so
/// that the baselines differ from REF only in how they choose.
struct FrontierBaselineOptions {
  /// k of the frontier set: unknown voxels among the 26 neighbours of a free voxel; 10.
  int min_unknown_neighbors = 10;
  /// m of the frontier set: no occupied voxel within this many voxels. 0 by default (our choice):
  /// the baselines get their safety from the path search instead (a frontier must be a voxel the
  /// Dijkstra reaches, i.e. clearance_m from every occupied voxel centre); REF's m = 2 left no
  /// frontier at all in the small cave's narrow passages after about 10 s.
  int risk_margin_voxels = 0;
  /// Frontiers closer than this to the vehicle are taken as seen and skipped (m); our choice, 1.5
  /// (above the 1 m goal tolerance, so a goal is never reached the moment it is chosen).
  double min_frontier_distance_m = 1.5;
  /// A goal the path planner could not reach (no path, or its path stopped at the edge of the known
  /// space: the mission's blind stop) rules out every frontier within this distance of it (m);
  /// 1.5, as REF's planner.ref.blacklist_radius_m. Frontiers come in clusters: with the goal alone
  /// ruled out, rapid-frontier on the smoke world chose six goals in a row from the cluster below
  /// one edge, each given up after the 5 s blind timeout (about 30 s lost). 0: the goal alone.
  /// A reached goal rules out itself only (its neighbours may well be seen from elsewhere).
  double blacklist_radius_m = 1.5;
  /// Path costs: Dijkstra over known free voxels from the vehicle's voxel, 26-connected, voxels
  /// closer than clearance_m to an occupied voxel centre excluded, bounded at this path length (m).
  double max_path_length_m = 200.0;
  /// Clearance of the Dijkstra's voxels (m); 0.6 (vehicle radius 0.4 + margin).
  double clearance_m = 0.6;
  /// rapid-frontier: the field of view is the cone of this half-angle (deg) around the flight
  /// direction (velocity, or heading when slower than min_speed_mps); 40 (REF code's half-FOV).
  double fov_half_angle_deg = 40.0;
  /// rapid-frontier: frontiers in view lie within this distance (m); 10 (the map insertion range).
  double fov_range_m = 10.0;
  /// rapid-frontier: below this speed the heading (yaw) gives the flight direction (m/s).
  double min_speed_mps = 0.3;
  /// Go home when time_left < path length home (Dijkstra, or straight line × home_path_factor
  /// when the Dijkstra bound does not reach home) / speed_mps + home_margin_s.
  double speed_mps = 1.5;
  double home_path_factor = 1.5;
  double home_margin_s = 15.0;

  template <class V>
  void Visit(V& v) {
    v("min_unknown_neighbors", min_unknown_neighbors, "k: unknown voxels among 26 neighbours", Check::Range(1, 26));
    v("risk_margin_voxels", risk_margin_voxels, "m: no occupied voxel within this many voxels", Check::Range(0, 16));
    v("min_frontier_distance_m", min_frontier_distance_m, "frontiers closer than this are skipped (m)",
      Check::NonNegative());
    v("blacklist_radius_m", blacklist_radius_m, "frontiers this close to an unreachable goal are skipped (m)",
      Check::NonNegative());
    v("max_path_length_m", max_path_length_m, "Dijkstra bound on path length (m)", Check::Positive());
    v("clearance_m", clearance_m, "Dijkstra voxels keep this clearance to occupied voxels (m)", Check::NonNegative());
    v("fov_half_angle_deg", fov_half_angle_deg, "rapid-frontier: FOV half-angle (deg)", Check::Range(0.0, 180.0));
    v("fov_range_m", fov_range_m, "rapid-frontier: FOV range (m)", Check::Positive());
    v("min_speed_mps", min_speed_mps, "rapid-frontier: below this speed the yaw is the direction (m/s)",
      Check::NonNegative());
    v("speed_mps", speed_mps, "cruise speed for the time-to-home estimate (m/s)", Check::Positive());
    v("home_path_factor", home_path_factor, "path home / straight line when the search misses home",
      Check::AtLeast(1.0));
    v("home_margin_s", home_margin_s, "time reserve when deciding to go home (s)", Check::NonNegative());
  }
};

}  // namespace cb::exploration
