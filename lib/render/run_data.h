// What `cavebench render` reads from a finished run directory (lib/sim/results.h describes the
// files): summary.json for the planner and world file, trajectory.csv for the path, map.bt (or
// map.ot) for the final map when the run saved one. Reads files only; it does not depend on the
// simulator. Malformed or missing files are InputErrors naming the file.
#pragma once

#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "core/geometry.h"

namespace octomap {
class OcTree;
}

namespace cb::render {

struct RunData {
  std::filesystem::path dir;
  std::string planner;                   // summary.json "planner"
  std::string world;                     // summary.json "world"
  std::filesystem::path world_file;      // summary.json "world_file", resolved to an existing file
  std::vector<double> times_s;           // trajectory.csv t_s, up to the requested time
  std::vector<Vec3> trajectory;          // trajectory.csv x, y, z
  double end_s = 0.0;                    // the last time in trajectory.csv (before cutting)
  std::shared_ptr<octomap::OcTree> map;  // null without map.bt / map.ot
  std::filesystem::path map_file;

  RunData();
  ~RunData();
};

/// Reads a run directory, keeping trajectory rows with t_s <= until_s. A relative world_file is
/// tried against the working directory, then the run directory and its ancestors.
RunData LoadRunData(const std::filesystem::path& dir, double until_s = std::numeric_limits<double>::infinity());

/// Parses trajectory.csv (needs columns t_s, x, y, z). Throws InputError naming the file and line.
void ReadTrajectoryCsv(const std::filesystem::path& path, std::vector<double>* times_s, std::vector<Vec3>* positions);

}  // namespace cb::render
