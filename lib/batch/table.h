// The paper's table (REF paper, Table: explored volume and distance, REF vs mbplanner): explored
// volume (m³) and distance flown (m) at the checkpoints (100, 300, 600, 900, 1200 s) for each
// planner, as the mean and sample standard deviation over the seeds when there are several.
// Built from the summary.json files of a sweep directory (or any directory tree of run
// directories) and formatted as Markdown (the paper's layout: one row per checkpoint, volume
// columns then distance columns) and as CSV (tidy: one row per checkpoint and group).
//
// Runs are grouped by planner and by every other swept key except the seed (from plan.json when
// there is one; otherwise by planner, world, voxel resolution and mission duration), and only the
// keys that differ between groups label them. Each run's outcome (completed, time limit, stuck,
// collision, interrupted) is kept beside the averages, and a checkpoint value taken after a run had
// already failed is marked, so a collision never hides behind a frozen volume. Where the runs hold a
// REF planner and mbplanner, the table also gives REF's ratio to mbplanner at each checkpoint beside
// the ratio of the paper's own table. This is not a plotting or regression tool: it only averages
// what the summaries recorded.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace cb::batch {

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
    /// Per checkpoint time: how many of the group's runs had already ended by a failure (collision,
    /// stuck, interrupted) before that time, so their values there are frozen at the failure.
    std::vector<size_t> ended_by_failure;
    /// How each run of the group ended, in the order of `seeds`.
    struct Outcome {
      std::string seed;
      std::string status;         // completed, time_limit, stuck, collision, interrupted ("" if absent)
      std::string status_reason;  // the summary's explanation
      double duration_s = 0.0;    // simulated time at the end of the run
      double explored_volume_m3 = 0.0;
      double distance_m = 0.0;
      int collisions = 0;
      bool homed = false;
    };
    std::vector<Outcome> outcomes;
  };
  std::vector<Group> groups;
  std::vector<double> times;         // every checkpoint time found, increasing
  std::vector<std::string> skipped;  // cells without a summary (failed or pending), "id (status)"

  /// REF against the baseline, as the paper compares them: for each group of a REF planner
  /// (ref-paper, ref-code) and the mbplanner group with the same values of every other group key
  /// (the same world, resolution, ...), the ratio of their means at each checkpoint.
  struct Ratio {
    std::string ref_group, baseline_group;  // the two groups' labels
    std::vector<double> volume, distance;   // parallel to times; NaN where either mean is missing
  };
  std::vector<Ratio> ratios;
};

/// One row of the REF paper's own table (Table "Exploration volume and distance from multiple
/// runs"): REF and mbplanner in the authors' simulated cave.
struct PaperRow {
  double t_s;
  double ref_volume_m3, mbplanner_volume_m3;
  double ref_distance_m, mbplanner_distance_m;
};
/// The paper's rows at 100, 300, 600, 900 and 1200 s.
const std::vector<PaperRow>& PaperRows();

/// Reads every summary.json of `dir` (the plan's cells when dir/plan.json exists, else every
/// summary.json below dir) and averages the checkpoints. InputError naming dir when there is none.
PaperTable BuildPaperTable(const std::filesystem::path& dir);

std::string FormatTableMarkdown(const PaperTable& table);

/// Columns: time_s, group, each group key, n, explored_volume_m3_mean, explored_volume_m3_std,
/// distance_m_mean, distance_m_std (std empty when n < 2), ended_by_failure (runs of the group that
/// had ended by a collision, stuck or interruption before time_s).
std::string FormatTableCsv(const PaperTable& table);

/// One row per run: group, seed, status, status_reason, duration_s, explored_volume_m3, distance_m,
/// collisions, homed. Written beside the table as table_runs.csv.
std::string FormatRunsCsv(const PaperTable& table);

/// One row per checkpoint time and REF/mbplanner pair of groups: time_s, ref_group, baseline_group,
/// volume_ratio, paper_volume_ratio, distance_ratio, paper_distance_ratio (the paper's columns
/// empty at a time its table has no row for). Written beside the table as table_ratios.csv.
std::string FormatRatiosCsv(const PaperTable& table);

}  // namespace cb::batch
