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
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "batch/sweep.h"
#include "sweep_test_util.h"

extern char** environ;

namespace cb::batch {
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
  const std::string scenario =
      WriteText(dir / "s.yaml", ShortScenario("sweep: {world: [" + testing::SmallCave() + ", " +
                                              (dir / "missing.yaml").string() + "], seed: [1]}"));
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
  ASSERT_EQ(Shell(kExe + " table " + ref.string() + " --format csv --out " + (dir / "t.csv").string(), dir / "t.log"),
            0);
  EXPECT_EQ(Slurp(dir / "t.csv"), Slurp(ref / "table.csv"));
}

// Every regular file under dir (relative path -> bytes).
std::map<std::string, std::string> FilesUnder(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out[fs::relative(e.path(), dir).string()] = Slurp(e.path());
  return out;
}

// summary.json without what measures the wall clock (and so differs between two equal runs): the
// run's wall time, real-time factor and stage times, and every millisecond statistic (keys with an
// `_ms` unit, such as controller.solve_ms_max).
void DropWallClock(nlohmann::json& j) {
  if (!j.is_object()) return;
  for (const char* k : {"wall_time_s", "real_time_factor", "stage_times", "peak_rss_mb"}) j.erase(k);
  for (auto it = j.begin(); it != j.end();) {
    const std::string& k = it.key();
    const bool ms = k.size() >= 3 && (k.compare(k.size() - 3, 3, "_ms") == 0 || k.find("_ms_") != std::string::npos);
    if (ms) {
      it = j.erase(it);
    } else {
      DropWallClock(*it);
      ++it;
    }
  }
}

nlohmann::json SummaryWithoutWallClock(const fs::path& p) {
  nlohmann::json j = nlohmann::json::parse(Slurp(p));
  DropWallClock(j);
  return j;
}

