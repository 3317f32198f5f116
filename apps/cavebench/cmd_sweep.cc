// `cavebench sweep`, `cavebench run-cell`, `cavebench collect`, `cavebench table`.
//
// A local sweep runs each cell in its own process (this binary's `run-cell`, spawned from
// /proc/self/exe), up to -j at a time, so a crashing cell cannot take the sweep down and cells use
// separate cores. The same `run-cell` is what a Slurm array task calls (scripts/slurm/sweep.sbatch).
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <deque>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "apps/cavebench/commands.h"
#include "apps/cavebench/snapshot_hook.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/output_dir.h"
#include "batch/sweep.h"
#include "batch/table.h"

extern char** environ;

namespace cb::cli {

namespace {

namespace fs = std::filesystem;

std::atomic<bool> g_sweep_stop{false};

extern "C" void HandleSweepSignal(int) { g_sweep_stop.store(true); }

/// SIGINT/SIGTERM/SIGHUP set the stop flag; no SA_RESTART, so a blocking waitpid returns EINTR.
void InstallStopHandlers() {
  struct sigaction sa;
  std::memset(&sa, 0, sizeof sa);
  sa.sa_handler = HandleSweepSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGHUP, &sa, nullptr);  // a closed terminal stops the sweep as SIGTERM does
}

std::string FileTail(const fs::path& p, size_t max_chars) {
  std::ifstream in(p, std::ios::binary);
  if (!in) return "";
  std::ostringstream os;
  os << in.rdbuf();
  const std::string s = os.str();
  return s.size() <= max_chars ? s : s.substr(s.size() - max_chars);
}

std::string Clock(double s) {
  if (!(s >= 0)) return "--:--";
  const long t = static_cast<long>(s + 0.5);
  char buf[32];
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else
    std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
  return buf;
}

/// "0-3,5,7-9": Slurm's --array syntax for a list of indices.
std::string IndexRanges(const std::vector<size_t>& idx) {
  std::string out;
  for (size_t i = 0; i < idx.size();) {
    size_t j = i;
    while (j + 1 < idx.size() && idx[j + 1] == idx[j] + 1) ++j;
    out += (out.empty() ? "" : ",") + std::to_string(idx[i]) + (j > i ? "-" + std::to_string(idx[j]) : "");
    i = j + 1;
  }
  return out;
}

/// Progress: a redrawn bar with an ETA on a terminal, one plain line per finished cell otherwise.
class Progress {
 public:
  Progress(size_t total, bool quiet) : total_(total), quiet_(quiet), tty_(::isatty(2) == 1) {}

  void Finished(const batch::SweepCell& cell, bool ok, const std::string& what, double wall_s) {
    ++done_;
    if (!ok) ++failed_;
    if (running_ > 0) --running_;
    if (quiet_) return;
    if (tty_) {
      std::fprintf(stderr, "\r\033[K%s %s: %s\n", ok ? "done  " : "FAILED", cell.id.c_str(), what.c_str());
      Bar();
    } else {
      std::fprintf(stderr, "sweep: [%zu/%zu] %s: %s%s (%.1f s)\n", done_, total_, cell.id.c_str(),
                   ok ? "" : "FAILED: ", what.c_str(), wall_s);
    }
  }
  void Running(size_t running) {
    running_ = running;
    if (!quiet_ && tty_) Bar();
  }
  void End() {
    if (!quiet_ && tty_) std::fprintf(stderr, "\n");
  }

 private:
  void Bar() {
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double eta = done_ ? elapsed / static_cast<double>(done_) * static_cast<double>(total_ - done_) : -1.0;
    constexpr int kWidth = 30;
    const int filled = total_ ? static_cast<int>(kWidth * done_ / total_) : kWidth;
    std::string bar(static_cast<size_t>(filled), '#');
    bar.resize(kWidth, '.');
    std::fprintf(stderr, "\r\033[K[%s] %zu/%zu cells, %zu running, %zu failed, elapsed %s, ETA %s", bar.c_str(), done_,
                 total_, running_, failed_, Clock(elapsed).c_str(), Clock(eta).c_str());
    std::fflush(stderr);
  }

