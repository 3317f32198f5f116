// The mission loop (docs/architecture.md): simulated time is the clock. Dynamics step at
// 1/vehicle.integration_step_s (100 Hz), the controller at mission.control_rate_hz (20 Hz), the
// sensor and mapping at sensor.rate_hz (10 Hz); the exploration planner is event-driven (goal
// reached, no goal) and called at least every planner.replan_period_s, and its answer takes effect
// after the planning latency (timing block) while the vehicle flies on. Metrics are logged every
// simulated second. The wall clock is only measured.
//
// It writes the run directory: timeseries.csv, trajectory.csv, optionally the map, and
// summary.json last, every file atomically.
#pragma once

#include <nlohmann/json.hpp>

#include <atomic>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "exploration/planner.h"
#include "sensor/ray_pattern.h"
#include "sim/scenario.h"

namespace cb::world {
struct World;
}
namespace cb::mapping {
class OccupancyMap;
}

namespace cb::sim {

/// What a snapshot sees: the loop's state at one of outputs.snapshots_s. Valid during the call only.
struct SnapshotContext {
  double t_s = 0.0;
  const world::World* world = nullptr;
  const mapping::OccupancyMap* map = nullptr;
  const std::vector<Vec3>* trajectory = nullptr;  // positions so far, one per trajectory row
  const std::vector<double>* trajectory_t_s = nullptr;
  std::vector<Vec3> frontiers;             // the planner's goal candidates, if it exposes them
  std::filesystem::path png_path;          // where the snapshot should go
  const OutputOptions* outputs = nullptr;  // the scenario's outputs block (image size, view)
};

using SnapshotHook = std::function<void(const SnapshotContext&)>;

struct RunOptions {
  std::filesystem::path out_dir;  // created if missing
  bool profile = false;           // print per-stage times and the real-time factor at the end
  bool quiet = false;             // no progress lines
  /// Set from a signal handler to stop the run; the partial results are written and the summary
  /// says interrupted. May be null.
  const std::atomic<bool>* stop_flag = nullptr;
  /// Renders a snapshot (the render module sits above sim, so the CLI installs it); called at each
  /// outputs.snapshots_s time reached. Null: snapshots are skipped (and said so in the summary).
  SnapshotHook snapshot;
};

/// How a mission ended (summary.json "status").
enum class EndStatus { kCompleted, kTimeLimit, kStuck, kCollision, kInterrupted };
const char* ToString(EndStatus s);

struct RunSummary {
  EndStatus status = EndStatus::kTimeLimit;
  std::string status_reason;
  double sim_time_s = 0.0;
  double wall_time_s = 0.0;
  double explored_volume_m3 = 0.0;
  double distance_m = 0.0;
  double coverage = 0.0;
  int collisions = 0;
  nlohmann::json json;  // the whole summary.json
};

/// Runs one mission and writes its run directory. Bad input (world, options) throws InputError
/// before anything is written; a failing mission (collision, stuck) ends in the summary.
RunSummary RunMission(const LoadedScenario& scenario, const RunOptions& options);

/// The extent of a sensor's rays in the level, yaw-aligned vehicle frame (the sensor is mounted
/// level, facing +x; roll and pitch in flight are a few degrees and ignored): what the mission
/// hands the planners as PlannerOptions::sensor_fov. A spinning LiDAR is all round.
exploration::SensorFov SensorFovOf(const sensor::RayPattern& pattern);

}  // namespace cb::sim
