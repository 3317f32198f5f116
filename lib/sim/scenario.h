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

// The option blocks of sim itself. The help string of each key in Visit() is its user-facing
// documentation (`cavebench options`, docs/scenario-keys.md); a comment here only adds why.

/// The `mission:` block.
struct MissionOptions {
  double duration_s = 1200.0;                                      // the paper's table runs 1200 s
  std::vector<double> checkpoints_s = {100, 300, 600, 900, 1200};  // the paper's table columns
  bool return_home = true;
  double control_rate_hz = 20.0;
  double trajectory_rate_hz = 10.0;
  bool stop_on_collision = true;
  double stuck_timeout_s = 60.0;  // progress is moving 0.5 m (sim/plant.h)
  // D*+ plans through unknown space (passable but dear), and rock there has not been mapped: at
  // 1.5 m/s a path into unknown space can meet a ceiling or an overhang before a scan has seen
  // it. The vehicle flies to the edge of the known space instead; the next scans there extend it,
  // and the next plan flies on. The rules and their reasons are at CutAtUnknown
  // (sim/known_space.h); the navigator applies them (sim/navigator.h).
  bool known_space_only = true;
  double blind_timeout_s = 5.0;
  // From an edge where a goal was given up after the wait the vehicle has seen what it will see:
  // flying there and waiting again for a later goal only spends the mission's time.
  double blind_repeat_m = 1.0;
  // CutAtUnknown's probe_surfaces: on climbs and descents a free voxel with unknown space beyond it
  // counts as unknown for the body's probe (the project's own; off by default, docs/safety.md).
  bool blind_probe_surfaces = false;
  // The trail retrace (sim/trail.h): when the path planner's margin closes the way out of a
  // pocket, or a path stays blind, fly back along the flown trail to a breadcrumb with a clear path.
  bool retrace = true;
  // The goal shift: a goal near rock or an unseen surface is flown to the nearest clear cell within
  // this distance (m); two cells at 0.5 m. 0: off (such a goal is planned to as it is, and reported
  // unreachable when its cell is impassable).
  double goal_shift_m = 1.5;
  // The progress timeout (sim/navigator.h): a goal whose planned path has not become 1 m shorter
  // for this long is reported unreachable; a path can be found at every plan while the vehicle
  // turns between two edges of the known space and comes no nearer. 60 s, as stuck_timeout_s: a
  // path planned through unknown space grows as the map grows, so a vehicle flying a detour can go
  // tens of seconds without its path becoming shorter. 0: off.
  double progress_timeout_s = 60.0;
  // What the body keeps clear of at every control step (sim/body_clearance.h, docs/safety.md).
  // The project's own rule; the REF paper's NMPC repels the occupied voxels' centres only.
  std::string safety = "legacy";
  bool safety_unseen_space = true;

  template <class V>
  void Visit(V& v) {
    v("duration_s", duration_s, "mission time budget (simulated s)", Check::Positive());
    v("checkpoints_s", checkpoints_s,
      "times at which explored volume and distance are recorded in summary.json (s, increasing)", Check::NonNegative());
    v("return_home", return_home,
      "fly home when exploration is over or the budget is nearly spent, and end the mission there");
    v("control_rate_hz", control_rate_hz, "controller rate (Hz)", Check::Range(1.0, 1000.0));
    v("trajectory_rate_hz", trajectory_rate_hz, "trajectory.csv rows per second", Check::Range(0.1, 1000.0));
    v("stop_on_collision", stop_on_collision,
      "end the mission at the first collision (false: count and record every contact, push the body back out)");
    v("stuck_timeout_s", stuck_timeout_s,
      "no goal, or less than 0.5 m of progress, for this long ends the mission as stuck (s)", Check::Positive());
    v("known_space_only", known_space_only,
      "project's own rule (every planner): the path flown stops where it enters unknown space (gaps of up to two "
      "voxels are flown through; on climbs steeper than the sensor's vertical FOV the body is probed ahead and an "
      "unknown voxel beside rock stops it); false = fly D*+'s path into unknown space as planned");
    v("blind_timeout_s", blind_timeout_s,
      "with known_space_only: a path stopped at the same edge of known space (within 1 m) this long while the "
      "vehicle waits there: goal reported unreachable (s)",
      Check::Positive());
    v("blind_repeat_m", blind_repeat_m,
      "with known_space_only: a later goal whose path stops this close to an edge where a goal was given up is "
      "reported unreachable at once, homing exempt (m; 0 = wait at every edge each time)",
      Check::Range(0.0, 100.0));
    v("blind_probe_surfaces", blind_probe_surfaces,
      "project's own rule, with known_space_only: on climbs and descents steeper than the sensor's vertical FOV "
      "the body's probe counts a free voxel with unknown space beyond it (a floor or ceiling never returned) as "
      "unknown; false = only unknown voxels");
    v("retrace", retrace,
      "project's own rule (every planner): when the way out of a pocket is closed or a path stays blind, fly back "
      "along the flown trail to a point with a clear path; false = no retrace (the goal is given up instead)");
    v("goal_shift_m", goal_shift_m,
      "project's own rule (every planner, with path_planner.unseen_surfaces): a goal near rock or an unseen "
      "surface is flown to the nearest clear cell within this distance (m); 0 = off",
      Check::Range(0.0, 10.0));
    v("progress_timeout_s", progress_timeout_s,
      "project's own rule (every planner): a goal whose planned path has not become 1 m shorter for this long is "
      "reported unreachable, homing exempt (s); 0 = off",
      Check::Range(0.0, 1e6));
    v("safety", safety,
      "project's own rule (every planner): body_clearance = the controller keeps the body clear of the occupied "
      "voxels, of the nearest unknown space within its reach above and below (outside the sensor's vertical view) "
      "and of the last scans' raw returns near it; legacy = occupied voxels and the scan's return voxels only, plus "
      "the navigator's check of the vehicle's own climb",
      Check::OneOf({"body_clearance", "legacy"}));
    v("safety_unseen_space", safety_unseen_space,
      "with safety = body_clearance: the nearest unknown space above and below the body, outside the sensor's "
      "vertical view, is among the controller's points; false = ablation: occupied voxels and returns only (the "
      "navigator's own-climb check stays off, as under the full rule)");
  }
};