  size_t total_, done_ = 0, failed_ = 0, running_ = 0;
  bool quiet_, tty_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

pid_t SpawnCell(const std::string& self, const fs::path& plan_file, const batch::SweepCell& cell, const fs::path& log) {
  fs::create_directories(log.parent_path());
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  std::vector<std::string> args = {
      self, "run-cell", plan_file.string(), std::to_string(cell.index), "--parent-pid", std::to_string(::getpid())};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, self.c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw std::runtime_error(std::string("posix_spawn ") + self + ": " + std::strerror(rc));
  return pid;
}

struct SweepArgs {
  std::string scenario;
  std::string out;
  int jobs = 1;
  bool resume = false;
  bool retry_failed = false;
  bool force = false;
  bool plan_only = false;
  bool quiet = false;
  std::vector<std::string> sets;
};

void RunSweep(const SweepArgs& a) {
  const batch::SweepPlan plan = batch::PlanSweep(a.scenario, a.sets);
  const fs::path dir = a.out.empty() ? fs::path("results/sweeps") / fs::path(a.scenario).stem() : fs::path(a.out);
  EnsureWritableDir(dir, "--out");
  const DirLock lock(dir, "cavebench sweep " + a.scenario);
  const fs::path plan_file = fs::absolute(dir / "plan.json");
  const bool resume = a.resume || a.retry_failed;
  if (!resume && !a.force) {
    // Running again from scratch would delete the results of this plan's cells already run.
    size_t done = 0;
    for (const auto& c : plan.cells) {
      const batch::CellState st = batch::ReadCellState(batch::CellDir(dir, c));
      done += st == batch::CellState::kFinished || st == batch::CellState::kFailed;
    }
    if (done > 0)
      throw InputError(dir.string(), "--out",
                       "holds " + std::to_string(done) + " of this sweep's " + std::to_string(plan.cells.size()) +
                           " cells already run (finished or failed); --resume keeps them and runs the rest, "
                           "--retry-failed reruns the failed ones too, --force runs every cell again");
  }
  if (fs::is_regular_file(plan_file) && resume) {
    const batch::SweepPlan old = batch::ReadPlan(plan_file);
    if (old.scenario_file != plan.scenario_file || old.scenario_hash != plan.scenario_hash || old.sets != plan.sets)
      throw InputError(plan_file.string(), "scenario_file",
                       "this directory holds a sweep of " + old.scenario_file + " (hash " + old.scenario_hash +
                           ") and cannot be resumed with " + plan.scenario_file + " (hash " + plan.scenario_hash + ")" +
                           (old.sets != plan.sets ? " and different --set overrides" : "") + "; use another --out");
  }
  WriteFileAtomic(plan_file, batch::PlanToJson(plan).dump(2) + "\n");

  // Which cells to run.
  std::vector<size_t> todo;
  size_t skipped_finished = 0, skipped_failed = 0;
  for (const auto& c : plan.cells) {
    const batch::CellState st = batch::ReadCellState(batch::CellDir(dir, c));
    if (resume && st == batch::CellState::kFinished) {
      ++skipped_finished;
      continue;
    }
    if (resume && st == batch::CellState::kFailed && !a.retry_failed) {
      ++skipped_failed;
      continue;
    }
    todo.push_back(c.index);
  }

  if (a.plan_only) {
    std::printf("%s: %zu cells (%zu to run)\n", plan_file.c_str(), plan.cells.size(), todo.size());
    if (!todo.empty())
      std::printf("submit with: sbatch --array=%s scripts/slurm/sweep.sbatch %s\n", IndexRanges(todo).c_str(),
                  plan_file.c_str());
    std::printf("then: cavebench collect %s\n", dir.c_str());
    return;
  }
  if (!a.quiet)
    std::fprintf(stderr, "sweep: %zu cells in %s: %zu to run, %zu finished, %zu failed skipped; -j %d\n",
                 plan.cells.size(), dir.c_str(), todo.size(), skipped_finished, skipped_failed, a.jobs);

  const std::string self = fs::read_symlink("/proc/self/exe").string();
  InstallStopHandlers();
  Progress progress(todo.size(), a.quiet);
  std::deque<size_t> queue(todo.begin(), todo.end());
  struct Running {
    size_t index;
    std::chrono::steady_clock::time_point start;
  };
  std::map<pid_t, Running> running;
  bool forwarded = false;
  const size_t jobs = static_cast<size_t>(std::max(1, a.jobs));
  while (!queue.empty() || !running.empty()) {
    while (!g_sweep_stop.load() && running.size() < jobs && !queue.empty()) {
      const batch::SweepCell& c = plan.cells[queue.front()];
      queue.pop_front();
      const fs::path cell_dir = batch::CellDir(dir, c);
      fs::create_directories(cell_dir);
      running[SpawnCell(self, plan_file, c, cell_dir / "cell.log")] = {c.index, std::chrono::steady_clock::now()};
      progress.Running(running.size());
    }
    if (running.empty()) break;
    if (g_sweep_stop.load() && !forwarded) {
      // Tell the running cells to stop (they save a partial, interrupted run and stay pending).
      for (const auto& [p, r] : running) ::kill(p, SIGTERM);
      forwarded = true;
    }
    int wstatus = 0;
    const pid_t pid = ::waitpid(-1, &wstatus, 0);
    if (pid < 0) {
      if (errno != EINTR) throw std::runtime_error(std::string("waitpid: ") + std::strerror(errno));
      continue;
    }
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const batch::SweepCell& c = plan.cells[it->second.index];
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - it->second.start).count();
    running.erase(it);
    const fs::path cell_dir = batch::CellDir(dir, c);
    nlohmann::json failure;
    const batch::CellState st = batch::ReadCellState(cell_dir, &failure);
    const std::string tail = FileTail(cell_dir / "cell.log", 2000);
    const int code = WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : 128 + WTERMSIG(wstatus);
    if (st == batch::CellState::kFinished) {
      std::string what = "finished";
      try {
        const auto s = nlohmann::json::parse(ReadFile(cell_dir / "summary.json"));
        what = s.value("status", "?") + std::string(": ") + s.value("status_reason", "");
      } catch (const std::exception&) {
      }
      progress.Finished(c, true, what, wall);
    } else {
      std::string reason;
      bool interrupted = false;
      if (failure.is_object()) {
        reason = failure.value("reason", "");
        interrupted = failure.value("interrupted", false);
      } else {
        reason = WIFEXITED(wstatus) ? "run-cell exited with code " + std::to_string(code) + " without a summary"
                                    : std::string("run-cell killed by signal ") + strsignal(WTERMSIG(wstatus));
        // A cell stopped by the sweep's own stop before it could install its handlers (or killed
        // with it by Ctrl-C) was interrupted, not failed: it stays pending for --resume.
        const bool stop_signal = WIFSIGNALED(wstatus) && (WTERMSIG(wstatus) == SIGTERM || WTERMSIG(wstatus) == SIGINT);
        interrupted = stop_signal && g_sweep_stop.load();
        if (interrupted) reason = "interrupted (" + reason + ")";
      }
      batch::WriteCellFailure(cell_dir, c, reason, code, interrupted, tail);
      progress.Finished(c, false, interrupted ? "interrupted (stays pending)" : reason, wall);
    }
    progress.Running(running.size());
  }
  progress.End();

