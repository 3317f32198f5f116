// Test helpers for sweeps: fresh directories, a short scenario on the committed small cave, CSV
// reading, and running the cavebench binary.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace cb::batch::testing {

inline std::filesystem::path FreshDir(const std::string& name) {
  const auto dir = std::filesystem::path(CAVEBENCH_BINARY_DIR) / "test_tmp" / "sweep" / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline std::string SmallCave() { return std::string(CAVEBENCH_SOURCE_DIR) + "/worlds/small_cave.yaml"; }

/// A 5 s mission on the small cave (scripted waypoints, PD controller) followed by `sweep_block`
/// (YAML text starting with "sweep:", or empty).
inline std::string ShortScenario(const std::string& sweep_block, double duration_s = 5.0) {
  std::ostringstream s;
  s << "world: " << SmallCave() << "\n"
    << "seed: 1\n"
    << "mission: {duration_s: " << duration_s << ", checkpoints_s: [2, " << duration_s << "], return_home: false}\n"
    << "sensor: {model: vlp16, max_range_m: 30, rate_hz: 10, noise_std_m: 0.0}\n"
    << "map: {resolution_m: 0.5, insert_range_m: 10}\n"
    << "planner: {name: waypoints, waypoints: [[8.6, 11.3, 5.7], [9.5, 8.5, 5.7]]}\n"
    << "controller: {name: pd}\n"
    << sweep_block << "\n";
  return s.str();
}

inline std::string WriteText(const std::filesystem::path& p, const std::string& text) {
  std::filesystem::create_directories(p.parent_path());
  std::ofstream(p) << text;
  return p.string();
}

inline std::string Slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

/// A simple CSV (no quoted commas in the fields the tests look at): header and rows as maps.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::map<std::string, std::string>> rows;
};

inline std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cur += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        cur += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

inline Csv ReadCsv(const std::filesystem::path& p) {
  Csv csv;
  std::ifstream in(p);
  std::string line;
  if (!std::getline(in, line)) return csv;
  csv.header = SplitCsvLine(line);
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const auto f = SplitCsvLine(line);
    std::map<std::string, std::string> row;
    for (size_t i = 0; i < csv.header.size() && i < f.size(); ++i) row[csv.header[i]] = f[i];
    csv.rows.push_back(row);
  }
  return csv;
}

/// results.csv without the wall-clock columns, as text (the part two equal sweeps share).
inline std::string ResultsWithoutWallClock(const std::filesystem::path& p, const std::vector<std::string>& drop) {
  const Csv csv = ReadCsv(p);
  std::string out;
  for (const auto& h : csv.header) {
    bool skip = false;
    for (const auto& d : drop) skip |= (h == d);
    if (!skip) out += h + ",";
  }
  out += "\n";
  for (const auto& r : csv.rows) {
    for (const auto& h : csv.header) {
      bool skip = false;
      for (const auto& d : drop) skip |= (h == d);
      if (!skip) out += r.at(h) + ",";
    }
    out += "\n";
  }
  return out;
}

/// Runs a shell command, returns its exit code; output goes to `log`.
inline int Shell(const std::string& cmd, const std::filesystem::path& log) {
  const int rc = std::system((cmd + " >" + log.string() + " 2>&1").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

}  // namespace cb::batch::testing
