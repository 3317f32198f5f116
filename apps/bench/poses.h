// The recorded scan poses the replay benchmarks read (apps/bench/data/*.csv: a header, then
// t_s, x, y, z, roll, pitch, yaw per row).
#pragma once

#include <algorithm>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace cb::bench {

struct PoseRow {
  double t_s, x, y, z, roll, pitch, yaw;
};

/// `who` names the benchmark in the error for an unreadable file or a bad row.
inline std::vector<PoseRow> ReadPoses(const std::string& path, const std::string& who) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(who + ": cannot read " + path);
  std::vector<PoseRow> rows;
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream ss(line);
    PoseRow r;
    if (!(ss >> r.t_s >> r.x >> r.y >> r.z >> r.roll >> r.pitch >> r.yaw))
      throw std::runtime_error(who + ": bad row in " + path + ": " + line);
    rows.push_back(r);
  }
  return rows;
}

}  // namespace cb::bench
