#include "batch/table.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <set>

#include "core/atomic_file.h"
#include "batch/run_summary.h"
#include "batch/sweep.h"
#include "core/error.h"

namespace cb::batch {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

/// out += a + b + ...; without temporaries (GCC 12 warns falsely on "literal" + std::string&&).
template <class... A>
void Append(std::string& out, const A&... a) {
  (out.append(a), ...);
}

std::string Num(double x) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

std::string Text(const json& v) {
  if (v.is_null()) return "";
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_float()) return Num(v.get<double>());
  return v.dump();
}

// Every key the table reads, with its type: a summary with a wrong type is an InputError naming
// the file and the key, not a JSON library message.
json ReadSummary(const fs::path& p) { return ReadRunSummary(p); }

TableStat Stats(const std::vector<double>& x) {
  TableStat s;
  s.n = x.size();
  s.stddev = std::numeric_limits<double>::quiet_NaN();
  if (x.empty()) {
    s.mean = std::numeric_limits<double>::quiet_NaN();
    return s;
  }
  double sum = 0;
  for (double v : x) sum += v;
  s.mean = sum / static_cast<double>(x.size());
  if (x.size() >= 2) {
    double ss = 0;
    for (double v : x) ss += (v - s.mean) * (v - s.mean);
    s.stddev = std::sqrt(ss / static_cast<double>(x.size() - 1));
  }
  return s;
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += (c == '"') ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

/// A run that ended this way did not finish its mission: values after its end are frozen.
bool IsFailure(const std::string& status) {
  return status == "collision" || status == "stuck" || status == "interrupted";
}

/// "12.5 ± 1.0", with " †" when some run of the group had failed before this checkpoint.
std::string Cell(const TableStat& s, size_t ended_by_failure) {
  if (s.n == 0) return "–";
  char buf[96];
  if (s.n >= 2)
    std::snprintf(buf, sizeof buf, "%.1f ± %.1f", s.mean, s.stddev);
  else
    std::snprintf(buf, sizeof buf, "%.1f", s.mean);
  std::string out = buf;
  if (ended_by_failure > 0) out += " †";
  return out;
}

bool IsRef(const std::string& planner) { return planner == "ref-paper" || planner == "ref-code"; }

/// Each REF group with the mbplanner group whose other group keys are equal, and their ratios.
std::vector<PaperTable::Ratio> PairRefWithBaseline(const PaperTable& t) {
  std::vector<PaperTable::Ratio> ratios;
  auto ratio = [](const TableStat& a, const TableStat& b) {
    return a.n == 0 || b.n == 0 || b.mean == 0.0 ? std::numeric_limits<double>::quiet_NaN() : a.mean / b.mean;
  };
  for (const auto& ref : t.groups) {
    if (!IsRef(ref.key_values[0])) continue;
    for (const auto& base : t.groups) {
      if (base.key_values[0] != "mbplanner" ||
          !std::equal(ref.key_values.begin() + 1, ref.key_values.end(), base.key_values.begin() + 1))
        continue;
      PaperTable::Ratio r{ref.label, base.label, {}, {}};
      for (size_t ti = 0; ti < t.times.size(); ++ti) {
        r.volume.push_back(ratio(ref.volume[ti], base.volume[ti]));
        r.distance.push_back(ratio(ref.distance[ti], base.distance[ti]));
      }
      ratios.push_back(std::move(r));
    }
  }
  return ratios;
}

/// The paper's row at time t, or null.
const PaperRow* PaperRowAt(double t) {
  for (const PaperRow& row : PaperRows())
    if (row.t_s == t) return &row;
  return nullptr;
}

std::string Ratio2(double x) {
  if (std::isnan(x)) return "–";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", x);
  return buf;
}

}  // namespace

