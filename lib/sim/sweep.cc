#include "sim/sweep.h"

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
#include "sim/mission.h"
#include "sim/results.h"

namespace cb::sim {

namespace fs = std::filesystem;
using ojson = nlohmann::ordered_json;

namespace {

constexpr const char* kPlanFormat = "cavebench-sweep-plan/1";
constexpr const char* kCellsKey = "cells";

std::string Hex64(uint64_t h) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

/// Dotted keys a sweep may name: every leaf option, and every block holding leaves.
const std::set<std::string>& SweepableKeys() {
  static const std::set<std::string> keys = [] {
    std::set<std::string> k;
    for (const OptionDoc& d : OptionLister::List(Scenario{})) {
      k.insert(d.key);
      for (size_t dot = d.key.find('.'); dot != std::string::npos; dot = d.key.find('.', dot + 1))
        k.insert(d.key.substr(0, dot));
    }
    return k;
  }();
  return keys;
}

void CheckSweepKey(const std::string& key, const std::string& file, const std::string& where) {
  if (key == "sweep")
    throw InputError(file, where, "a sweep cannot override the sweep block itself");
  if (!SweepableKeys().count(key))
    throw InputError(file, where,
                     "unknown scenario key '" + key + "' (`cavebench options` lists every key)");
}

std::string Sanitize(const std::string& s) {
  std::string out;
  for (char c : s) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '-' || c == '+';
    out += ok ? c : '_';
  }
  return out;
}

std::string ValueText(const ojson& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_array()) {
    std::string out;
    for (const auto& e : v) out += (out.empty() ? "" : "_") + ValueText(e);
    return out;
  }
  if (v.is_object()) return "map";
  return v.dump();
}

/// A short label for a key: the last component without its unit, abbreviated; empty for `name`
/// (planner.name=ref-paper reads best as "ref-paper").
std::string ShortKey(const std::string& key) {
  std::string last = key.substr(key.rfind('.') == std::string::npos ? 0 : key.rfind('.') + 1);
  if (last == "name") return "";
  for (const char* unit : {"_m3", "_mps", "_hz", "_m", "_s"}) {
    const std::string u(unit);
    if (last.size() > u.size() && last.compare(last.size() - u.size(), u.size(), u) == 0) {
      last.resize(last.size() - u.size());
      break;
    }
  }
  static const std::map<std::string, std::string> abbrev = {
      {"resolution", "res"}, {"duration", "dur"}, {"noise_std", "noise"}, {"max_speed", "vmax"},
      {"max_range", "range"}, {"world", "world"}, {"insert_range", "ins"}};
  const auto it = abbrev.find(last);
  return it == abbrev.end() ? last : it->second;
}

std::string CellPrefix(const ojson& overrides) {
  std::string out;
  for (const auto& [key, value] : overrides.items()) {
    std::string v = ValueText(value);
    if (key == "world") v = fs::path(v).stem().string();
    if (!out.empty()) out += '-';
    out += Sanitize(ShortKey(key) + v);
  }
  if (out.empty()) out = "base";
  if (out.size() > 80) out.resize(80);
  return out;
}

std::string Assignment(const std::string& key, const ojson& value) { return key + "=" + value.dump(); }

/// The scenario of one cell read exactly as LoadScenario reads it, but without resolving the world
/// (a missing world is the cell's failure, found when it runs).
Scenario ReadCellScenario(const YAML::Node& file_root, const std::string& file,
                          const std::vector<std::string>& sets, const SweepCell& cell) {
  YAML::Node root = YAML::Clone(file_root);
  for (const auto& s : sets) ApplyOverride(root, s, file + " (--set)");
  for (const auto& [key, value] : cell.overrides.items())
    ApplyOverride(root, Assignment(key, value), file);
  YAML::Node options(YAML::NodeType::Map);
  for (const auto& kv : root)
    if (kv.first.as<std::string>() != "sweep") options[kv.first.as<std::string>()] = kv.second;
  Scenario s;
  try {
    YamlReader::ReadInto(options, file, "", s);
    ValidateScenario(s, file);
  } catch (const InputError& e) {
    // Name the sweep entry that brought the bad value in, when it was one.
    for (const auto& [key, value] : cell.overrides.items()) {
      if (e.key() == key || e.key().rfind(key + ".", 0) == 0 || e.key().rfind(key + "[", 0) == 0) {
        const std::string where =
            cell.origin == "grid" ? "sweep." + key : "sweep." + cell.origin + "." + key;
        throw InputError(file, where, "value " + value.dump() + ": " + e.message());
      }
    }
    throw;
  }
  return s;
}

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

