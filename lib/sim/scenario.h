// A scenario: everything one mission needs, read from YAML (docs/scenario-keys.md lists every key).
// The Scenario struct is the schema: each block is the options struct of the module it configures
// (sensor: sensor::SensorOptions, map: mapping::MapOptions, ...), so a key is documented once,
// next to the code that uses it, and an unknown key anywhere is an error naming the file and the
// dotted key. `--set a.b=value` overrides are applied to the YAML before it is read, so they are
// checked exactly like keys in the file.
#pragma once

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <string>
#include <vector>

#include "control/controller.h"
#include "core/options.h"
#include "exploration/planner_options.h"
#include "mapping/map_options.h"
#include "planning/dstar_plus.h"
#include "sensor/sensor_options.h"
#include "vehicle/quadrotor.h"

namespace cb::sim {

/// The `mission:` block.
struct MissionOptions {
  /// Mission time budget (simulated s); 1200 as in the paper's table.
  double duration_s = 1200.0;
  /// Times (s) at which explored volume and distance are recorded in summary.json (the paper's
  /// table columns).
  std::vector<double> checkpoints_s = {100, 300, 600, 900, 1200};
  /// Fly home when exploration is over or the budget is nearly spent, and end the mission there.
  bool return_home = true;
  /// Controller rate (Hz); 20 by default.
  double control_rate_hz = 20.0;
  /// trajectory.csv rows per simulated second.
  double trajectory_rate_hz = 10.0;
  /// End the mission at the first collision. Otherwise every contact is counted and recorded
  /// (summary.json "contacts") and the body is pushed back out of the rock (sim/plant.h).
  bool stop_on_collision = true;
  /// A mission is stuck when the vehicle has had no goal, or moved less than 0.5 m, for this long (s).
  double stuck_timeout_s = 60.0;
  /// Fly through mapped free space only: the path handed to the controller stops where it enters
  /// unknown space (runs of at most two voxels are flown through: holes between the LiDAR's rings).
  /// On a climb or descent steeper than the sensor's vertical field of view (the VLP-16 sees +-15
  /// deg, so above a climbing body is unseen space) the body is probed vehicle.radius_m ahead in
  /// the climb, and an unknown voxel there beside mapped rock stops the path at once; after each
  /// scan the next metres of path and the vehicle's own climb are checked again. D*+ plans through
  /// unknown space (passable but dear), and rock there has not been mapped: at 1.5 m/s a path into
  /// unknown space can meet a ceiling or an overhang before a scan has seen it. The vehicle flies
  /// to the edge of the known space; the next scans there extend it, and the next plan flies on.
  /// The rules and their reasons are at CutAtUnknown (sim/known_space.h). true by default.
  bool known_space_only = true;
  /// With known_space_only: a goal whose path has stopped at the same edge of the known space
  /// (within 1 m) for this long (s) while the vehicle waited there is reported unreachable to the
  /// exploration planner (the sensor cannot see that way from there).
  double blind_timeout_s = 5.0;
  /// With known_space_only: once a goal has been given up at an edge after that wait, a later
  /// exploration goal whose path stops within this distance (m) of the same edge is given up at
  /// once, without flying there and waiting again (the vehicle has seen from there what it will
  /// see; homing is exempt). summary.json counts them in blind_repeats and lists every give-up in
  /// blind_stop_events. 0 switches it off (wait at every edge each time).
  double blind_repeat_m = 1.0;

