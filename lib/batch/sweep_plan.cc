// The plan half of sweeps (batch/sweep.h): the sweep block expanded into cells, their ids, the plan
// file written and read back, and a cell's scenario loaded. It needs the scenario reader only, not
// the mission, so the sweep-block fuzz target (tests/fuzz/fuzz_sweep) compiles it alone.
#include <algorithm>
#include <cstdio>
#include <map>
#include <set>

#include "batch/sweep.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/options.h"
#include "core/options_json.h"
#include "core/rng.h"
#include "sim/results.h"

namespace cb::batch {

using sim::LoadedScenario;
using sim::Scenario;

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
  if (key == "sweep") throw InputError(file, where, "a sweep cannot override the sweep block itself");
  if (!SweepableKeys().count(key))
    throw InputError(file, where, "unknown scenario key '" + key + "' (`cavebench options` lists every key)");
}

std::string Sanitize(const std::string& s) {
  std::string out;
  for (char c : s) {
    const bool ok =
        (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '-' || c == '+';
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
      {"resolution", "res"},  {"duration", "dur"}, {"noise_std", "noise"}, {"max_speed", "vmax"},
      {"max_range", "range"}, {"world", "world"},  {"insert_range", "ins"}};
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

/// The scenario file with the --set overrides applied and without its sweep block: what every
/// cell starts from. Made once per plan, so that a cell costs the same whatever the size of the
/// sweep block (copying the whole file per cell made planning quadratic in the number of cells).
YAML::Node CellBase(const YAML::Node& file_root, const std::string& file, const std::vector<std::string>& sets) {
  YAML::Node root = YAML::Clone(file_root);
  for (const auto& s : sets) ApplyOverride(root, s, file + " (--set)");
  YAML::Node options(YAML::NodeType::Map);
  for (const auto& kv : root)
    if (kv.first.as<std::string>() != "sweep") options[kv.first.as<std::string>()] = kv.second;
  return options;
}

/// The scenario of one cell read exactly as LoadScenario reads it, but without resolving the world
/// (a missing world is the cell's failure, found when it runs).
Scenario ReadCellScenario(const YAML::Node& base, const std::string& file, const SweepCell& cell) {
  YAML::Node options = YAML::Clone(base);
  for (const auto& [key, value] : cell.overrides.items()) ApplyOverride(options, Assignment(key, value), file);
  Scenario s;
  try {
    YamlReader::ReadInto(options, file, "", s);
    sim::ValidateScenario(s, file);
  } catch (const InputError& e) {
    // Name the sweep entry that brought the bad value in, when it was one.
    for (const auto& [key, value] : cell.overrides.items()) {
      if (e.key() == key || e.key().rfind(key + ".", 0) == 0 || e.key().rfind(key + "[", 0) == 0) {
        const std::string where = cell.origin == "grid" ? "sweep." + key : "sweep." + cell.origin + "." + key;
        throw InputError(file, where, "value " + value.dump() + ": " + e.message());
      }
    }
    throw;
  }
  return s;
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
  // nlohmann::json keeps object keys sorted: the dump is canonical. Written from the options
  // directly: the same JSON as YamlToJson(ResolvedConfig(s)) (core/options_json.h), without the
  // YAML tree, which cost most of a cell's planning.
  return ContentHash(JsonWriter::Write(s).dump());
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
    if (!sweep.IsMap()) throw InputError(file, "sweep", "expected a mapping of dotted keys to lists of values");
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
            o[ckey] = ojson::parse(sim::YamlToJson(ckv.second).dump());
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
      for (const auto& v : kv.second) values.push_back(ojson::parse(sim::YamlToJson(v).dump()));
      axes.emplace_back(key, std::move(values));
    }
  }

  // Every cell is a mission and a directory: a grid larger than this is a typo, not a plan (and
  // expanding it would exhaust memory first).
  double grid = axes.empty() && !extra.empty() ? 0.0 : 1.0;
  for (const auto& [key, values] : axes) grid *= static_cast<double>(values.size());
  if (grid + static_cast<double>(extra.size()) > static_cast<double>(kMaxSweepCells))
    throw InputError(file, "sweep",
                     "the sweep has " + FormatShortest(grid + static_cast<double>(extra.size())) +
                         " cells (the axes' product and the extra cells), more than " + std::to_string(kMaxSweepCells) +
                         "; split it into several sweeps");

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

  // A --set is applied to every cell before the cell's own values; on a key the sweep sets it
  // would be overridden in the cells that set it and not in the others. Refused: the sweep block
  // is the place to change a key the sweep varies.
  std::set<std::string> swept;
  for (const auto& c : cells)
    for (const auto& [key, value] : c.overrides.items()) swept.insert(key);
  for (const auto& a : sets) {
    const std::string key = a.substr(0, a.find('='));
    for (const auto& k : swept)
      if (k == key || k.rfind(key + ".", 0) == 0 || key.rfind(k + ".", 0) == 0)
        throw InputError(file + " (--set)", key,
                         "the sweep block sets '" + k +
                             "' in its cells, and a --set cannot override a key the "
                             "sweep varies; change it in the sweep block, or leave the --set out");
  }

  const YAML::Node base = CellBase(file_root, file, sets);
  std::map<std::string, size_t> by_hash;
  std::set<std::string> seen_keys;
  for (size_t i = 0; i < cells.size(); ++i) {
    SweepCell& c = cells[i];
    c.index = i;
    const Scenario s = ReadCellScenario(base, file, c);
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
  if (need("format") != kPlanFormat) throw InputError(file, "format", std::string("expected ") + kPlanFormat);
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
  LoadedScenario loaded = sim::LoadScenario(plan.scenario_file, CellAssignments(plan, cell));
  const std::string hash = ConfigHash(loaded.scenario);
  if (cell.id.size() < 16 || cell.id.compare(cell.id.size() - 16, 16, hash) != 0)
    throw InputError(plan_file, "cells[" + std::to_string(cell.index) + "].id",
                     "the cell's configuration now hashes to " + hash + ", not as planned (" + cell.id +
                         "): the cavebench binary's defaults changed since; plan again");
  return loaded;
}

// ------------------------------------------------------------------------------------------------

}  // namespace cb::batch