nlohmann::json ReadJsonFile(const fs::path& path) {
  try {
    return nlohmann::json::parse(ReadFile(path));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path.string(), "", std::string("not valid JSON: ") + e.what());
  }
}

}  // namespace

std::string ContentHash(const std::string& bytes) {
  uint64_t h = Mix64(0xC0FFEEull ^ bytes.size());
  for (size_t i = 0; i < bytes.size(); i += 8) {
    uint64_t chunk = 0;
    for (size_t k = 0; k < 8 && i + k < bytes.size(); ++k)
      chunk |= static_cast<uint64_t>(static_cast<unsigned char>(bytes[i + k])) << (8 * k);
    h = Mix64(h ^ chunk);
  }
  return Hex64(Mix64(h));
}

std::string ConfigHash(const Scenario& s) {
  // nlohmann::json keeps object keys sorted: the dump is canonical.
  return ContentHash(YamlToJson(ResolvedConfig(s)).dump());
}

SweepPlan PlanSweep(const std::string& scenario_path, const std::vector<std::string>& sets) {
  SweepPlan plan;
  plan.scenario_file = fs::absolute(scenario_path).lexically_normal().string();
  plan.scenario_hash = ContentHash(ReadFile(scenario_path));
  plan.sets = sets;
  const std::string& file = scenario_path;
  const YAML::Node file_root = LoadYamlFile(scenario_path);
  if (!file_root.IsMap()) throw InputError(file, "", "expected a scenario: a mapping of blocks");

  // The sweep block after the --set overrides (which may change it too).
  YAML::Node root = YAML::Clone(file_root);
  for (const auto& s : sets) ApplyOverride(root, s, file + " (--set)");
  const YAML::Node sweep = root["sweep"];

  std::vector<std::pair<std::string, std::vector<ojson>>> axes;
  std::vector<ojson> extra;
  if (sweep.IsDefined() && !sweep.IsNull()) {
    if (!sweep.IsMap())
      throw InputError(file, "sweep", "expected a mapping of dotted keys to lists of values");
    for (const auto& kv : sweep) {
      const std::string key = kv.first.as<std::string>();
      const std::string where = "sweep." + key;
      if (key == kCellsKey) {
        if (!kv.second.IsSequence())
          throw InputError(file, where, "expected a list of cells, each a map of dotted keys to values");
        for (size_t i = 0; i < kv.second.size(); ++i) {
          const YAML::Node c = kv.second[i];
          const std::string cwhere = where + "[" + std::to_string(i) + "]";
          if (!c.IsMap() || c.size() == 0)
            throw InputError(file, cwhere, "expected a non-empty map of dotted keys to values");
          ojson o = ojson::object();
          for (const auto& ckv : c) {
            const std::string ckey = ckv.first.as<std::string>();
            CheckSweepKey(ckey, file, cwhere + "." + ckey);
            o[ckey] = ojson::parse(YamlToJson(ckv.second).dump());
          }
          extra.push_back(std::move(o));
        }
        continue;
      }
      CheckSweepKey(key, file, where);
      if (!kv.second.IsSequence())
        throw InputError(file, where, "expected a list of values (got a single value; write [value])");
      if (kv.second.size() == 0) throw InputError(file, where, "expected a non-empty list of values");
      std::vector<ojson> values;
      for (const auto& v : kv.second) values.push_back(ojson::parse(YamlToJson(v).dump()));
      axes.emplace_back(key, std::move(values));
    }
  }

  // The grid, first axis outermost; then the extra cells.
  std::vector<SweepCell> cells;
  if (!axes.empty() || extra.empty()) {
    std::vector<size_t> at(axes.size(), 0);
    while (true) {
      SweepCell c;
      c.origin = "grid";
      for (size_t a = 0; a < axes.size(); ++a) c.overrides[axes[a].first] = axes[a].second[at[a]];
      cells.push_back(std::move(c));
      size_t a = axes.size();
      while (a > 0 && ++at[a - 1] == axes[a - 1].second.size()) at[--a] = 0;
      if (a == 0) break;
    }
  }
  for (size_t i = 0; i < extra.size(); ++i) {
    SweepCell c;
    c.origin = std::string(kCellsKey) + "[" + std::to_string(i) + "]";
    c.overrides = extra[i];
    cells.push_back(std::move(c));
  }

  std::map<std::string, size_t> by_hash;
  std::set<std::string> seen_keys;
  for (size_t i = 0; i < cells.size(); ++i) {
    SweepCell& c = cells[i];
    c.index = i;
    const Scenario s = ReadCellScenario(file_root, file, sets, c);
    const std::string hash = ConfigHash(s);
    c.id = CellPrefix(c.overrides) + "-" + hash;
    const auto [it, fresh] = by_hash.emplace(hash, i);
    if (!fresh)
      throw InputError(file, "sweep." + (c.origin == "grid" ? std::string("") : c.origin),
                       "cells " + std::to_string(it->second) + " and " + std::to_string(i) +
                           " have the same configuration (" + c.id + ")");
    for (const auto& [key, value] : c.overrides.items())
      if (seen_keys.insert(key).second) plan.keys.push_back(key);
  }
  plan.cells = std::move(cells);
  return plan;
}