  template <class V>
  void Visit(V& v) {
    v("duration_s", duration_s, "mission time budget (simulated s)", Check::Positive());
    v("checkpoints_s", checkpoints_s, "times recorded in summary.json (s)", Check::NonNegative());
    v("return_home", return_home, "fly home at the end and finish there");
    v("control_rate_hz", control_rate_hz, "controller rate (Hz)", Check::Range(1.0, 1000.0));
    v("trajectory_rate_hz", trajectory_rate_hz, "trajectory.csv rows per second", Check::Range(0.1, 1000.0));
    v("stop_on_collision", stop_on_collision,
      "end the mission at the first collision (false: count and record every contact, push the body back out)");
    v("stuck_timeout_s", stuck_timeout_s, "no goal or no progress for this long ends the mission (s)",
      Check::Positive());
    v("known_space_only", known_space_only, "the path flown stops where it enters unknown space");
    v("blind_timeout_s", blind_timeout_s,
      "a path stopped at the same edge of known space this long: goal unreachable (s)", Check::Positive());
    v("blind_repeat_m", blind_repeat_m,
      "a path stopping this close to an edge where a goal was given up: goal unreachable at once (m; 0: off)",
      Check::Range(0.0, 100.0));
  }
};

/// The `timing:` block: how planning latency is charged in simulated time.
struct TimingOptions {
  /// fixed: every planner call costs planner_latency_s of simulated time (deterministic);
  /// measured: it costs its measured wall time. During the latency the vehicle keeps flying its
  /// previous reference.
  std::string mode = "fixed";
  /// Simulated latency of one planning call in fixed mode (s).
  double planner_latency_s = 0.1;
  /// Run the independent parts of a scan step side by side on the machine's cores: the map update
  /// beside the surface-volume tally, then the frontier update, the path planner's grid update and
  /// the obstacle query. Each part writes only its own state and reads the map after the update,
  /// so the results are the same either way (a test checks it); false runs them one after another,
  /// which makes the per-stage profile add up to the wall time.
  bool parallel_stages = true;
  /// The controller's solve at a scan step runs beside that scan's map update instead of after it,
  /// as a MAV's controller runs on its own thread: it flies on the reference and the obstacle points
  /// of the previous scan, and the new scan reaches the controller at its next step (one control
  /// period, 50 ms at 20 Hz, later). The results differ from false, and are the same with or
  /// without parallel_stages. false by default: the mission's safety margins are set for a
  /// controller that sees each scan at once, and one that sees it a control period late can graze
  /// rock it would have avoided.
  bool control_beside_map = false;
  /// The map update of a scan (filter, octree update, frontiers, the path planner's grid) runs
  /// beside the flight, as a MAV's mapping node runs beside its controller: from the scan until the
  /// loop next needs the updated map (the next scan, a planning call, a path plan, a log row or a
  /// snapshot), when it is finished first. Until then the controller flies on the map of the scan
  /// before, plus the new scan's returns near the vehicle (the voxels the map will mark occupied),
  /// so it still sees each scan at once; the per-scan path checks run when the update is finished,
  /// up to one scan period later. The results differ from false, and do not depend on the machine
  /// or its load: parallel_stages false runs the same updates in line, with the same files (a test
  /// checks it). control_beside_map has no effect with it. On by default: the flight does not wait
  /// for the map at every scan (scripts/profile.sh measures both loops in one run), and with
  /// path_planner.unseen_surfaces the safety sweep (scenarios/safety_sweep.yaml) grazes no more
  /// often in it than in the serial loop.
  bool map_pipeline = true;

  template <class V>
  void Visit(V& v) {
    v("mode", mode, "planning latency model", Check::OneOf({"fixed", "measured"}));
    v("planner_latency_s", planner_latency_s, "latency of a planning call in fixed mode (s)", Check::NonNegative());
    v("parallel_stages", parallel_stages, "run the independent parts of a scan step side by side (same results)");
    v("control_beside_map", control_beside_map,
      "the control solve at a scan step runs beside the map update, on the previous scan's obstacles and path");
    v("map_pipeline", map_pipeline,
      "the map update runs beside the flight until the map is next read; the controller sees the new scan's returns at "
      "once");
  }
};

/// The `outputs:` block.
struct OutputOptions {
  /// Simulated times (s) at which to render snapshots (needs the render module).
  std::vector<double> snapshots_s;
  /// Write the final map into the run directory (map.bt, or map.ot with map_format ot).
  bool save_map = false;
  std::string map_format = "bt";
  /// Snapshot image: size of one view (px) and the view (top: from above with the ceiling cut
  /// away; perspective: three-quarter; both: side by side). The rest of the look is render's
  /// defaults (`cavebench render --help`).
  int snapshot_width_px = 800;
  int snapshot_height_px = 600;
  std::string snapshot_view = "both";
  /// Fill timeseries.csv's wall-clock columns (sensor_ms, mapping_ms, planner_ms, control_ms,
  /// wall_s) with the measured times; true by default. false writes them empty, so that the file
  /// holds only simulated quantities and the same scenario and seed give a byte-identical file
  /// (the columns stay, names and order unchanged). summary.json keeps its wall times either way.
  bool wall_clock_columns = true;

