#include "render/run_data.h"

#include <nlohmann/json.hpp>
#include <octomap/OcTree.h>

#include <charconv>
#include <fstream>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"

namespace cb::render {

namespace fs = std::filesystem;

RunData::RunData() = default;
RunData::~RunData() = default;

namespace {

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream is(line);
  while (std::getline(is, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

double ParseNumber(const std::string& s, const fs::path& file, int line_no, const std::string& col) {
  double v = 0.0;
  const char* b = s.data();
  const char* e = s.data() + s.size();
  while (b < e && *b == ' ') ++b;
  const auto [p, ec] = std::from_chars(b, e, v);
  if (ec != std::errc() || p == b)
    throw InputError(file.string(), "",
                     "line " + std::to_string(line_no) + ": column " + col + ": expected a number (got '" + s + "')");
  return v;
}

fs::path ResolveWorldFile(const std::string& world_file, const fs::path& run_dir) {
  const fs::path p(world_file);
  if (p.is_absolute()) return p;
  // summary.json records the world relative to the run directory (SummaryWorldFile); older runs
  // recorded it as given, relative to the working directory of the run.
  if (fs::exists(run_dir / p)) return run_dir / p;
  if (fs::exists(p)) return p;
  for (fs::path d = fs::absolute(run_dir); !d.empty(); d = d.parent_path()) {
    if (fs::exists(d / p)) return d / p;
    if (d == d.parent_path()) break;
  }
  return p;
}

}  // namespace

void ReadTrajectoryCsv(const fs::path& path, std::vector<double>* times_s, std::vector<Vec3>* positions) {
  std::ifstream in(path);
  if (!in) throw InputError(path.string(), "", "cannot open the trajectory file");
  std::string line;
  if (!std::getline(in, line)) throw InputError(path.string(), "", "empty file (expected a header)");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  const std::vector<std::string> header = SplitCsv(line);
  int col[4] = {-1, -1, -1, -1};
  const char* names[4] = {"t_s", "x", "y", "z"};
  for (int k = 0; k < 4; ++k)
    for (size_t i = 0; i < header.size(); ++i)
      if (header[i] == names[k]) col[k] = static_cast<int>(i);
  for (int k = 0; k < 4; ++k)
    if (col[k] < 0)
      throw InputError(path.string(), "", std::string("header lacks column ") + names[k] + " (expected t_s,x,y,z,...)");
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::vector<std::string> cells = SplitCsv(line);
    if (cells.size() != header.size())
      throw InputError(path.string(), "",
                       "line " + std::to_string(line_no) + ": " + std::to_string(cells.size()) +
                           " fields, the header has " + std::to_string(header.size()));
    double v[4];
    for (int k = 0; k < 4; ++k) v[k] = ParseNumber(cells[col[k]], path, line_no, names[k]);
    times_s->push_back(v[0]);
    positions->emplace_back(v[1], v[2], v[3]);
  }
}

RunData LoadRunData(const fs::path& dir, double until_s) {
  if (!fs::is_directory(dir)) throw InputError(dir.string(), "", "not a run directory");
  RunData run;
  run.dir = dir;
  const fs::path summary_path = dir / "summary.json";
  nlohmann::json summary;
  try {
    summary = nlohmann::json::parse(ReadFile(summary_path));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(summary_path.string(), "", std::string("malformed JSON: ") + e.what());
  }
  auto get_string = [&](const char* key) -> std::string {
    if (!summary.contains(key) || !summary[key].is_string())
      throw InputError(summary_path.string(), key, "expected a string");
    return summary[key].get<std::string>();
  };
  run.planner = summary.value("planner", std::string());
  run.world = summary.value("world", std::string());
  run.world_file = ResolveWorldFile(get_string("world_file"), dir);
  if (!fs::exists(run.world_file))
    throw InputError(summary_path.string(), "world_file", "world file not found (got " + run.world_file.string() + ")");

  std::vector<double> t;
  std::vector<Vec3> p;
  ReadTrajectoryCsv(dir / "trajectory.csv", &t, &p);
  if (!t.empty()) run.end_s = t.back();
  for (size_t i = 0; i < t.size(); ++i) {
    if (t[i] > until_s) break;
    run.times_s.push_back(t[i]);
    run.trajectory.push_back(p[i]);
  }

  for (const char* name : {"map.bt", "map.ot"}) {
    const fs::path m = dir / name;
    if (!fs::exists(m)) continue;
    std::shared_ptr<octomap::OcTree> tree;
    if (m.extension() == ".bt") {
      tree = std::make_shared<octomap::OcTree>(0.1);
      if (!tree->readBinary(m.string())) throw InputError(m.string(), "", "cannot read the octree");
    } else {
      std::unique_ptr<octomap::AbstractOcTree> any(octomap::AbstractOcTree::read(m.string()));
      auto* oc = dynamic_cast<octomap::OcTree*>(any.get());
      if (!oc) throw InputError(m.string(), "", "not an octomap::OcTree");
      any.release();
      tree.reset(oc);
    }
    run.map = tree;
    run.map_file = m;
    break;
  }
  return run;
}

}  // namespace cb::render
