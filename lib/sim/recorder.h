// The recorder: what the mission writes down while it flies. timeseries.csv rows (one per simulated
// second), trajectory.csv rows, the checkpoints of summary.json and the snapshots.
//
// A row's flight columns are taken at the row's time; its map columns (volumes, frontiers, tallies,
// memory) once the map holds every scan up to the row's time. With timing.map_pipeline a row falls
// at the end of a scan period, while that period's scan may still be in the map update beside the
// flight: the row's map columns stay pending and are filled when that update is finished
// (OnMapFinished), before the next update starts, where the map holds exactly the scans it held at
// the row. The row is the same as one taken after joining the update at the row; only when it is
// filled differs, so the main thread does not wait for the map at every row.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <vector>

#include "core/timer.h"
#include "sim/map_stage.h"
#include "sim/mission.h"
#include "sim/plant.h"
#include "sim/profiler.h"
#include "sim/results.h"

namespace cb::exploration {
class ExplorationPlanner;
}
namespace cb::world {
struct GroundTruth;
struct World;
}  // namespace cb::world

namespace cb::sim {

class Recorder {
 public:
  /// Everything referenced must outlive the recorder. `snapshot` may be empty (no renderer).
  Recorder(const Scenario& scenario, const world::World& world, const world::GroundTruth& truth, const MapStage& map,
           const exploration::ExplorationPlanner& planner, Profiler* profiler, const Stopwatch& wall,
           std::filesystem::path out_dir, SnapshotHook snapshot);

  /// The frontier count of the next rows: the last map update's, or a decision's (when it has one).
  void set_frontiers(size_t n) { frontiers_ = n; }

  void RecordTrajectory(double t, const vehicle::State& s);
  /// Whether a row's map columns wait for a map update (the loop joins it before the next row).
  bool row_pending() const { return row_pending_; }
  /// A row of timeseries.csv at t; `info`: also print the progress line once the row is filled.
  void LogRow(double t, bool info, Plant& plant);
  /// A map update has finished: its times go to the pending row (and the row is filled), or to the
  /// current second.
  void OnMapFinished(const MapUpdateTimes& times);

  /// The next snapshot time not taken yet is at or before t.
  bool SnapshotDue(double t) const;
  /// Renders the snapshot at t (the map must be joined) when a renderer is installed, and moves on
  /// to the next snapshot time.
  void TakeDueSnapshot(double t);
  /// After the mission (the map joined): snapshots asked for after it ended (completed early,
  /// collision) become one snapshot of the final state, at the time it ended; the last row is
  /// logged at that time unless one was; checkpoints after the end keep the final values, marked
  /// not reached (as the paper's table does for a planner that has finished).
  void Finish(double sim_time_s, Plant& plant);

  const std::vector<TimeseriesRow>& series() const { return series_; }
  const std::vector<TrajectoryRow>& trajectory() const { return trajectory_; }
  const nlohmann::json& checkpoints() const { return checkpoints_; }
  const nlohmann::json& snapshots() const { return snapshots_; }
  bool snapshots_asked() const { return !snapshot_times_.empty(); }
  double snapshot_wall_s() const { return snapshot_wall_s_; }

 private:
  void FillRow(TimeseriesRow& r);
  void Snapshot(double t);

  const Scenario& scenario_;
  const world::World& world_;
  const world::GroundTruth& truth_;
  const MapStage& map_;
  const exploration::ExplorationPlanner& planner_;
  Profiler* profiler_;
  const Stopwatch& wall_;
  std::filesystem::path out_dir_;
  SnapshotHook snapshot_;

  size_t frontiers_ = 0;
  std::vector<TimeseriesRow> series_;
  std::vector<TrajectoryRow> trajectory_;
  nlohmann::json checkpoints_ = nlohmann::json::array();
  size_t next_checkpoint_ = 0;
  bool row_pending_ = false;
  int64_t row_info_s_ = -1;             // the row's progress line, printed once the row is filled (-1: none)
  std::vector<double> snapshot_times_;  // outputs.snapshots_s, sorted
  size_t next_snapshot_ = 0;
  nlohmann::json snapshots_ = nlohmann::json::array();
  double snapshot_wall_s_ = 0.0;
};

}  // namespace cb::sim
