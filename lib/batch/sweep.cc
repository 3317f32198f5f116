#include "batch/sweep.h"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <map>
#include <set>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/options.h"
#include "core/rng.h"
#include "batch/run_summary.h"
#include "sim/mission.h"
#include "sim/results.h"

namespace cb::batch {

using sim::EndStatus;
using sim::LoadedScenario;
using sim::RunOptions;
using sim::RunSummary;
using sim::SnapshotHook;

namespace fs = std::filesystem;
using ojson = nlohmann::ordered_json;

namespace {

std::string FormatNumber(double x) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += (c == '"') ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string JsonCsv(const nlohmann::json& v) {
  if (v.is_null()) return "";
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_float()) return FormatNumber(v.get<double>());
  return v.dump();
}

}  // namespace

const char* ToString(CellState s) {
  switch (s) {
    case CellState::kPending:
      return "pending";
    case CellState::kFinished:
      return "finished";
    case CellState::kFailed:
      return "failed";
    case CellState::kIncomplete:
      return "incomplete";
  }
  return "?";
}

fs::path CellDir(const fs::path& sweep_dir, const SweepCell& cell) { return sweep_dir / "cells" / cell.id; }

CellState ReadCellState(const fs::path& cell_dir, nlohmann::json* failure) {
  if (fs::is_regular_file(cell_dir / "summary.json")) {
    // Finished only with a whole, valid summary: a truncated or empty one (a disk filled up, a
    // hand edit) is a cell to run again, not a result.
    try {
      ReadRunSummary(cell_dir / "summary.json");
      return CellState::kFinished;
    } catch (const InputError& e) {
      if (failure) *failure = {{"reason", std::string("summary.json is not a complete summary: ") + e.what()}};
      return CellState::kIncomplete;
    }
  }
  if (fs::is_regular_file(cell_dir / "failed.json")) {
    nlohmann::json f;
    try {
      f = nlohmann::json::parse(ReadFile(cell_dir / "failed.json"));
    } catch (const nlohmann::json::exception&) {
      f = {{"reason", "failed.json is not valid JSON"}};
    }
    if (failure) *failure = f;
    if (f.value("interrupted", false)) return CellState::kPending;
    return CellState::kFailed;
  }
  if (fs::is_regular_file(cell_dir / "started.json")) return CellState::kIncomplete;
  return CellState::kPending;
}

void WriteCellFailure(const fs::path& cell_dir, const SweepCell& cell, const std::string& reason, int exit_code,
                      bool interrupted, const std::string& log_tail) {
  fs::create_directories(cell_dir);
  nlohmann::json j;
  j["id"] = cell.id;
  j["index"] = cell.index;
  j["reason"] = reason;
  j["exit_code"] = exit_code;
  j["interrupted"] = interrupted;
  j["log_tail"] = log_tail;
  WriteFileAtomic(cell_dir / "failed.json", j.dump(2) + "\n");
}

void RemoveStaleTemporaries(const fs::path& dir) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file() && e.path().filename().string().find(".tmp.") != std::string::npos)
      fs::remove(e.path(), ec);
}

CellRunResult RunCell(const SweepPlan& plan, const SweepCell& cell, const std::string& plan_file,
                      const fs::path& sweep_dir, bool quiet, const std::atomic<bool>* stop_flag,
                      SnapshotHook snapshot) {
  const fs::path dir = CellDir(sweep_dir, cell);
  CellRunResult r;
  try {
    fs::create_directories(dir);
    for (const char* f : {"summary.json", "failed.json", "summary.interrupted.json"}) fs::remove(dir / f);
    RemoveStaleTemporaries(dir);
    char host[256] = {0};
    ::gethostname(host, sizeof host - 1);
    WriteFileAtomic(
        dir / "started.json",
        nlohmann::json{{"id", cell.id}, {"index", cell.index}, {"host", host}, {"pid", ::getpid()}}.dump(2) + "\n");
    const LoadedScenario loaded = LoadCell(plan, cell, plan_file);
    RunOptions ro;
    ro.out_dir = dir;
    ro.quiet = quiet;
    ro.stop_flag = stop_flag;
    ro.snapshot = std::move(snapshot);
    const RunSummary s = sim::RunMission(loaded, ro);
    sim::FinishRunDir(dir, loaded.scenario.outputs);
    r.wall_time_s = s.wall_time_s;
    r.reason = std::string(ToString(s.status)) + ": " + s.status_reason;
    if (s.status == EndStatus::kInterrupted) {
      fs::rename(dir / "summary.json", dir / "summary.interrupted.json");
      r.interrupted = true;
      WriteCellFailure(dir, cell, "interrupted", 130, true);
      return r;
    }
    r.ok = true;
  } catch (const InputError& e) {
    r.reason = e.what();
    WriteCellFailure(dir, cell, r.reason, 2, false);
  } catch (const std::exception& e) {
    r.reason = std::string("internal error: ") + e.what();
    WriteCellFailure(dir, cell, r.reason, 3, false);
  }
  return r;
}

// ------------------------------------------------------------------------------------------------

const std::vector<std::string>& WallClockColumns() {
  static const std::vector<std::string> cols = {"wall_time_s", "real_time_factor"};
  return cols;
}