std::vector<std::string> CellAssignments(const SweepPlan& plan, const SweepCell& cell) {
  std::vector<std::string> out = plan.sets;
  for (const auto& [key, value] : cell.overrides.items()) out.push_back(Assignment(key, value));
  return out;
}

ojson PlanToJson(const SweepPlan& plan) {
  ojson j;
  j["format"] = kPlanFormat;
  j["scenario_file"] = plan.scenario_file;
  j["scenario_hash"] = plan.scenario_hash;
  j["sets"] = plan.sets;
  j["keys"] = plan.keys;
  ojson cells = ojson::array();
  for (const auto& c : plan.cells)
    cells.push_back({{"index", c.index}, {"id", c.id}, {"origin", c.origin}, {"overrides", c.overrides}});
  j["cells"] = std::move(cells);
  return j;
}

SweepPlan ReadPlan(const fs::path& plan_file) {
  const std::string file = plan_file.string();
  ojson j;
  try {
    j = ojson::parse(ReadFile(plan_file));
  } catch (const ojson::exception& e) {
    throw InputError(file, "", std::string("not a valid plan (JSON): ") + e.what());
  }
  auto need = [&](const char* key) -> const ojson& {
    if (!j.is_object() || !j.contains(key))
      throw InputError(file, key, "missing: this is not a plan written by `cavebench sweep --plan`");
    return j[key];
  };
  if (need("format") != kPlanFormat)
    throw InputError(file, "format", std::string("expected ") + kPlanFormat);
  SweepPlan plan;
  try {
    plan.scenario_file = need("scenario_file").get<std::string>();
    plan.scenario_hash = need("scenario_hash").get<std::string>();
    plan.sets = need("sets").get<std::vector<std::string>>();
    plan.keys = need("keys").get<std::vector<std::string>>();
    for (const auto& c : need("cells")) {
      SweepCell cell;
      cell.index = c.at("index").get<size_t>();
      cell.id = c.at("id").get<std::string>();
      cell.origin = c.at("origin").get<std::string>();
      cell.overrides = c.at("overrides");
      if (cell.index != plan.cells.size())
        throw InputError(file, "cells", "cell indices must run 0, 1, 2, ... in order");
      plan.cells.push_back(std::move(cell));
    }
  } catch (const ojson::exception& e) {
    throw InputError(file, "", std::string("malformed plan: ") + e.what());
  }
  return plan;
}

