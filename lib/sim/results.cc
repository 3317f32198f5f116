#include "sim/results.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <thread>

#include "core/atomic_file.h"
#include "core/error.h"

namespace cb::sim {

// Generated at build time by cmake/provenance.cmake.
const char* GitRevision();
const char* BuildType();
const char* CompilerId();

namespace {

struct Column {
  const char* name;
  double TimeseriesRow::*field;
  bool wall_clock = false;  // a measured time, not a simulated quantity
};

const std::vector<Column>& Columns() {
  static const std::vector<Column> cols = {
      {"t_s", &TimeseriesRow::t_s},
      {"explored_volume_m3", &TimeseriesRow::explored_volume_m3},
      {"free_volume_m3", &TimeseriesRow::free_volume_m3},
      {"occupied_volume_m3", &TimeseriesRow::occupied_volume_m3},
      {"coverage", &TimeseriesRow::coverage},
      {"distance_m", &TimeseriesRow::distance_m},
      {"speed_mps", &TimeseriesRow::speed_mps},
      {"yaw_rate_abs_rps", &TimeseriesRow::yaw_rate_abs_rps},
      {"clearance_m", &TimeseriesRow::clearance_m},
      {"frontiers", &TimeseriesRow::frontiers},
      {"sensor_ms", &TimeseriesRow::sensor_ms, true},
      {"mapping_ms", &TimeseriesRow::mapping_ms, true},
      {"planner_ms", &TimeseriesRow::planner_ms, true},
      {"control_ms", &TimeseriesRow::control_ms, true},
      {"wall_s", &TimeseriesRow::wall_s, true},
      {"surface_volume_m3", &TimeseriesRow::surface_volume_m3},
      {"actuation_effort", &TimeseriesRow::actuation_effort},
      {"yaw_effort", &TimeseriesRow::yaw_effort},
      {"map_memory_mb", &TimeseriesRow::map_memory_mb},
      {"coverage_known", &TimeseriesRow::coverage_known},
  };
  return cols;
}

// Shortest text that reads back to the same double ("%.17g" trimmed by trying fewer digits).
void AppendNumber(std::string& out, double x) {
  if (std::isnan(x)) return;  // empty field: not measured
  char buf[32];
  for (int prec = 6; prec <= 17; ++prec) {
    std::snprintf(buf, sizeof buf, "%.*g", prec, x);
    if (std::strtod(buf, nullptr) == x) break;
  }
  out += buf;
}

std::string LineMessage(int line_no, const std::string& what) {
  std::ostringstream os;
  os << "line " << line_no << ": " << what;
  return os.str();
}

}  // namespace

const std::vector<std::string>& TimeseriesColumns() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const auto& c : Columns()) n.push_back(c.name);
    return n;
  }();
  return names;
}

const std::vector<std::string>& TimeseriesWallClockColumns() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const auto& c : Columns())
      if (c.wall_clock) n.push_back(c.name);
    return n;
  }();
  return names;
}

std::string FormatTimeseriesCsv(const std::vector<TimeseriesRow>& rows, bool wall_clock_columns) {
  std::string out;
  const auto& cols = Columns();
  for (size_t i = 0; i < cols.size(); ++i) {
    if (i) out += ',';
    out += cols[i].name;
  }
  out += "\n";
  for (const auto& r : rows) {
    for (size_t i = 0; i < cols.size(); ++i) {
      if (i) out += ",";
      if (cols[i].wall_clock && !wall_clock_columns) continue;  // empty field
      AppendNumber(out, r.*(cols[i].field));
    }
    out += "\n";
  }
  return out;
}

std::string FormatTrajectoryCsv(const std::vector<TrajectoryRow>& rows) {
  std::string out = "t_s,x,y,z,roll,pitch,yaw,vx,vy,vz\n";
  for (const auto& r : rows) {
    const double f[] = {r.t_s, r.p.x(), r.p.y(), r.p.z(), r.roll, r.pitch, r.yaw, r.v.x(), r.v.y(), r.v.z()};
    for (int i = 0; i < 10; ++i) {
      if (i) out += ",";
      AppendNumber(out, f[i]);
    }
    out += "\n";
  }
  return out;
}

std::vector<TimeseriesRow> ReadTimeseriesCsv(const std::filesystem::path& path) {
  std::istringstream in(ReadFile(path));
  std::string line;
  if (!std::getline(in, line)) throw InputError(path.string(), "", "empty file, expected a CSV header");
  std::vector<std::string> header;
  {
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) header.push_back(cell);
  }
  std::vector<const Column*> map(header.size(), nullptr);
  for (size_t i = 0; i < header.size(); ++i)
    for (const auto& c : Columns())
      if (header[i] == c.name) map[i] = &c;
  if (header.empty() || header[0] != "t_s")
    throw InputError(path.string(), "", "expected a timeseries.csv header starting with t_s");
  std::vector<TimeseriesRow> rows;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    TimeseriesRow r;
    std::stringstream ss(line);
    std::string cell;
    size_t i = 0;
    for (; std::getline(ss, cell, ','); ++i) {
      if (i >= header.size()) throw InputError(path.string(), "", LineMessage(line_no, "more fields than the header"));
      if (!map[i]) continue;
      if (cell.empty()) {
        r.*(map[i]->field) = std::nan("");
        continue;
      }
      char* end = nullptr;
      const double x = std::strtod(cell.c_str(), &end);
      if (end == cell.c_str() || *end != '\0')
        throw InputError(path.string(), header[i], LineMessage(line_no, "expected a number (got '" + cell + "')"));
      r.*(map[i]->field) = x;
    }
    rows.push_back(r);
  }
  return rows;
}

nlohmann::json Provenance() {
  char host[256] = {0};
  ::gethostname(host, sizeof host - 1);
  nlohmann::json j;
  j["version"] = CAVEBENCH_VERSION;  // project(VERSION) in CMakeLists.txt, as `cavebench --version`
  j["git_revision"] = GitRevision();
  j["build_type"] = BuildType();
  j["compiler"] = CompilerId();
  j["arch"] = CAVEBENCH_ARCH[0] ? CAVEBENCH_ARCH : "default";  // -march of our own code (CMakeLists.txt)
  j["host"] = host;
  j["hardware_threads"] = std::thread::hardware_concurrency();
  std::ifstream cpu("/proc/cpuinfo");
  std::string l;
  while (std::getline(cpu, l))
    if (l.rfind("model name", 0) == 0) {
      j["cpu"] = l.substr(l.find(':') + 2);
      break;
    }
  return j;
}

void FinishRunDir(const std::filesystem::path& out_dir, const OutputOptions& outputs) {
  namespace fs = std::filesystem;
  std::error_code ec;
  for (const char* format : {"bt", "ot"})
    if (!(outputs.save_map && outputs.map_format == format)) fs::remove(out_dir / (std::string("map.") + format), ec);
}

std::string SummaryWorldFile(const std::filesystem::path& world, const std::filesystem::path& out_dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path w = fs::weakly_canonical(fs::absolute(world), ec);
  if (ec) return world.string();
  const fs::path dir = fs::weakly_canonical(fs::absolute(out_dir), ec);
  if (ec) return w.string();
  // Only when the two share a folder below the root: a path up to / and down again moves with
  // nothing.
  const auto first = [](const fs::path& p) {
    const fs::path r = p.relative_path();
    return r.empty() ? fs::path() : *r.begin();
  };
  if (first(dir).empty() || first(dir) != first(w)) return w.string();
  const fs::path rel = w.lexically_relative(dir);
  return rel.empty() ? w.string() : rel.string();
}

}  // namespace cb::sim