CollectCounts CollectSweep(const fs::path& sweep_dir) {
  const fs::path plan_file = sweep_dir / "plan.json";
  if (!fs::is_regular_file(plan_file))
    throw InputError(plan_file.string(), "", "no plan.json here: not a sweep directory (made by `cavebench sweep`)");
  const SweepPlan plan = ReadPlan(plan_file);

  struct Row {
    CellState state;
    nlohmann::json summary, failure;
  };
  std::vector<Row> rows;
  std::set<double> checkpoint_times;
  for (const auto& c : plan.cells) {
    Row r;
    const fs::path dir = CellDir(sweep_dir, c);
    r.state = ReadCellState(dir, &r.failure);
    if (r.state == CellState::kFinished) {
      r.summary = ReadRunSummary(dir / "summary.json");
      for (const auto& cp : r.summary.value("checkpoints", nlohmann::json::array()))
        checkpoint_times.insert(cp.value("t_s", 0.0));
    }
    rows.push_back(std::move(r));
  }

  // results.csv
  std::vector<std::string> header = {"index", "id"};
  header.insert(header.end(), plan.keys.begin(), plan.keys.end());
  for (const char* h : {"status", "status_reason", "planner", "voxel_res_m", "duration_s", "explored_volume_m3",
                        "distance_m", "coverage", "collisions", "min_clearance_m"})
    header.push_back(h);
  for (double t : checkpoint_times) {
    header.push_back("explored_volume_m3_at_" + FormatNumber(t) + "s");
    header.push_back("distance_m_at_" + FormatNumber(t) + "s");
  }
  header.insert(header.end(), WallClockColumns().begin(), WallClockColumns().end());

  std::string csv;
  for (size_t i = 0; i < header.size(); ++i) csv += (i ? "," : "") + CsvField(header[i]);
  csv += "\n";
  CollectCounts counts;
  ojson manifest_cells = ojson::array(), failures = ojson::array();
  std::map<std::string, int> by_status;
  std::set<std::string> revisions;
  for (size_t ci = 0; ci < plan.cells.size(); ++ci) {
    const SweepCell& c = plan.cells[ci];
    const Row& r = rows[ci];
    std::vector<std::string> f = {std::to_string(c.index), c.id};
    for (const auto& key : plan.keys)
      f.push_back(c.overrides.contains(key) ? JsonCsv(nlohmann::json::parse(c.overrides[key].dump())) : "");
    std::string status, reason;
    const nlohmann::json& s = r.summary;
    switch (r.state) {
      case CellState::kFinished:
        ++counts.finished;
        status = s.value("status", "?");
        reason = s.value("status_reason", "");
        if (s.contains("provenance")) revisions.insert(s["provenance"].value("git_revision", "?"));
        break;
      case CellState::kFailed:
        ++counts.failed;
        status = "failed";
        reason = r.failure.value("reason", "");
        failures.push_back({{"index", c.index},
                            {"id", c.id},
                            {"reason", reason},
                            {"exit_code", r.failure.value("exit_code", -1)},
                            {"log_tail", r.failure.value("log_tail", "")}});
        break;
      case CellState::kIncomplete:
        ++counts.pending;
        status = "incomplete";
        reason = r.failure.is_null()
                     ? "started but neither finished nor failed (still running, or its process was killed)"
                     : r.failure.value("reason", "");
        break;
      case CellState::kPending:
        ++counts.pending;
        status = "pending";
        reason = r.failure.is_null() ? "not run yet" : r.failure.value("reason", "");
        break;
    }
    ++by_status[status];
    f.push_back(status);
    f.push_back(reason);
    const bool have = r.state == CellState::kFinished;
    for (const char* k : {"planner", "voxel_res_m", "duration_s", "explored_volume_m3", "distance_m", "coverage",
                          "collisions", "min_clearance_m"})
      f.push_back(have && s.contains(k) ? JsonCsv(s[k]) : "");
    for (double t : checkpoint_times) {
      std::string vol, dist;
      if (have)
        for (const auto& cp : s.value("checkpoints", nlohmann::json::array()))
          if (cp.value("t_s", -1.0) == t) {
            vol = JsonCsv(cp.value("explored_volume_m3", nlohmann::json()));
            dist = JsonCsv(cp.value("distance_m", nlohmann::json()));
          }
      f.push_back(vol);
      f.push_back(dist);
    }
    for (const auto& k : WallClockColumns()) f.push_back(have && s.contains(k) ? JsonCsv(s[k]) : "");
    for (size_t i = 0; i < f.size(); ++i) csv += (i ? "," : "") + CsvField(f[i]);
    csv += "\n";

    ojson mc;
    mc["index"] = c.index;
    mc["id"] = c.id;
    mc["origin"] = c.origin;
    mc["overrides"] = c.overrides;
    mc["dir"] = (fs::path("cells") / c.id).string();
    mc["state"] = ToString(r.state);
    mc["status"] = status;
    mc["status_reason"] = reason;
    if (have) mc["wall_time_s"] = s.value("wall_time_s", 0.0);
    manifest_cells.push_back(std::move(mc));
  }
  WriteFileAtomic(sweep_dir / "results.csv", csv);

  ojson m;
  m["format"] = "cavebench-sweep-manifest/1";
  m["plan"] = "plan.json";
  m["scenario_file"] = plan.scenario_file;
  m["scenario_hash"] = plan.scenario_hash;
  m["sets"] = plan.sets;
  m["keys"] = plan.keys;
  m["counts"] = {{"cells", plan.cells.size()},
                 {"finished", counts.finished},
                 {"failed", counts.failed},
                 {"pending", counts.pending},
                 {"by_status", by_status}};
  m["cells"] = std::move(manifest_cells);
  m["failures"] = std::move(failures);
  ojson prov = ojson::parse(sim::Provenance().dump());
  prov["cell_git_revisions"] = std::vector<std::string>(revisions.begin(), revisions.end());
  m["provenance"] = std::move(prov);
  WriteFileAtomic(sweep_dir / "manifest.json", m.dump(2) + "\n");
  return counts;
}

}  // namespace cb::batch
