// The paper's table (REF paper, Table: explored volume and distance, REF vs mbplanner): explored
// volume (m³) and distance flown (m) at the checkpoints (100, 300, 600, 900, 1200 s) for each
// planner, as the mean and sample standard deviation over the seeds when there are several.
// Built from the summary.json files of a sweep directory (or any directory tree of run
// directories) and formatted as Markdown (the paper's layout: one row per checkpoint, volume
// columns then distance columns) and as CSV (tidy: one row per checkpoint and group).
//
// Runs are grouped by planner and by every other swept key except the seed (from plan.json when
// there is one; otherwise by planner, world, voxel resolution and mission duration), and only the
// keys that differ between groups label them. This is not a plotting or regression tool: it only
// averages what the summaries recorded.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace cb::sim {

struct TableStat {
  size_t n = 0;
  double mean = 0.0;
  double stddev = 0.0;  // sample standard deviation (n - 1); NaN when n < 2
};

struct PaperTable {
  /// The keys that distinguish the groups, "planner" first, then dotted keys or summary fields.
  std::vector<std::string> group_keys;
  struct Group {
    std::vector<std::string> key_values;  // parallel to group_keys
    std::string label;                    // "ref-paper" or "ref-paper map.resolution_m=0.5"
    std::vector<std::string> seeds;       // of the runs in the group, in order
    /// Per checkpoint time (parallel to PaperTable::times).
    std::vector<TableStat> volume, distance;
  };
  std::vector<Group> groups;
  std::vector<double> times;         // every checkpoint time found, increasing
  std::vector<std::string> skipped;  // cells without a summary (failed or pending), "id (status)"
};

/// Reads every summary.json of `dir` (the plan's cells when dir/plan.json exists, else every
/// summary.json below dir) and averages the checkpoints. InputError naming dir when there is none.
PaperTable BuildPaperTable(const std::filesystem::path& dir);

std::string FormatTableMarkdown(const PaperTable& table);

/// Columns: time_s, group, each group key, n, explored_volume_m3_mean, explored_volume_m3_std,
/// distance_m_mean, distance_m_std (std empty when n < 2).
std::string FormatTableCsv(const PaperTable& table);

}  // namespace cb::sim