PaperTable BuildPaperTable(const fs::path& dir) {
  struct Run {
    std::vector<std::string> values;  // parallel to all_keys
    std::string seed;
    json checkpoints;
    PaperTable::Group::Outcome outcome;
  };
  auto outcome_of = [](const json& s) {
    PaperTable::Group::Outcome o;
    o.seed = Text(s.value("seed", json()));
    o.status = s.value("status", std::string());
    o.status_reason = s.value("status_reason", std::string());
    o.duration_s = s.value("duration_s", 0.0);
    o.explored_volume_m3 = s.value("explored_volume_m3", 0.0);
    o.distance_m = s.value("distance_m", 0.0);
    o.collisions = s.value("collisions", 0);
    o.homed = s.value("homed", false);
    return o;
  };
  std::vector<std::string> all_keys;
  std::vector<Run> runs;
  PaperTable table;

  if (fs::is_regular_file(dir / "plan.json")) {
    const SweepPlan plan = ReadPlan(dir / "plan.json");
    all_keys.push_back("planner");
    for (const auto& k : plan.keys)
      if (k != "seed" && k != "planner.name" && k != "planner") all_keys.push_back(k);
    for (const auto& c : plan.cells) {
      const fs::path cell_dir = CellDir(dir, c);
      const CellState state = ReadCellState(cell_dir);
      if (state != CellState::kFinished) {
        table.skipped.push_back(c.id + " (" + ToString(state) + ")");
        continue;
      }
      const json s = ReadSummary(cell_dir / "summary.json");
      Run r;
      r.values.push_back(s.value("planner", "?"));
      for (size_t k = 1; k < all_keys.size(); ++k)
        r.values.push_back(c.overrides.contains(all_keys[k]) ? Text(json::parse(c.overrides[all_keys[k]].dump())) : "");
      r.seed = Text(s.value("seed", json()));
      r.checkpoints = s.value("checkpoints", json::array());
      r.outcome = outcome_of(s);
      runs.push_back(std::move(r));
    }
  } else {
    all_keys = {"planner", "world", "voxel_res_m", "mission_duration_s"};
    std::vector<fs::path> files;
    if (fs::is_directory(dir))
      for (const auto& e : fs::recursive_directory_iterator(dir))
        if (e.is_regular_file() && e.path().filename() == "summary.json") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      const json s = ReadSummary(f);
      Run r;
      for (const auto& k : all_keys) r.values.push_back(Text(s.value(k, json())));
      r.seed = Text(s.value("seed", json()));
      r.checkpoints = s.value("checkpoints", json::array());
      r.outcome = outcome_of(s);
      runs.push_back(std::move(r));
    }
  }
  if (runs.empty()) throw InputError(dir.string(), "", "no finished runs (summary.json) found to tabulate");

  // Keep the planner and the keys that differ between runs.
  std::vector<size_t> shown = {0};
  for (size_t k = 1; k < all_keys.size(); ++k)
    for (const auto& r : runs)
      if (r.values[k] != runs.front().values[k]) {
        shown.push_back(k);
        break;
      }
  for (size_t k : shown) table.group_keys.push_back(all_keys[k]);

  std::set<double> times;
  for (const auto& r : runs)
    for (const auto& cp : r.checkpoints) times.insert(cp.value("t_s", 0.0));
  table.times.assign(times.begin(), times.end());

  std::map<std::vector<std::string>, size_t> index;
  std::vector<std::vector<const Run*>> members;
  for (const auto& r : runs) {
    std::vector<std::string> key;
    for (size_t k : shown) key.push_back(r.values[k]);
    const auto [it, fresh] = index.emplace(key, table.groups.size());
    if (fresh) {
      PaperTable::Group g;
      g.key_values = key;
      g.label = key[0];
      for (size_t i = 1; i < key.size(); ++i) g.label += " " + table.group_keys[i] + "=" + key[i];
      table.groups.push_back(std::move(g));
      members.emplace_back();
    }
    table.groups[it->second].seeds.push_back(r.seed);
    table.groups[it->second].outcomes.push_back(r.outcome);
    members[it->second].push_back(&r);
  }
  for (size_t g = 0; g < table.groups.size(); ++g) {
    for (double t : table.times) {
      std::vector<double> vol, dist;
      for (const Run* r : members[g])
        for (const auto& cp : r->checkpoints)
          if (cp.value("t_s", -1.0) == t) {
            vol.push_back(cp.value("explored_volume_m3", 0.0));
            dist.push_back(cp.value("distance_m", 0.0));
          }
      table.groups[g].volume.push_back(Stats(vol));
      table.groups[g].distance.push_back(Stats(dist));
      size_t failed = 0;
      for (const Run* r : members[g])
        if (IsFailure(r->outcome.status) && r->outcome.duration_s < t) ++failed;
      table.groups[g].ended_by_failure.push_back(failed);
    }
  }
  table.ratios = PairRefWithBaseline(table);
  return table;
}

const std::vector<PaperRow>& PaperRows() {
  static const std::vector<PaperRow> rows = {{100, 3578, 3840, 163, 154},
                                             {300, 7854, 6958, 284, 236},
                                             {600, 11367, 8438, 670, 476},
                                             {900, 14477, 9851, 1066, 781},
                                             {1200, 17524, 12760, 1185, 962}};
  return rows;
}

