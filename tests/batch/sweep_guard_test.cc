// Guards around sweeps and output folders: planning cost linear in the number of cells, a --set on
// a swept key refused, a folder of cells already run not rerun without --resume or --force, a
// truncated or empty summary not taken for a finished cell, and the advisory lock that keeps two
// cavebench processes out of one folder. Runs under a ctest TIMEOUT (a planning regression back to
// quadratic cost shows as a time-out, not as a timed assertion).
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/options_json.h"
#include "core/output_dir.h"
#include "batch/run_summary.h"
#include "batch/sweep.h"
#include "sim/results.h"
#include "sim/scenario.h"
#include "sweep_test_util.h"

namespace cb::batch {
namespace {

namespace fs = std::filesystem;
using sim::LoadedScenario;
using sim::LoadScenario;
using sim::ResolvedConfig;
using sim::YamlToJson;
using testing::FreshDir;
using testing::Shell;
using testing::ShortScenario;
using testing::Slurp;
using testing::WriteText;

const std::string kExe = CAVEBENCH_EXE;

TEST(SweepGuards, PlanningManyCellsIsNotQuadratic) {
  // 8,000 extra cells. With the whole file copied per cell, planning grew with the square of the
  // cell count (4,000 cells took minutes); linear, 8,000 take well under the TIMEOUT of this test
  // (tests/batch/CMakeLists.txt), also under the sanitizers, and quadratic cost runs past it.
  const auto dir = FreshDir("many_cells");
  std::string block = "sweep:\n  cells:\n";
  for (int i = 0; i < 8000; ++i) block += "    - {seed: " + std::to_string(i + 1) + "}\n";
  const std::string scenario = WriteText(dir / "s.yaml", ShortScenario(block));
  const SweepPlan plan = PlanSweep(scenario);
  ASSERT_EQ(plan.cells.size(), 8000u);
  EXPECT_EQ(plan.cells[7999].overrides["seed"], 8000);
  EXPECT_EQ(plan.keys, std::vector<std::string>{"seed"});
}

TEST(SweepGuards, ConfigHashIsTheHashOfTheResolvedYamlAsJson) {
  // Oracle: the YAML route the hash was defined by (ResolvedConfig, then YAML to JSON). The direct
  // JSON writer must give the same JSON, so cell ids stay what they were: every bundled scenario,
  // every planner, and values the writer spells in its own way (large and tiny numbers, lists,
  // waypoints, a plugin's free-form options).
  std::vector<LoadedScenario> scenarios;
  for (const auto& e : fs::recursive_directory_iterator(fs::path(CAVEBENCH_SOURCE_DIR) / "scenarios"))
    if (e.is_regular_file() && e.path().extension() == ".yaml") scenarios.push_back(LoadScenario(e.path().string()));
  for (const std::string& planner : exploration::PlannerOptions::RegisteredPlannerNames())
    if (planner != "plugin")
      scenarios.push_back(
          LoadScenario(std::string(CAVEBENCH_SOURCE_DIR) + "/scenarios/smoke.yaml", {"planner.name=" + planner}));
  scenarios.push_back(LoadScenario(
      std::string(CAVEBENCH_SOURCE_DIR) + "/scenarios/smoke.yaml",
      {"planner.name=waypoints", "planner.waypoints=[[1, 2, 3.25], [4.5, 0.1, 2]]", "seed=9007199254740993",
       "map.resolution_m=0.30000000000000004", "mission.duration_s=1e7", "sensor.noise_std_m=1e-300",
       "planner.plugin={path: lib.so, options: {a: [1, x, 2.5], b: {c: true, d: ''}}}"}));
  ASSERT_GT(scenarios.size(), 10u);
  for (const LoadedScenario& l : scenarios) {
    const nlohmann::json fast = JsonWriter::Write(l.scenario), yaml = YamlToJson(ResolvedConfig(l.scenario));
    EXPECT_EQ(fast, yaml) << l.file << " " << (l.overrides.empty() ? "" : l.overrides.front());
    EXPECT_EQ(ConfigHash(l.scenario), ContentHash(yaml.dump())) << l.file;
  }
}

TEST(SweepGuards, ASetOnASweptKeyIsRefusedAndOthersApplyToEveryCell) {
  const auto dir = FreshDir("set_conflict");
  const std::string scenario =
      WriteText(dir / "s.yaml", ShortScenario("sweep:\n  seed: [1, 2]\n  cells:\n    - {map.resolution_m: 0.7}\n"));
  for (const char* set : {"seed=3", "map.resolution_m=0.4", "map={resolution_m: 0.4}"}) {
    try {
      PlanSweep(scenario, {set});
      ADD_FAILURE() << set << " accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("cannot override a key the sweep varies"), std::string::npos) << e.what();
    }
  }
  const SweepPlan plan = PlanSweep(scenario, {"vehicle.max_speed_mps=1.25"});
  ASSERT_EQ(plan.cells.size(), 3u);
  for (const auto& c : plan.cells) {
    const std::vector<std::string> a = CellAssignments(plan, c);
    EXPECT_EQ(a.front(), "vehicle.max_speed_mps=1.25");
  }
}

TEST(SweepGuards, AFolderOfRunCellsIsNotRerunWithoutResumeOrForce) {
  const auto dir = FreshDir("rerun");
  const std::string scenario = WriteText(dir / "s.yaml", ShortScenario("sweep: {seed: [1]}", 2.0));
  const fs::path out = dir / "out";
  ASSERT_EQ(Shell(kExe + " sweep " + scenario + " --out " + out.string() + " --quiet", dir / "first.log"), 0)
      << Slurp(dir / "first.log");
  const SweepPlan plan = ReadPlan(out / "plan.json");
  const fs::path summary = CellDir(out, plan.cells[0]) / "summary.json";
  const std::string before = Slurp(summary);
  EXPECT_EQ(Shell(kExe + " sweep " + scenario + " --out " + out.string() + " --quiet", dir / "again.log"), 2);
  EXPECT_NE(Slurp(dir / "again.log").find("holds 1 of this sweep's 1 cells already run"), std::string::npos)
      << Slurp(dir / "again.log");
  EXPECT_EQ(Slurp(summary), before);

  // A truncated or empty summary is not a finished cell: --resume runs it again.
  for (const std::string& broken : {before.substr(0, before.size() / 2), std::string("{}\n")}) {
    WriteText(summary, broken);
    nlohmann::json why;
    EXPECT_EQ(ReadCellState(CellDir(out, plan.cells[0]), &why), CellState::kIncomplete);
    EXPECT_NE(why.value("reason", "").find("summary.json"), std::string::npos) << why.dump();
    ASSERT_EQ(Shell(kExe + " sweep " + scenario + " --out " + out.string() + " --resume", dir / "resume.log"), 0)
        << Slurp(dir / "resume.log");
    EXPECT_NE(Slurp(dir / "resume.log").find("1 to run, 0 finished"), std::string::npos) << Slurp(dir / "resume.log");
    EXPECT_EQ(ReadCellState(CellDir(out, plan.cells[0])), CellState::kFinished);
  }
  // --force runs it again.
  EXPECT_EQ(Shell(kExe + " sweep " + scenario + " --out " + out.string() + " --force --quiet", dir / "force.log"), 0)
      << Slurp(dir / "force.log");
}

TEST(SweepGuards, ASummaryWithWrongTypesNamesTheFileAndKey) {
  const auto dir = FreshDir("summary_types");
  const fs::path run = dir / "runs" / "a";
  WriteText(run / "summary.json",
            R"({"planner": "x", "status": "completed", "status_reason": "", "seed": 1, "duration_s": "long",)"
            R"( "explored_volume_m3": 1, "distance_m": 1, "collisions": 0, "homed": true, "checkpoints": []})");
  try {
    ReadRunSummary(run / "summary.json");
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), (run / "summary.json").string());
    EXPECT_EQ(e.key(), "duration_s");
  }
  EXPECT_EQ(Shell(kExe + " table " + (dir / "runs").string(), dir / "table.log"), 2);
  EXPECT_NE(Slurp(dir / "table.log").find((run / "summary.json").string() + ": key 'duration_s'"), std::string::npos)
      << Slurp(dir / "table.log");
}