/// The `timing:` block: how planning latency is charged in simulated time, and how the loop runs.
struct TimingOptions {
  // During the latency the vehicle keeps flying its previous reference.
  std::string mode = "fixed";
  double planner_latency_s = 0.1;
  // Each part of a scan step writes only its own state and reads the map after the update, so the
  // results are the same either way (a test checks it); false makes the per-stage profile add up
  // to the wall time.
  bool parallel_stages = true;
  // As a MAV's mapping node runs beside its controller. The join points (the next scan, a planning
  // call, a path plan, a log row, a snapshot), not the time the update took, decide what the loop
  // sees, so the results do not depend on the machine or its load; they differ from the serial
  // loop's. With path_planner.unseen_surfaces the safety sweep (scenarios/safety_sweep.yaml)
  // grazes no more often in it than in the serial loop.
  bool map_pipeline = true;

  template <class V>
  void Visit(V& v) {
    v("mode", mode,
      "planning latency model: fixed = every planner call costs planner_latency_s of simulated time "
      "(deterministic); measured = its measured wall time",
      Check::OneOf({"fixed", "measured"}));
    v("planner_latency_s", planner_latency_s, "latency of a planning call in fixed mode (simulated s)",
      Check::NonNegative());
    v("parallel_stages", parallel_stages,
      "run the independent parts of a scan step side by side on the machine's cores (same results; false = one "
      "after another, a profile whose stages add up)");
    v("map_pipeline", map_pipeline,
      "the map update of a scan runs beside the flight until the loop next reads the map; the controller sees the "
      "new scan's returns near the vehicle at once and the per-scan path checks run at the join; false = ablation: "
      "the serial loop, every update finished within its scan's step");
  }
};

/// The `outputs:` block.
struct OutputOptions {
  std::vector<double> snapshots_s;
  bool save_map = false;
  std::string map_format = "bt";
  // The rest of a snapshot's look is render's defaults (`cavebench render --help`).
  int snapshot_width_px = 800;
  int snapshot_height_px = 600;
  std::string snapshot_view = "both";
  // false: the file holds only simulated quantities, so the same scenario and seed give a
  // byte-identical file (the columns stay, names and order unchanged); summary.json keeps its wall
  // times either way.
  bool wall_clock_columns = true;

  template <class V>
  void Visit(V& v) {
    v("snapshots_s", snapshots_s, "simulated times at which to render snapshots (s; needs the render module)",
      Check::NonNegative());
    v("snapshot_width_px", snapshot_width_px, "snapshot: width of one view (px)", Check::Range(16, 8192));
    v("snapshot_height_px", snapshot_height_px, "snapshot: height of one view (px)", Check::Range(16, 8192));
    v("snapshot_view", snapshot_view,
      "snapshot view: top (from above, the ceiling cut away), perspective (three-quarter), both (side by side)",
      Check::OneOf({"top", "perspective", "both"}));
    v("save_map", save_map, "write the final map into the run directory (map.bt, or map.ot with map_format ot)");
    v("map_format", map_format, "format of the saved map", Check::OneOf({"bt", "ot"}));
    v("wall_clock_columns", wall_clock_columns,
      "write measured times in timeseries.csv's sensor_ms, mapping_ms, planner_ms, control_ms and wall_s (false: "
      "empty, the file reproducible)");
  }
};

struct Scenario {
  std::string world = "worlds/paper_cave.yaml";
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
    v("world", world,
      "world file (worlds/*.yaml); a relative path is tried against the working directory, then the scenario's "
      "directory, then its parent");
    v("seed", seed, "the run's one seed (sensor noise, sampling planners): same scenario and seed, same results");
    v("mission", mission, "mission");
    v("vehicle", vehicle, "vehicle model");
    v("sensor", sensor, "range sensor");
    v("map", map, "occupancy map");
    v("planner", planner, "exploration planner");
    v("path_planner", path_planner, "D*+ risk-aware path planner (its body radius is vehicle.radius_m)");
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