std::string FormatTableMarkdown(const PaperTable& t) {
  std::string out;
  out +=
      "Explored volume (m³) and distance flown (m) at each checkpoint; mean ± sample standard "
      "deviation over the seeds where a group has several runs.\n\n";
  for (const auto& g : t.groups) {
    Append(out, "- ", g.label, ": ", std::to_string(g.seeds.size()), " run(s), seed(s) ");
    for (size_t i = 0; i < g.seeds.size(); ++i) Append(out, i ? ", " : "", g.seeds[i]);
    out += "\n";
  }
  out += "\n| time (s) |";
  for (const auto& g : t.groups) Append(out, " volume (m³) ", g.label, " |");
  for (const auto& g : t.groups) Append(out, " distance (m) ", g.label, " |");
  out += "\n|---:|";
  for (size_t i = 0; i < 2 * t.groups.size(); ++i) out += "---:|";
  out += "\n";
  for (size_t ti = 0; ti < t.times.size(); ++ti) {
    Append(out, "| ", Num(t.times[ti]), " |");
    for (const auto& g : t.groups) Append(out, " ", Cell(g.volume[ti], g.ended_by_failure[ti]), " |");
    for (const auto& g : t.groups) Append(out, " ", Cell(g.distance[ti], g.ended_by_failure[ti]), " |");
    out += "\n";
  }
  bool any_failure = false;
  for (const auto& g : t.groups)
    for (const auto& o : g.outcomes) any_failure |= IsFailure(o.status);
  if (any_failure)
    out +=
        "\n† includes a run that had already ended by a collision, stuck or interruption: its values "
        "are frozen at the end of that run.\n";
  if (!t.ratios.empty()) {
    out +=
        "\nREF against mbplanner: the ratio of the means at each checkpoint, beside the ratio in the REF "
        "paper's table (its simulated cave, one run per planner).\n\n| time (s) | REF | baseline | volume ratio | "
        "paper | distance ratio | paper |\n|---:|---|---|---:|---:|---:|---:|\n";
    for (size_t ti = 0; ti < t.times.size(); ++ti)
      for (const auto& r : t.ratios) {
        const PaperRow* p = PaperRowAt(t.times[ti]);
        const double nan = std::numeric_limits<double>::quiet_NaN();
        Append(out, "| ", Num(t.times[ti]), " | ", r.ref_group, " | ", r.baseline_group, " | ", Ratio2(r.volume[ti]),
               " | ", Ratio2(p ? p->ref_volume_m3 / p->mbplanner_volume_m3 : nan), " | ", Ratio2(r.distance[ti]), " | ",
               Ratio2(p ? p->ref_distance_m / p->mbplanner_distance_m : nan), " |\n");
      }
  }
  out +=
      "\nHow each run ended:\n\n| run | seed | status | end (s) | volume (m³) | distance (m) | homed | reason |\n"
      "|---|---:|---|---:|---:|---:|---|---|\n";
  for (const auto& g : t.groups)
    for (const auto& o : g.outcomes) {
      char nums[128];
      std::snprintf(nums, sizeof nums, "%.1f | %.1f | %.1f", o.duration_s, o.explored_volume_m3, o.distance_m);
      Append(out, "| ", g.label, " | ", o.seed, " | ", o.status.empty() ? std::string("?") : o.status, " | ", nums,
             " | ", o.homed ? "yes" : "no", " | ", o.status_reason, " |\n");
    }
  if (!t.skipped.empty()) {
    out += "\nNot included (no summary.json): ";
    for (size_t i = 0; i < t.skipped.size(); ++i) Append(out, i ? ", " : "", t.skipped[i]);
    out += ".\n";
  }
  return out;
}

std::string FormatTableCsv(const PaperTable& t) {
  std::string out = "time_s,group";
  for (const auto& k : t.group_keys) Append(out, ",", CsvField(k));
  out += ",n,explored_volume_m3_mean,explored_volume_m3_std,distance_m_mean,distance_m_std,ended_by_failure\n";
  auto num = [](double x) { return std::isnan(x) ? std::string() : Num(x); };
  for (size_t ti = 0; ti < t.times.size(); ++ti)
    for (const auto& g : t.groups) {
      Append(out, Num(t.times[ti]), ",", CsvField(g.label));
      for (const auto& v : g.key_values) Append(out, ",", CsvField(v));
      Append(out, ",", std::to_string(g.volume[ti].n), ",", num(g.volume[ti].mean), ",", num(g.volume[ti].stddev), ",",
             num(g.distance[ti].mean), ",", num(g.distance[ti].stddev), ",", std::to_string(g.ended_by_failure[ti]),
             "\n");
    }
  return out;
}

std::string FormatRunsCsv(const PaperTable& t) {
  std::string out = "group,seed,status,status_reason,duration_s,explored_volume_m3,distance_m,collisions,homed\n";
  for (const auto& g : t.groups)
    for (const auto& o : g.outcomes)
      Append(out, CsvField(g.label), ",", CsvField(o.seed), ",", CsvField(o.status), ",", CsvField(o.status_reason),
             ",", Num(o.duration_s), ",", Num(o.explored_volume_m3), ",", Num(o.distance_m), ",",
             std::to_string(o.collisions), ",", o.homed ? "true" : "false", "\n");
  return out;
}

std::string FormatRatiosCsv(const PaperTable& t) {
  std::string out =
      "time_s,ref_group,baseline_group,volume_ratio,paper_volume_ratio,distance_ratio,paper_distance_ratio\n";
  auto num = [](double x) { return std::isnan(x) ? std::string() : Num(x); };
  for (size_t ti = 0; ti < t.times.size(); ++ti)
    for (const auto& r : t.ratios) {
      const PaperRow* p = PaperRowAt(t.times[ti]);
      Append(out, Num(t.times[ti]), ",", CsvField(r.ref_group), ",", CsvField(r.baseline_group), ",", num(r.volume[ti]),
             ",", p ? Num(p->ref_volume_m3 / p->mbplanner_volume_m3) : std::string(), ",", num(r.distance[ti]), ",",
             p ? Num(p->ref_distance_m / p->mbplanner_distance_m) : std::string(), "\n");
    }
  return out;
}

}  // namespace cb::batch