TEST(OutputFolders, TheLockKeepsASecondProcessOutAndNamesTheHolder) {
  const auto dir = FreshDir("lock");
  {
    const DirLock held(dir, "test holder");
    // A second lock on the folder (another open file description) is refused, naming the holder.
    try {
      DirLock second(dir, "second");
      ADD_FAILURE() << "second lock taken";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("pid " + std::to_string(::getpid())), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("test holder"), std::string::npos) << e.what();
    }
    // So are a run and a sweep writing into it.
    const std::string scenario = WriteText(dir / "../lock_s.yaml", ShortScenario("sweep: {seed: [1]}", 3.0));
    EXPECT_EQ(Shell(kExe + " run " + scenario + " --out " + dir.string(), dir / "../lock_run.log"), 2);
    EXPECT_NE(Slurp(dir / "../lock_run.log").find("another cavebench process"), std::string::npos)
        << Slurp(dir / "../lock_run.log");
    EXPECT_EQ(Shell(kExe + " sweep " + scenario + " --out " + dir.string(), dir / "../lock_sweep.log"), 2);
    EXPECT_NE(Slurp(dir / "../lock_sweep.log").find("test holder"), std::string::npos)
        << Slurp(dir / "../lock_sweep.log");
  }
  // Released: the lock file is gone and the folder can be locked again.
  EXPECT_FALSE(fs::exists(dir / DirLock::kFileName));
  const DirLock again(dir, "again");
}

TEST(OutputFolders, AnUnwritableOutIsFoundBeforeFlying) {
  const auto dir = FreshDir("unwritable");
  WriteText(dir / "a_file", "x");
  for (const fs::path& out : {dir / "a_file", dir / "a_file" / "sub", fs::path("/proc/cavebench_out")}) {
    try {
      EnsureWritableDir(out, "--out");
      ADD_FAILURE() << out << " accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), out.string());
    }
  }
  if (::geteuid() != 0) {  // root writes anywhere
    fs::create_directories(dir / "ro");
    fs::permissions(dir / "ro", fs::perms::owner_read | fs::perms::owner_exec);
    EXPECT_THROW(EnsureWritableDir(dir / "ro", "--out"), InputError);
    fs::permissions(dir / "ro", fs::perms::owner_all);
  }
  EnsureWritableDir(dir / "new" / "deeper", "--out");
  EXPECT_TRUE(fs::is_directory(dir / "new" / "deeper"));
  EXPECT_TRUE(fs::is_empty(dir / "new" / "deeper"));  // the probe file is removed
}

}  // namespace
}  // namespace cb::batch
