// End-to-end sweeps through the cavebench binary: a failing cell does not stop the sweep, resume
// after an interruption equals an uninterrupted sweep, run-cell's bad-input errors, the table
// command's files.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <thread>

#include "sim/sweep.h"
#include "sweep_test_util.h"

extern char** environ;

namespace cb::sim {
namespace {

namespace fs = std::filesystem;
using testing::FreshDir;
using testing::ReadCsv;
using testing::ResultsWithoutWallClock;
using testing::Shell;
using testing::ShortScenario;
using testing::Slurp;
using testing::WriteText;

const std::string kExe = CAVEBENCH_EXE;

TEST(SweepCli, AFailingCellDoesNotStopTheSweepAndIsListedWithItsReason) {
  const auto dir = FreshDir("failing");
  const std::string scenario = WriteText(
      dir / "s.yaml", ShortScenario("sweep: {world: [" + testing::SmallCave() + ", " + (dir / "missing.yaml").string() +
                                    "], seed: [1]}"));
  const fs::path out = dir / "out";
  EXPECT_EQ(Shell(kExe + " sweep " + scenario + " --out " + out.string() + " -j 2", dir / "sweep.log"), 1)
      << Slurp(dir / "sweep.log");
  auto csv = ReadCsv(out / "results.csv");
  ASSERT_EQ(csv.rows.size(), 2u) << Slurp(dir / "sweep.log");
  EXPECT_EQ(csv.rows[0].at("status"), "time_limit") << Slurp(dir / "sweep.log");
  EXPECT_NE(csv.rows[0].at("explored_volume_m3"), "");
  EXPECT_EQ(csv.rows[1].at("status"), "failed");
  EXPECT_NE(csv.rows[1].at("status_reason").find("missing.yaml' not found"), std::string::npos)
      << csv.rows[1].at("status_reason");
  auto m = nlohmann::json::parse(Slurp(out / "manifest.json"));
  ASSERT_EQ(m["failures"].size(), 1u);
  EXPECT_EQ(m["failures"][0]["exit_code"], 1);
  EXPECT_NE(m["failures"][0]["log_tail"].get<std::string>().find("not found"), std::string::npos);

  // --resume leaves both alone; --retry-failed runs the failed cell again (and it fails again).
  const fs::path good = out / "cells" / csv.rows[0].at("id") / "summary.json";
  const std::string before = Slurp(good);
  EXPECT_EQ(Shell(kExe + " sweep " + scenario + " --out " + out.string() + " --resume", dir / "resume.log"), 1);
  EXPECT_NE(Slurp(dir / "resume.log").find("0 to run, 1 finished, 1 failed skipped"), std::string::npos)
      << Slurp(dir / "resume.log");
  EXPECT_EQ(Shell(kExe + " sweep " + scenario + " --out " + out.string() + " --retry-failed", dir / "retry.log"), 1);
  EXPECT_NE(Slurp(dir / "retry.log").find("1 to run, 1 finished"), std::string::npos) << Slurp(dir / "retry.log");
  EXPECT_EQ(Slurp(good), before);  // the finished cell was not rerun
}

pid_t Spawn(const std::vector<std::string>& args, const fs::path& log) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  std::vector<char*> argv;
  std::vector<std::string> copy = args;
  for (auto& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  EXPECT_EQ(posix_spawn(&pid, copy[0].c_str(), &fa, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&fa);
  return pid;
}

size_t CountSummaries(const fs::path& out) {
  size_t n = 0;
  if (!fs::is_directory(out / "cells")) return 0;
  for (const auto& e : fs::directory_iterator(out / "cells")) n += fs::is_regular_file(e.path() / "summary.json");
  return n;
}

TEST(SweepCli, ResumeAfterAnInterruptionEqualsAnUninterruptedSweep) {
  const auto dir = FreshDir("resume");
  const std::string scenario =
      WriteText(dir / "s.yaml", ShortScenario("sweep: {seed: [1, 2], sensor.noise_std_m: [0.0, 0.02]}"));
  const fs::path ref = dir / "ref", part = dir / "part";
  ASSERT_EQ(Shell(kExe + " sweep " + scenario + " --out " + ref.string() + " -j 2", dir / "ref.log"), 0)
      << Slurp(dir / "ref.log");

  // Stop a one-at-a-time sweep (SIGTERM, as Ctrl-C or a job scheduler would) once a cell finished.
  const pid_t pid = Spawn({kExe, "sweep", scenario, "--out", part.string(), "-j", "1"}, dir / "part.log");
  const auto t0 = std::chrono::steady_clock::now();
  while (CountSummaries(part) == 0 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ::kill(pid, SIGTERM);
  int st = 0;
  ASSERT_EQ(::waitpid(pid, &st, 0), pid);
  ASSERT_TRUE(WIFEXITED(st));
  EXPECT_EQ(WEXITSTATUS(st), 130) << Slurp(dir / "part.log");
  const size_t done = CountSummaries(part);
  ASSERT_GE(done, 1u);
  ASSERT_LT(done, 4u) << "the sweep finished before it could be interrupted";
  auto m = nlohmann::json::parse(Slurp(part / "manifest.json"));
  EXPECT_EQ(m["counts"]["failed"], 0);  // an interrupted cell stays pending
  EXPECT_EQ(m["counts"]["pending"], 4 - static_cast<int>(done));

  // The finished cells keep their files; the rest run on resume.
  std::map<std::string, std::string> kept;
  for (const auto& e : fs::directory_iterator(part / "cells"))
    if (fs::is_regular_file(e.path() / "summary.json")) kept[e.path().string()] = Slurp(e.path() / "summary.json");
  ASSERT_EQ(Shell(kExe + " sweep " + scenario + " --out " + part.string() + " --resume -j 2", dir / "resume.log"), 0)
      << Slurp(dir / "resume.log");
  EXPECT_NE(Slurp(dir / "resume.log").find(std::to_string(4 - done) + " to run, " + std::to_string(done) + " finished"),
            std::string::npos)
      << Slurp(dir / "resume.log");
  for (const auto& [p, text] : kept) EXPECT_EQ(Slurp(fs::path(p) / "summary.json"), text) << p;

  EXPECT_EQ(ResultsWithoutWallClock(part / "results.csv", WallClockColumns()),
            ResultsWithoutWallClock(ref / "results.csv", WallClockColumns()));
  EXPECT_EQ(ReadCsv(ref / "results.csv").rows.size(), 4u);

  // The table command writes both files into the sweep directory.
  ASSERT_EQ(Shell(kExe + " table " + ref.string(), dir / "table.log"), 0) << Slurp(dir / "table.log");
  EXPECT_TRUE(fs::is_regular_file(ref / "table.md"));
  EXPECT_EQ(ReadCsv(ref / "table.csv").rows.size(), 2u * 2u);  // 2 checkpoints × 2 noise levels
  ASSERT_EQ(Shell(kExe + " table " + ref.string() + " --format csv --out " + (dir / "t.csv").string(), dir / "t.log"), 0);
  EXPECT_EQ(Slurp(dir / "t.csv"), Slurp(ref / "table.csv"));
}

TEST(SweepCli, RunCellRefusesABadIndexAndAChangedScenario) {
  const auto dir = FreshDir("runcell");
  const std::string scenario = WriteText(dir / "s.yaml", ShortScenario("sweep: {seed: [1, 2]}"));
  ASSERT_EQ(Shell(kExe + " sweep " + scenario + " --plan --out " + (dir / "out").string(), dir / "plan.log"), 0)
      << Slurp(dir / "plan.log");
  EXPECT_NE(Slurp(dir / "plan.log").find("sbatch --array=0-1 scripts/slurm/sweep.sbatch"), std::string::npos)
      << Slurp(dir / "plan.log");
  const std::string plan = (dir / "out" / "plan.json").string();
  EXPECT_EQ(Shell(kExe + " run-cell " + plan + " 2", dir / "range.log"), 2);
  EXPECT_NE(Slurp(dir / "range.log").find("cell index 2 out of range: the plan has 2 cells (0..1)"),
            std::string::npos)
      << Slurp(dir / "range.log");
  WriteText(scenario, ShortScenario("sweep: {seed: [1, 3]}"));
  EXPECT_EQ(Shell(kExe + " run-cell " + plan + " 0", dir / "changed.log"), 2);
  EXPECT_NE(Slurp(dir / "changed.log").find("changed since this plan was made"), std::string::npos)
      << Slurp(dir / "changed.log");
  // Resuming a directory planned from another scenario version is refused too.
  EXPECT_EQ(Shell(kExe + " sweep " + scenario + " --out " + (dir / "out").string() + " --resume", dir / "other.log"), 2);
  EXPECT_NE(Slurp(dir / "other.log").find("cannot be resumed"), std::string::npos) << Slurp(dir / "other.log");
  // An unknown sweep key fails before anything runs, naming the file and the key.
  const std::string bad = WriteText(dir / "bad.yaml", ShortScenario("sweep: {map.resolutoin_m: [0.3]}"));
  EXPECT_EQ(Shell(kExe + " sweep " + bad + " --out " + (dir / "bad").string(), dir / "bad.log"), 2);
  EXPECT_NE(Slurp(dir / "bad.log").find(bad + ": key 'sweep.map.resolutoin_m': unknown scenario key"),
            std::string::npos)
      << Slurp(dir / "bad.log");
}

}  // namespace
}  // namespace cb::sim