  template <class V>
  void Visit(V& v) {
    v("snapshots_s", snapshots_s, "snapshot times (s)", Check::NonNegative());
    v("snapshot_width_px", snapshot_width_px, "snapshot view width (px)", Check::Range(16, 8192));
    v("snapshot_height_px", snapshot_height_px, "snapshot view height (px)", Check::Range(16, 8192));
    v("snapshot_view", snapshot_view, "snapshot view", Check::OneOf({"top", "perspective", "both"}));
    v("save_map", save_map, "write the final octree into the run directory");
    v("map_format", map_format, "format of the saved map", Check::OneOf({"bt", "ot"}));
    v("wall_clock_columns", wall_clock_columns,
      "write measured times in timeseries.csv's *_ms and wall_s columns (false: empty, file reproducible)");
  }
};

struct Scenario {
  /// World file (worlds/*.yaml). Relative paths are tried against the working directory, then the
  /// scenario file's directory, then its parent (scenarios/ sits beside worlds/).
  std::string world = "worlds/paper_cave.yaml";
  /// The run's one seed (sensor noise, sampling planners). Same scenario and seed, same results.
  uint64_t seed = 1;
  MissionOptions mission;
  vehicle::VehicleOptions vehicle;
  sensor::SensorOptions sensor;
  mapping::MapOptions map;
  exploration::PlannerOptions planner;
  planning::DStarPlusOptions path_planner;
  control::ControllerOptions controller;
  TimingOptions timing;
  OutputOptions outputs;

  template <class V>
  void Visit(V& v) {
    v("world", world, "world file (worlds/*.yaml)");
    v("seed", seed, "the run's seed");
    v("mission", mission, "mission");
    v("vehicle", vehicle, "vehicle model");
    v("sensor", sensor, "range sensor");
    v("map", map, "occupancy map");
    v("planner", planner, "exploration planner");
    v("path_planner", path_planner, "D*+ risk-aware path planner");
    v("controller", controller, "controller");
    v("timing", timing, "planning latency model");
    v("outputs", outputs, "extra outputs");
  }
};

/// A scenario as loaded: the struct, where it came from, and the parts that are not options.
struct LoadedScenario {
  Scenario scenario;
  std::string file;                    // the scenario file ("" when built in code)
  std::filesystem::path world_path;    // `world` resolved to an existing file
  YAML::Node sweep;                    // the raw `sweep:` block (read by `cavebench sweep`)
  std::vector<std::string> overrides;  // the --set assignments applied, in order
};

/// Reads a scenario file, applies the overrides, validates every block (InputError naming the file
/// and key on any problem) and resolves the world path.
LoadedScenario LoadScenario(const std::string& path, const std::vector<std::string>& overrides = {});

/// Same from YAML text (tests); `origin` names it in errors, `base_dir` resolves the world path.
LoadedScenario LoadScenarioFromNode(YAML::Node root, const std::string& origin, const std::filesystem::path& base_dir,
                                    const std::vector<std::string>& overrides = {});

/// Cross-field validation done once at the CLI boundary (module Validate functions included).
void ValidateScenario(const Scenario& s, const std::string& file);

/// Checks that need the world's bounds, done when the scenario is loaded (before any output is
/// created): the waypoints lie inside them, and the memory estimate (sim/resource_estimate.h) fits.
void CheckScenarioInWorld(const Scenario& s, const Aabb& bounds, const std::string& file);

/// The resolved configuration as YAML (every key), or only what differs from the defaults.
YAML::Node ResolvedConfig(const Scenario& s, bool only_differences = false);

}  // namespace cb::sim
