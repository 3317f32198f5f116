// Parameter sweeps: a scenario's `sweep:` block expanded into a plan of cells, each cell
// one mission of the scenario with a few keys overridden; the state of a cell on disk (finished,
// failed, pending); running one cell; and collecting every cell of a sweep directory into
// results.csv and manifest.json.
//
// The sweep block names axes, dotted scenario keys mapped to lists of values, whose Cartesian
// product is the grid (first axis outermost, in file order), and optionally `cells:`, a list of
// extra cells, each a map of dotted keys to single values applied to the scenario alone (not
// crossed with the axes), e.g. "one 900 s mission at 0.9 m":
//
//   sweep:
//     map.resolution_m: [0.3, 0.5, 0.7, 0.9]
//     seed: [1, 2, 3]
//     cells:
//       - {map.resolution_m: 0.9, mission.duration_s: 900}
//
// With no axes the grid is empty when there are extra cells, and one cell (the scenario as it is)
// when there are none. A cell's id is a readable prefix from its overrides plus a hash of its
// whole resolved configuration, so it is stable across runs and changes with any value.
//
// A sweep directory holds plan.json, cells/<id>/ (a run directory; failed.json when the cell
// failed), and after collection results.csv and manifest.json. This is not a scheduler: the
// `cavebench sweep` command runs cells in local processes, and Slurm runs them as an array job
// (scripts/slurm/sweep.sbatch); both go through RunCell.
#pragma once

#include <nlohmann/json.hpp>

#include <atomic>
#include <filesystem>
#include <string>
#include <vector>

#include "sim/mission.h"
#include "sim/scenario.h"

