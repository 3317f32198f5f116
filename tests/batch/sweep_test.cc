// Sweep plans: grid expansion, ids, bad input, plans on disk, collection against hand-made cells.
#include "batch/sweep.h"

#include <gtest/gtest.h>

#include <map>
#include <set>

#include "core/atomic_file.h"
#include "core/error.h"
#include "sim/scenario.h"
#include "sweep_test_util.h"

namespace cb::batch {
namespace {

using testing::FreshDir;
using testing::ReadCsv;
using testing::ShortScenario;
using testing::WriteText;

InputError PlanError(const std::string& path) {
  try {
    PlanSweep(path);
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "expected an InputError from " << path;
  return InputError("", "", "");
}

TEST(SweepPlan, ThePaperTableFliesFiveNoisySeedsPerPlanner) {
  // A deterministic planner (REF, the frontier baselines) flies the same flight for every seed
  // unless the seed changes what it sees: the table's cells must have range noise on, and five
  // seeds per planner. Both tables: the paper cave's and the larger generated cave's.
  for (const char* name : {"paper_table.yaml", "paper_table_generated.yaml"}) {
    const std::string path = std::string(CAVEBENCH_SOURCE_DIR) + "/scenarios/" + name;
    const SweepPlan plan = PlanSweep(path);
    std::map<std::string, std::set<uint64_t>> seeds;
    for (const SweepCell& c : plan.cells) {
      const sim::LoadedScenario l = LoadCell(plan, c, path);
      EXPECT_DOUBLE_EQ(l.scenario.sensor.noise_std_m, 0.03) << name << " " << c.id;
      seeds[l.scenario.planner.name].insert(l.scenario.seed);
    }
    EXPECT_EQ(seeds.size(), 5u) << name;
    for (const auto& [planner, s] : seeds) EXPECT_EQ(s.size(), 5u) << name << " " << planner;
  }
}

TEST(SweepPlan, TheGeneratedCaveTableDiffersFromThePaperTableInItsWorldOnly) {
  // Cell by cell, the two tables resolve to the same configuration once the world is set aside.
  const std::string dir = std::string(CAVEBENCH_SOURCE_DIR) + "/scenarios/";
  const SweepPlan paper = PlanSweep(dir + "paper_table.yaml");
  const SweepPlan generated = PlanSweep(dir + "paper_table_generated.yaml");
  ASSERT_EQ(paper.cells.size(), generated.cells.size());
  for (size_t i = 0; i < paper.cells.size(); ++i) {
    sim::Scenario a = LoadCell(paper, paper.cells[i], dir + "paper_table.yaml").scenario;
    sim::Scenario b = LoadCell(generated, generated.cells[i], dir + "paper_table_generated.yaml").scenario;
    EXPECT_EQ(a.world, "worlds/ltu_cave.yaml");
    EXPECT_EQ(b.world, "worlds/paper_cave_large.yaml");
    b.world = a.world;
    EXPECT_EQ(YAML::Dump(sim::ResolvedConfig(a)), YAML::Dump(sim::ResolvedConfig(b))) << paper.cells[i].id;
  }
}

TEST(SweepPlan, GridIsTheCartesianProductFirstAxisOutermostThenExtraCells) {
  const auto dir = FreshDir("grid");
  const std::string path = WriteText(
      dir / "s.yaml",
      ShortScenario("sweep:\n  map.resolution_m: [0.5, 0.7]\n  seed: [1, 2, 3]\n"
                    "  cells:\n    - {map.resolution_m: 0.9, mission.duration_s: 4, mission.checkpoints_s: [4]}\n"));
  const SweepPlan plan = PlanSweep(path);
  ASSERT_EQ(plan.cells.size(), 7u);
  const double res[] = {0.5, 0.5, 0.5, 0.7, 0.7, 0.7};
  for (size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(plan.cells[i].index, i);
    EXPECT_EQ(plan.cells[i].origin, "grid");
    EXPECT_DOUBLE_EQ(plan.cells[i].overrides["map.resolution_m"].get<double>(), res[i]);
    EXPECT_EQ(plan.cells[i].overrides["seed"].get<int>(), static_cast<int>(i % 3) + 1);
  }
  EXPECT_EQ(plan.cells[6].origin, "cells[0]");
  EXPECT_EQ(plan.cells[6].overrides.size(), 3u);
  EXPECT_EQ(plan.cells[0].id.substr(0, 13), "res0.5-seed1-");
  EXPECT_EQ(plan.cells[6].id.rfind("res0.9-dur4-checkpoints4-", 0), 0u) << plan.cells[6].id;
  EXPECT_EQ((std::vector<std::string>{"map.resolution_m", "seed", "mission.duration_s", "mission.checkpoints_s"}),
            plan.keys);
  std::set<std::string> ids;
  for (const auto& c : plan.cells) ids.insert(c.id);
  EXPECT_EQ(ids.size(), plan.cells.size());
  EXPECT_EQ(plan.scenario_hash, ContentHash(ReadFile(path)));
}

TEST(SweepPlan, IdIsTheHashOfTheResolvedConfigurationAsLoadScenarioReadsIt) {
  const auto dir = FreshDir("ids");
  const std::string path =
      WriteText(dir / "s.yaml", ShortScenario("sweep: {seed: [1, 2], controller.name: [pd, nmpc]}"));
  const SweepPlan a = PlanSweep(path), b = PlanSweep(path);
  ASSERT_EQ(a.cells.size(), 4u);
  for (size_t i = 0; i < a.cells.size(); ++i) {
    EXPECT_EQ(a.cells[i].id, b.cells[i].id);  // stable across runs
    // Oracle: the scenario loaded by the ordinary path with the same overrides as --set.
    const sim::LoadedScenario l = sim::LoadScenario(path, CellAssignments(a, a.cells[i]));
    EXPECT_EQ(a.cells[i].id.substr(a.cells[i].id.size() - 16), ConfigHash(l.scenario));
  }
  EXPECT_EQ(a.cells[0].id.rfind("seed1-pd-", 0), 0u) << a.cells[0].id;

  // The same values written differently give the same ids.
  const std::string same =
      WriteText(dir / "same.yaml", ShortScenario("sweep: {seed: [1, 2], controller.name: ['pd', \"nmpc\"]}"));
  const SweepPlan c = PlanSweep(same);
  for (size_t i = 0; i < a.cells.size(); ++i) EXPECT_EQ(a.cells[i].id, c.cells[i].id);

  // A changed base value changes every id; a changed axis value only its cells'.
  std::string text = ShortScenario("sweep: {seed: [1, 2], controller.name: [pd, nmpc]}");
  text.replace(text.find("max_range_m: 30"), 15, "max_range_m: 25");
  const SweepPlan d = PlanSweep(WriteText(dir / "range.yaml", text));
  for (size_t i = 0; i < a.cells.size(); ++i) EXPECT_NE(a.cells[i].id, d.cells[i].id);
  const SweepPlan e =
      PlanSweep(WriteText(dir / "seed.yaml", ShortScenario("sweep: {seed: [1, 7], controller.name: [pd, nmpc]}")));
  EXPECT_EQ(a.cells[0].id, e.cells[0].id);
  EXPECT_EQ(a.cells[1].id, e.cells[1].id);
  EXPECT_NE(a.cells[2].id, e.cells[2].id);
  EXPECT_NE(a.cells[3].id, e.cells[3].id);
  // --set applies to every cell and enters the ids.
  const SweepPlan f = PlanSweep(path, {"sensor.noise_std_m=0.01"});
  for (size_t i = 0; i < a.cells.size(); ++i) EXPECT_NE(a.cells[i].id, f.cells[i].id);
}

TEST(SweepPlan, NoSweepBlockIsOneCell) {
  const auto dir = FreshDir("nosweep");
  const SweepPlan p = PlanSweep(WriteText(dir / "s.yaml", ShortScenario("")));
  ASSERT_EQ(p.cells.size(), 1u);
  EXPECT_EQ(p.cells[0].id.rfind("base-", 0), 0u);
  const SweepPlan q = PlanSweep(WriteText(dir / "cells.yaml", ShortScenario("sweep: {cells: [{seed: 4}, {seed: 5}]}")));
  ASSERT_EQ(q.cells.size(), 2u);  // extra cells only: no base cell
  EXPECT_EQ(q.cells[1].origin, "cells[1]");
}

TEST(SweepPlan, BadInputNamesTheFileAndTheSweepKey) {
  const auto dir = FreshDir("bad");
  struct Case {
    std::string block, key, words;
  };
  const std::vector<Case> cases = {
      {"sweep: {map.resolutoin_m: [0.3]}", "sweep.map.resolutoin_m", "unknown scenario key"},
      {"sweep: {seed: []}", "sweep.seed", "non-empty list"},
      {"sweep: {seed: 3}", "sweep.seed", "list of values"},
      {"sweep: [seed]", "sweep", "mapping"},
      {"sweep: {cells: [{bogus.key: 1}]}", "sweep.cells[0].bogus.key", "unknown scenario key"},
      {"sweep: {cells: [3]}", "sweep.cells[0]", "map of dotted keys"},
      {"sweep: {map.resolution_m: [0.5, -1]}", "sweep.map.resolution_m", "expected"},
      {"sweep: {controller.name: [pd, bogus]}", "sweep.controller.name", "one of"},
      {"sweep: {cells: [{seed: 2}, {seed: 2}]}", "sweep.cells[1]", "same configuration"},
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    std::filesystem::path file = dir / "s";
    file += std::to_string(i) + ".yaml";
    const std::string path = WriteText(file, ShortScenario(cases[i].block));
    const InputError e = PlanError(path);
    EXPECT_EQ(e.file(), path) << cases[i].block;
    EXPECT_EQ(e.key(), cases[i].key) << cases[i].block << ": " << e.what();
    EXPECT_NE(std::string(e.what()).find(cases[i].words), std::string::npos) << e.what();
  }
}

TEST(SweepPlan, PlanFileRoundTripsAndDetectsAChangedScenarioAndABadIndex) {
  const auto dir = FreshDir("planfile");
  const std::string path = WriteText(dir / "s.yaml", ShortScenario("sweep: {seed: [1, 2]}"));
  const SweepPlan p = PlanSweep(path, {"map.insert_range_m=8"});
  WriteFileAtomic(dir / "plan.json", PlanToJson(p).dump(2));
  const SweepPlan q = ReadPlan(dir / "plan.json");
  EXPECT_EQ(q.scenario_file, std::filesystem::absolute(path).string());
  EXPECT_EQ(q.scenario_hash, p.scenario_hash);
  EXPECT_EQ(q.sets, p.sets);
  ASSERT_EQ(q.cells.size(), 2u);
  EXPECT_EQ(q.cells[1].id, p.cells[1].id);
  EXPECT_EQ(q.cells[1].overrides, p.cells[1].overrides);
  EXPECT_NO_THROW(CheckPlanCurrent(q, "plan.json"));
  EXPECT_NO_THROW(LoadCell(q, q.cells[1], "plan.json"));

  try {
    PlanCell(q, 2, "plan.json");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "INDEX");
    EXPECT_NE(std::string(e.what()).find("out of range: the plan has 2 cells (0..1)"), std::string::npos) << e.what();
  }
  EXPECT_THROW(PlanCell(q, -1, "plan.json"), InputError);

  WriteText(path, ShortScenario("sweep: {seed: [1, 3]}"));
  try {
    CheckPlanCurrent(q, "plan.json");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "scenario_hash");
    EXPECT_NE(std::string(e.what()).find("changed since this plan was made"), std::string::npos);
  }
  WriteText(dir / "junk.json", "{\"cells\": []}");
  EXPECT_THROW(ReadPlan(dir / "junk.json"), InputError);
}

// Collection against hand-made cells: a finished one, a failed one, one never run.
TEST(SweepCollect, ResultsAndManifestFromHandMadeCells) {
  const auto dir = FreshDir("collect");
  const std::string path = WriteText(dir / "s.yaml", ShortScenario("sweep: {seed: [1, 2, 3]}"));
  const SweepPlan p = PlanSweep(path);
  WriteFileAtomic(dir / "plan.json", PlanToJson(p).dump(2));
  nlohmann::json s = {{"planner", "waypoints"},
                      {"voxel_res_m", 0.5},
                      {"duration_s", 5.0},
                      {"status", "time_limit"},
                      {"status_reason", "mission.duration_s reached"},
                      {"explored_volume_m3", 123.25},
                      {"distance_m", 4.5},
                      {"coverage", 0.125},
                      {"collisions", 0},
                      {"min_clearance_m", 1.5},
                      {"wall_time_s", 0.75},
                      {"real_time_factor", 6.5},
                      {"checkpoints",
                       {{{"t_s", 2.0}, {"explored_volume_m3", 50.5}, {"distance_m", 1.25}, {"reached", true}},
                        {{"t_s", 5.0}, {"explored_volume_m3", 123.25}, {"distance_m", 4.5}, {"reached", true}}}}};
  WriteText(CellDir(dir, p.cells[0]) / "summary.json", s.dump());
  WriteCellFailure(CellDir(dir, p.cells[1]), p.cells[1], "worlds/x.yaml: key 'world': not found", 2, false, "tail");
  const CollectCounts n = CollectSweep(dir);
  EXPECT_EQ(n.finished, 1u);
  EXPECT_EQ(n.failed, 1u);
  EXPECT_EQ(n.pending, 1u);

  const auto csv = ReadCsv(dir / "results.csv");
  EXPECT_EQ(csv.header, (std::vector<std::string>{
                            "index", "id", "seed", "status", "status_reason", "planner", "voxel_res_m", "duration_s",
                            "explored_volume_m3", "distance_m", "coverage", "collisions", "min_clearance_m",
                            "explored_volume_m3_at_2s", "distance_m_at_2s", "explored_volume_m3_at_5s",
                            "distance_m_at_5s", "wall_time_s", "real_time_factor"}));
  ASSERT_EQ(csv.rows.size(), 3u);
  EXPECT_EQ(csv.rows[0].at("id"), p.cells[0].id);
  EXPECT_EQ(csv.rows[0].at("seed"), "1");
  EXPECT_EQ(csv.rows[0].at("status"), "time_limit");
  EXPECT_EQ(csv.rows[0].at("explored_volume_m3"), "123.25");
  EXPECT_EQ(csv.rows[0].at("explored_volume_m3_at_2s"), "50.5");
  EXPECT_EQ(csv.rows[0].at("distance_m_at_2s"), "1.25");
  EXPECT_EQ(csv.rows[0].at("wall_time_s"), "0.75");
  EXPECT_EQ(csv.rows[1].at("status"), "failed");
  EXPECT_EQ(csv.rows[1].at("status_reason"), "worlds/x.yaml: key 'world': not found");
  EXPECT_EQ(csv.rows[1].at("explored_volume_m3"), "");
  EXPECT_EQ(csv.rows[2].at("status"), "pending");

  const auto m = nlohmann::json::parse(testing::Slurp(dir / "manifest.json"));
  EXPECT_EQ(m["counts"]["cells"], 3);
  EXPECT_EQ(m["counts"]["by_status"]["time_limit"], 1);
  ASSERT_EQ(m["failures"].size(), 1u);
  EXPECT_EQ(m["failures"][0]["id"], p.cells[1].id);
  EXPECT_EQ(m["failures"][0]["exit_code"], 2);
  EXPECT_EQ(m["cells"][2]["state"], "pending");
  EXPECT_TRUE(m["provenance"].contains("git_revision"));
}

}  // namespace
}  // namespace cb::batch