  const batch::CollectCounts counts = batch::CollectSweep(dir);
  std::printf("%s: %zu cells: %zu finished, %zu failed, %zu pending (results.csv, manifest.json)\n", dir.c_str(),
              plan.cells.size(), counts.finished, counts.failed, counts.pending);
  if (g_sweep_stop.load()) {
    std::fprintf(stderr, "sweep: interrupted; continue with `cavebench sweep %s --out %s --resume`\n",
                 a.scenario.c_str(), dir.c_str());
    throw CLI::RuntimeError(130);
  }
  if (counts.failed > 0) throw CLI::RuntimeError(1);
}

}  // namespace

void RegisterSweepCommand(CLI::App& app) {
  auto a = std::make_shared<SweepArgs>();
  auto* sweep =
      app.add_subcommand("sweep", "Run the grid of cells named by a scenario's sweep block (one process per cell)");
  sweep->add_option("scenario", a->scenario, "scenario file (YAML) with a sweep: block")->required();
  sweep->add_option("--out", a->out, "sweep directory (default: results/sweeps/<scenario name>)");
  sweep->add_option("-j,--jobs", a->jobs, "cells run in parallel processes (default 1)")->check(CLI::Range(1, 4096));
  sweep->add_flag("--resume", a->resume, "skip finished cells (summary.json present) and failed ones");
  sweep->add_flag("--retry-failed", a->retry_failed, "like --resume, but rerun the failed cells too");
  sweep->add_flag("--force", a->force,
                  "run every cell again, deleting the results of cells already run (without it, and without "
                  "--resume, a folder holding run cells of this sweep is refused)");
  sweep->add_flag("--plan", a->plan_only,
                  "only write DIR/plan.json (for `cavebench run-cell`, e.g. a Slurm array) and print how to submit it");
  sweep->add_flag("--quiet", a->quiet, "no progress output");
  sweep
      ->add_option("--set", a->sets,
                   "override a scenario key for every cell (repeatable); a key the sweep block sets in its cells "
                   "is refused (change it in the sweep block)")
      ->type_name("KEY=VALUE");
  sweep->callback([a] { RunSweep(*a); });

  struct CellArgs {
    std::string plan;
    long long index = -1;
    bool quiet = false;
    long long parent_pid = 0;
  };
  auto c = std::make_shared<CellArgs>();
  auto* cell = app.add_subcommand("run-cell", "Run one cell of a sweep plan (a Slurm array task)");
  cell->add_option("plan", c->plan, "plan.json written by `cavebench sweep --plan`")->required();
  cell->add_option("index", c->index, "cell index (the Slurm array task id)")->required();
  cell->add_flag("--quiet", c->quiet, "no progress lines");
  // Set by `cavebench sweep` for the cells it spawns: a sweep killed outright (SIGKILL, no chance
  // to forward a stop) must not leave its cells running on, racing a later --resume.
  cell->add_option("--parent-pid", c->parent_pid, "stop (as on SIGTERM) when process PID, the spawning sweep, dies")
      ->group("");
  cell->callback([c] {
    const fs::path plan_file = fs::absolute(c->plan);
    const batch::SweepPlan plan = batch::ReadPlan(plan_file);
    const batch::SweepCell& sc = batch::PlanCell(plan, c->index, c->plan);
    batch::CheckPlanCurrent(plan, c->plan);
    // Two processes running the same cell (a Slurm task and a local sweep) would race on its files.
    const fs::path cell_dir = batch::CellDir(plan_file.parent_path(), sc);
    EnsureWritableDir(cell_dir, "cell folder");
    const DirLock lock(cell_dir, "cavebench run-cell " + plan_file.string() + " " + std::to_string(sc.index));
    InstallStopHandlers();
    if (c->parent_pid > 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (::getppid() != static_cast<pid_t>(c->parent_pid)) g_sweep_stop.store(true);  // died before prctl
    }
    const batch::CellRunResult r =
        batch::RunCell(plan, sc, c->plan, plan_file.parent_path(), c->quiet, &g_sweep_stop, MakeSnapshotHook());
    if (r.ok) {
      std::printf("cell %zu %s: %s (%.1f s wall)\n", sc.index, sc.id.c_str(), r.reason.c_str(), r.wall_time_s);
      return;
    }
    std::fprintf(stderr, "cavebench: cell %zu %s failed: %s\n", sc.index, sc.id.c_str(), r.reason.c_str());
    throw CLI::RuntimeError(r.interrupted ? 130 : 1);
  });

  auto dir = std::make_shared<std::string>();
  auto* collect = app.add_subcommand("collect", "Merge a sweep directory's cells into results.csv and manifest.json");
  collect->add_option("dir", *dir, "sweep directory (holds plan.json)")->required();
  collect->callback([dir] {
    const batch::CollectCounts n = batch::CollectSweep(*dir);
    std::printf("%s/results.csv: %zu finished, %zu failed, %zu pending\n", dir->c_str(), n.finished, n.failed,
                n.pending);
  });

  struct TableArgs {
    std::string dir, format, out;
  };
  auto t = std::make_shared<TableArgs>();
  auto* table = app.add_subcommand(
      "table", "The paper's table: volume and distance at the checkpoints per planner, mean ± std over seeds");
  table->add_option("dir", t->dir, "sweep directory, or any directory of run directories")->required();
  table->add_option("--format", t->format, "md or csv (default md; printed, or written to --out)")
      ->check(CLI::IsMember({"md", "csv"}));
  table->add_option("--out", t->out,
                    "write only this format to FILE (default: DIR/table.md, DIR/table.csv, DIR/table_runs.csv and "
                    "DIR/table_ratios.csv)");
  table->callback([t] {
    const batch::PaperTable pt = batch::BuildPaperTable(t->dir);
    std::string format = t->format;
    if (format.empty()) format = fs::path(t->out).extension() == ".csv" ? "csv" : "md";
    const std::string text = format == "csv" ? batch::FormatTableCsv(pt) : batch::FormatTableMarkdown(pt);
    if (!t->out.empty()) {
      WriteFileAtomic(t->out, text);
      std::printf("wrote %s\n", t->out.c_str());
      return;
    }
    WriteFileAtomic(fs::path(t->dir) / "table.md", batch::FormatTableMarkdown(pt));
    WriteFileAtomic(fs::path(t->dir) / "table.csv", batch::FormatTableCsv(pt));
    WriteFileAtomic(fs::path(t->dir) / "table_runs.csv", batch::FormatRunsCsv(pt));
    WriteFileAtomic(fs::path(t->dir) / "table_ratios.csv", batch::FormatRatiosCsv(pt));
    std::cout << text;
  });
}

}  // namespace cb::cli