namespace cb::batch {

struct SweepCell {
  size_t index = 0;
  /// Readable prefix from the overrides, then 16 hex digits of the resolved configuration's hash
  /// ("res0.5-seed2-3fa9c2d1e0b47a11"); also the name of the cell's directory.
  std::string id;
  /// Dotted key → value (JSON, which is also YAML), axes in order, then the extra cell's keys.
  nlohmann::ordered_json overrides = nlohmann::ordered_json::object();
  /// "grid" or "cells[i]": where in the sweep block the cell comes from.
  std::string origin;
};

struct SweepPlan {
  std::string scenario_file;      // absolute path
  std::string scenario_hash;      // ContentHash of the scenario file when planned
  std::vector<std::string> sets;  // --set assignments given to the sweep, applied to every cell first
  /// Every overridden key across the cells, in order of first appearance (the results.csv columns).
  std::vector<std::string> keys;
  std::vector<SweepCell> cells;
};

/// Most cells a sweep may have.
inline constexpr size_t kMaxSweepCells = 1'000'000;

/// 16 hex digits of a Mix64-based hash of the bytes.
std::string ContentHash(const std::string& bytes);

/// The hash of a resolved configuration (canonical JSON of ResolvedConfig, keys sorted).
std::string ConfigHash(const sim::Scenario& s);

/// Reads the scenario and its sweep block and expands the plan. Bad input throws InputError naming
/// the scenario file and `sweep.<key>`: an unknown scenario key, an axis that is not a non-empty
/// list, an extra cell that is not a map, a value the scenario schema refuses, two cells with the
/// same configuration, a --set on a key the sweep sets in its cells, more than kMaxSweepCells
/// cells. A world file that does not exist is not checked here: that cell fails when it runs, and
/// the sweep goes on.
SweepPlan PlanSweep(const std::string& scenario_path, const std::vector<std::string>& sets = {});

/// The --set assignments that make a cell: the sweep's own, then the cell's overrides.
std::vector<std::string> CellAssignments(const SweepPlan& plan, const SweepCell& cell);

nlohmann::ordered_json PlanToJson(const SweepPlan& plan);

/// Reads a plan.json; InputError naming it when malformed. Does not check the scenario (see
/// CheckPlanCurrent).
SweepPlan ReadPlan(const std::filesystem::path& plan_file);

/// InputError naming the plan when its scenario file is gone or changed since it was planned.
void CheckPlanCurrent(const SweepPlan& plan, const std::string& plan_file);

/// The cell at a (user-given) index; InputError naming the plan when out of range.
const SweepCell& PlanCell(const SweepPlan& plan, long long index, const std::string& plan_file);

/// Loads the scenario of one cell and checks that its configuration still hashes to the cell's id
/// (InputError otherwise: the binary's defaults changed since planning).
sim::LoadedScenario LoadCell(const SweepPlan& plan, const SweepCell& cell, const std::string& plan_file);

// ------------------------------------------------------------------------------------------------
// Cells on disk

/// kIncomplete: started (started.json) but neither finished nor failed: still running, or its
/// process was killed or crashed. Resume reruns pending and incomplete cells.
enum class CellState { kPending, kFinished, kFailed, kIncomplete };
const char* ToString(CellState s);

/// sweep_dir/cells/<id>.
std::filesystem::path CellDir(const std::filesystem::path& sweep_dir, const SweepCell& cell);

/// Finished when summary.json exists and is a complete summary (ReadRunSummary; a truncated or
/// empty one makes the cell incomplete, its problem in `failure`'s reason); failed when failed.json exists (and says
/// the cell did not merely get interrupted, which counts as pending); incomplete when only started.json exists; pending
/// otherwise. `failure` receives failed.json when there is one.
CellState ReadCellState(const std::filesystem::path& cell_dir, nlohmann::json* failure = nullptr);

/// Writes cell_dir/failed.json atomically: {id, index, reason, exit_code, interrupted, log_tail}.
void WriteCellFailure(const std::filesystem::path& cell_dir, const SweepCell& cell, const std::string& reason,
                      int exit_code, bool interrupted, const std::string& log_tail = "");

/// Removes the temporaries of atomic writes (`*.tmp.*`, core/atomic_file.h) left in dir (not
/// below it) by a process killed mid-write (SIGKILL, a crash). Only for a directory no other
/// process is writing to.
void RemoveStaleTemporaries(const std::filesystem::path& dir);

struct CellRunResult {
  bool ok = false;           // summary.json written (whatever the mission's end status)
  bool interrupted = false;  // stopped by stop_flag; the cell stays pending
  std::string reason;        // why it failed, or the mission's status and reason
  double wall_time_s = 0.0;
};

/// Runs one cell of a plan into CellDir(sweep_dir, cell): clears earlier results of the cell (and
/// stale temporaries), loads
/// it, runs the mission. Any error becomes failed.json with its reason (and a false `ok`), never an
/// exception; an interrupted mission's summary is renamed summary.interrupted.json so that the cell
/// is not taken for finished.
/// `snapshot` renders outputs.snapshots_s (the CLI passes the OSMesa renderer; empty: none).
CellRunResult RunCell(const SweepPlan& plan, const SweepCell& cell, const std::string& plan_file,
                      const std::filesystem::path& sweep_dir, bool quiet, const std::atomic<bool>* stop_flag,
                      sim::SnapshotHook snapshot = {});

// ------------------------------------------------------------------------------------------------
// Collection

/// results.csv columns that measure the wall clock (left out when comparing two sweeps).
const std::vector<std::string>& WallClockColumns();

struct CollectCounts {
  size_t finished = 0, failed = 0, pending = 0;
};

/// Reads sweep_dir/plan.json and every cell, writes sweep_dir/results.csv (one row per cell, in
/// plan order: index, id, the overridden keys, status, status_reason, the end metrics, each
/// checkpoint's volume and distance, wall time) and sweep_dir/manifest.json (cells with statuses,
/// failures with reasons, provenance). Failed and pending cells get a row with empty metrics.
CollectCounts CollectSweep(const std::filesystem::path& sweep_dir);

}  // namespace cb::batch