void CheckPlanCurrent(const SweepPlan& plan, const std::string& plan_file) {
  if (!fs::is_regular_file(plan.scenario_file))
    throw InputError(plan_file, "scenario_file",
                     "the plan's scenario file " + plan.scenario_file + " no longer exists");
  const std::string now = ContentHash(ReadFile(plan.scenario_file));
  if (now != plan.scenario_hash)
    throw InputError(plan_file, "scenario_hash",
                     "the scenario file " + plan.scenario_file + " changed since this plan was made (hash " +
                         plan.scenario_hash + ", now " + now + "); plan again with `cavebench sweep " +
                         plan.scenario_file + " --plan --out DIR`");
}

const SweepCell& PlanCell(const SweepPlan& plan, long long index, const std::string& plan_file) {
  if (index < 0 || static_cast<size_t>(index) >= plan.cells.size())
    throw InputError(plan_file, "INDEX",
                     "cell index " + std::to_string(index) + " out of range: the plan has " +
                         std::to_string(plan.cells.size()) + " cells (0.." +
                         std::to_string(static_cast<long long>(plan.cells.size()) - 1) + ")");
  return plan.cells[static_cast<size_t>(index)];
}

LoadedScenario LoadCell(const SweepPlan& plan, const SweepCell& cell, const std::string& plan_file) {
  LoadedScenario loaded = LoadScenario(plan.scenario_file, CellAssignments(plan, cell));
  const std::string hash = ConfigHash(loaded.scenario);
  if (cell.id.size() < 16 || cell.id.compare(cell.id.size() - 16, 16, hash) != 0)
    throw InputError(plan_file, "cells[" + std::to_string(cell.index) + "].id",
                     "the cell's configuration now hashes to " + hash + ", not as planned (" + cell.id +
                         "): the cavebench binary's defaults changed since; plan again");
  return loaded;
}

// ------------------------------------------------------------------------------------------------

const char* ToString(CellState s) {
  switch (s) {
    case CellState::kPending: return "pending";
    case CellState::kFinished: return "finished";
    case CellState::kFailed: return "failed";
    case CellState::kIncomplete: return "incomplete";
  }
  return "?";
}

fs::path CellDir(const fs::path& sweep_dir, const SweepCell& cell) { return sweep_dir / "cells" / cell.id; }

CellState ReadCellState(const fs::path& cell_dir, nlohmann::json* failure) {
  if (fs::is_regular_file(cell_dir / "summary.json")) return CellState::kFinished;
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

void WriteCellFailure(const fs::path& cell_dir, const SweepCell& cell, const std::string& reason,
                      int exit_code, bool interrupted, const std::string& log_tail) {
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
    WriteFileAtomic(dir / "started.json",
                    nlohmann::json{{"id", cell.id}, {"index", cell.index}, {"host", host}, {"pid", ::getpid()}}
                            .dump(2) +
                        "\n");
    const LoadedScenario loaded = LoadCell(plan, cell, plan_file);
    RunOptions ro;
    ro.out_dir = dir;
    ro.quiet = quiet;
    ro.stop_flag = stop_flag;
    ro.snapshot = std::move(snapshot);
    const RunSummary s = RunMission(loaded, ro);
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
      r.summary = ReadJsonFile(dir / "summary.json");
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
        reason = "started but neither finished nor failed (still running, or its process was killed)";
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
  ojson prov = ojson::parse(Provenance().dump());
  prov["cell_git_revisions"] = std::vector<std::string>(revisions.begin(), revisions.end());
  m["provenance"] = std::move(prov);
  WriteFileAtomic(sweep_dir / "manifest.json", m.dump(2) + "\n");
  return counts;
}

}  // namespace cb::sim
