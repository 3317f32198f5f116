// The files a run directory holds: timeseries.csv (one row per simulated second), trajectory.csv,
// summary.json; docs/metrics.md defines every column and key. Their names are the project's
// interface: extend, never rename. Every file is written atomically (core/atomic_file.h), so an
// interrupted run never leaves half a file, and summary.json — written last — marks a finished run.
#pragma once

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <string>
#include <vector>

#include "core/geometry.h"
#include "sim/scenario.h"

namespace cb::sim {

/// One row of timeseries.csv. NaN fields are written empty (a metric the run does not produce).
struct TimeseriesRow {
  double t_s = 0;
  double explored_volume_m3 = 0, free_volume_m3 = 0, occupied_volume_m3 = 0, coverage = 0;
  double distance_m = 0, speed_mps = 0, yaw_rate_abs_rps = 0, clearance_m = 0;
  double frontiers = 0;
  double sensor_ms = 0, mapping_ms = 0, planner_ms = 0, control_ms = 0, wall_s = 0;
  // The columns after wall_s, in this order (a new column goes after the last).
  double surface_volume_m3 = 0;
  double actuation_effort = 0, yaw_effort = 0;
  double map_memory_mb = 0;
  // Fraction of the ground-truth reachable voxels the map knows (free or occupied). `coverage`
  // counts only mapped free volume, so it stays below 1 by the layer of voxels that hold a wall
  // surface (occupied in the map, free in the truth when their centre is inside); this one does not
  // have that bias.
  double coverage_known = 0;
};

/// Header of timeseries.csv, in the order of docs/metrics.md.
const std::vector<std::string>& TimeseriesColumns();

/// One row of trajectory.csv: t_s,x,y,z,roll,pitch,yaw,vx,vy,vz.
struct TrajectoryRow {
  double t_s;
  Vec3 p;
  double roll, pitch, yaw;
  Vec3 v;
};

/// The wall-clock columns of timeseries.csv (measurements, not simulation): sensor_ms, mapping_ms,
/// planner_ms, control_ms, wall_s.
const std::vector<std::string>& TimeseriesWallClockColumns();

/// timeseries.csv text. With wall_clock_columns false the wall-clock columns are written empty
/// (read back as NaN), so the text depends only on the simulation (outputs.wall_clock_columns).
std::string FormatTimeseriesCsv(const std::vector<TimeseriesRow>& rows, bool wall_clock_columns = true);
std::string FormatTrajectoryCsv(const std::vector<TrajectoryRow>& rows);

/// Parses a timeseries.csv back (for tables, regression and tests). Throws InputError naming the
/// file on a malformed one.
std::vector<TimeseriesRow> ReadTimeseriesCsv(const std::filesystem::path& path);

/// Converts a YAML tree to JSON; scalars become bool, integer, number or string, in that order of
/// preference (YAML 1.2 core schema spellings).
nlohmann::json YamlToJson(const YAML::Node& node);

/// Tidies a run directory after a mission wrote it: removes a map file (map.bt, map.ot) that this
/// run did not write (an earlier run's, which `render` would draw beside the new trajectory).
void FinishRunDir(const std::filesystem::path& out_dir, const OutputOptions& outputs);

/// summary.json's world_file: the world relative to the run directory when the two share a folder
/// below the root (a run directory moved with its worlds, same layout, still names its world),
/// absolute otherwise.
std::string SummaryWorldFile(const std::filesystem::path& world, const std::filesystem::path& out_dir);

/// Library versions and build facts recorded in every summary.json (OMPL-style self-describing logs).
nlohmann::json Provenance();

}  // namespace cb::sim