TEST(SweepCli, SigkillMidwayThenResumeLosesNoFinishedCellAndEqualsAnUninterruptedSweep) {
  // A crash, not a stop: the sweep and its running cells are killed with SIGKILL at once (as by
  // the OOM killer, a node failure or `kill -9` of the job), so no handler runs. The cells write
  // timeseries.csv without the wall-clock columns, so each cell's files can be compared byte for byte.
  const auto dir = FreshDir("sigkill");
  const std::string scenario =
      WriteText(dir / "s.yaml", ShortScenario("outputs: {wall_clock_columns: false}\n"
                                              "sweep: {seed: [1, 2, 3], sensor.noise_std_m: [0.0, 0.02]}"));
  const fs::path ref = dir / "ref", part = dir / "part";
  ASSERT_EQ(Shell(kExe + " sweep " + scenario + " --out " + ref.string() + " -j 2 --quiet", dir / "ref.log"), 0)
      << Slurp(dir / "ref.log");
  ASSERT_EQ(ReadCsv(ref / "results.csv").rows.size(), 6u);

  // The sweep in a process group of its own; its cells inherit it.
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attr, 0);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  const fs::path log = dir / "part.log";
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  std::vector<std::string> args = {kExe, "sweep", scenario, "--out", part.string(), "-j", "2"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  ASSERT_EQ(posix_spawn(&pid, kExe.c_str(), &fa, &attr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&attr);
  const auto t0 = std::chrono::steady_clock::now();
  while (CountSummaries(part) == 0 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(300))
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_EQ(::kill(-pid, SIGKILL), 0);
  int st = 0;
  ASSERT_EQ(::waitpid(pid, &st, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(st) && WTERMSIG(st) == SIGKILL) << Slurp(log);
  // The orphaned cells were killed with the group; give the kernel a moment to tear them down.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));

  const size_t done = CountSummaries(part);
  ASSERT_GE(done, 1u);
  ASSERT_LT(done, 6u) << "the sweep finished before it could be killed";
  size_t started = 0;  // cells caught mid-run: started.json but no summary
  for (const auto& e : fs::directory_iterator(part / "cells"))
    started += fs::is_regular_file(e.path() / "started.json") && !fs::is_regular_file(e.path() / "summary.json");
  ::testing::Test::RecordProperty("finished_when_killed", static_cast<int>(done));
  ::testing::Test::RecordProperty("running_when_killed", static_cast<int>(started));
  std::map<std::string, std::map<std::string, std::string>> kept;  // finished cell -> its files
  for (const auto& e : fs::directory_iterator(part / "cells"))
    if (fs::is_regular_file(e.path() / "summary.json")) kept[e.path().filename().string()] = FilesUnder(e.path());

  ASSERT_EQ(Shell(kExe + " sweep " + scenario + " --out " + part.string() + " --resume -j 2", dir / "resume.log"), 0)
      << Slurp(dir / "resume.log");
  EXPECT_NE(Slurp(dir / "resume.log").find(std::to_string(6 - done) + " to run, " + std::to_string(done) + " finished"),
            std::string::npos)
      << Slurp(dir / "resume.log");
  // No finished cell was lost or rewritten (cell.log included: the cell was not run again).
  for (const auto& [id, files] : kept) EXPECT_EQ(FilesUnder(part / "cells" / id), files) << id;
  // The collected results equal the uninterrupted sweep's, and so does every cell's output.
  EXPECT_EQ(ResultsWithoutWallClock(part / "results.csv", WallClockColumns()),
            ResultsWithoutWallClock(ref / "results.csv", WallClockColumns()));
  const auto rows = ReadCsv(ref / "results.csv").rows;
  for (const auto& row : rows) {
    const fs::path a = ref / "cells" / row.at("id"), b = part / "cells" / row.at("id");
    ASSERT_TRUE(fs::is_regular_file(b / "summary.json")) << row.at("id");
    EXPECT_EQ(Slurp(a / "timeseries.csv"), Slurp(b / "timeseries.csv")) << row.at("id");
    EXPECT_EQ(Slurp(a / "trajectory.csv"), Slurp(b / "trajectory.csv")) << row.at("id");
    EXPECT_EQ(SummaryWithoutWallClock(a / "summary.json"), SummaryWithoutWallClock(b / "summary.json")) << row.at("id");
    EXPECT_FALSE(fs::exists(b / "failed.json")) << row.at("id");
  }
  // Nothing half-written is left: no temporaries anywhere in the sweep directory.
  for (const auto& e : fs::recursive_directory_iterator(part))
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
  auto m = nlohmann::json::parse(Slurp(part / "manifest.json"));
  EXPECT_EQ(m["counts"]["finished"], 6) << m["counts"].dump();
}

// True while process pid exists and is not a zombie.
bool Running(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(in, line)) return false;
  const size_t paren = line.rfind(')');
  return paren != std::string::npos && paren + 2 < line.size() && line[paren + 2] != 'Z';
}

TEST(SweepCli, CellsStopWhenTheSweepIsKilledAndStayPending) {
  // Only the sweep process gets SIGKILL (it cannot forward a stop). Its running cell must not fly
  // on as an orphan (it would race a later --resume of the same cell): it stops as on SIGTERM,
  // saves its partial run and stays pending.
  const auto dir = FreshDir("orphan");
  std::string wps = "[";
  for (int i = 0; i < 100; ++i) wps += std::string(i ? ", " : "") + "[9.5, 8.5, 5.7], [7.07, 16.0, 5.7]";
  wps += "]";
  std::string text = ShortScenario("sweep: {seed: [1]}", 3000.0);
  const std::string route = "waypoints: [[8.6, 11.3, 5.7], [9.5, 8.5, 5.7]]";
  ASSERT_NE(text.find(route), std::string::npos);
  text.replace(text.find(route), route.size(), "waypoints: " + wps);
  const std::string scenario = WriteText(dir / "s.yaml", text);
  const fs::path out = dir / "out";
  const pid_t pid = Spawn({kExe, "sweep", scenario, "--out", out.string(), "-j", "1"}, dir / "sweep.log");
  const fs::path cells = out / "cells";
  pid_t cell_pid = 0;
  fs::path cell_dir;
  const auto t0 = std::chrono::steady_clock::now();
  while (cell_pid == 0 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (!fs::is_directory(cells)) continue;
    for (const auto& e : fs::directory_iterator(cells)) {
      try {
        cell_pid = nlohmann::json::parse(Slurp(e.path() / "started.json")).at("pid").get<pid_t>();
        cell_dir = e.path();
      } catch (const std::exception&) {  // not written yet
      }
    }
  }
  ASSERT_NE(cell_pid, 0) << Slurp(dir / "sweep.log");
  std::this_thread::sleep_for(std::chrono::seconds(1));  // under way
  ASSERT_TRUE(Running(cell_pid));
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  int st = 0;
  ASSERT_EQ(::waitpid(pid, &st, 0), pid);
  // Without the parent-death signal the cell would run its 3000 s mission on (minutes).
  const auto t1 = std::chrono::steady_clock::now();
  while (Running(cell_pid) && std::chrono::steady_clock::now() - t1 < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_FALSE(Running(cell_pid)) << "the cell kept running after its sweep was killed";
  nlohmann::json failure;
  EXPECT_EQ(ReadCellState(cell_dir, &failure), CellState::kPending) << failure.dump();
  EXPECT_TRUE(failure.value("interrupted", false)) << failure.dump();
  EXPECT_TRUE(fs::is_regular_file(cell_dir / "summary.interrupted.json"));
  EXPECT_FALSE(fs::exists(cell_dir / "summary.json"));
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
  EXPECT_NE(Slurp(dir / "range.log").find("cell index 2 out of range: the plan has 2 cells (0..1)"), std::string::npos)
      << Slurp(dir / "range.log");
  WriteText(scenario, ShortScenario("sweep: {seed: [1, 3]}"));
  EXPECT_EQ(Shell(kExe + " run-cell " + plan + " 0", dir / "changed.log"), 2);
  EXPECT_NE(Slurp(dir / "changed.log").find("changed since this plan was made"), std::string::npos)
      << Slurp(dir / "changed.log");
  // Resuming a directory planned from another scenario version is refused too.
  EXPECT_EQ(Shell(kExe + " sweep " + scenario + " --out " + (dir / "out").string() + " --resume", dir / "other.log"),
            2);
  EXPECT_NE(Slurp(dir / "other.log").find("cannot be resumed"), std::string::npos) << Slurp(dir / "other.log");
  // An unknown sweep key fails before anything runs, naming the file and the key.
  const std::string bad = WriteText(dir / "bad.yaml", ShortScenario("sweep: {map.resolutoin_m: [0.3]}"));
  EXPECT_EQ(Shell(kExe + " sweep " + bad + " --out " + (dir / "bad").string(), dir / "bad.log"), 2);
  EXPECT_NE(Slurp(dir / "bad.log").find(bad + ": key 'sweep.map.resolutoin_m': unknown scenario key"),
            std::string::npos)
      << Slurp(dir / "bad.log");
}

}  // namespace
}  // namespace cb::batch
