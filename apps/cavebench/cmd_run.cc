// `cavebench run`, `cavebench options`, `cavebench dump-config`.
#include <csignal>
#include <cstdio>
#include <iostream>
#include <optional>

#include "apps/cavebench/commands.h"
#include "core/log.h"
#include "core/output_dir.h"
#include "core/options.h"
#include "apps/cavebench/snapshot_hook.h"
#include "sim/mission.h"
#include "sim/results.h"
#include "sim/scenario.h"

namespace cb::cli {

namespace {

std::atomic<bool> g_stop{false};

extern "C" void HandleStopSignal(int) { g_stop.store(true); }

std::string DefaultOutDir(const std::string& scenario) {
  return "results/runs/" + std::filesystem::path(scenario).stem().string();
}

}  // namespace

void RegisterRunCommand(CLI::App& app) {
  struct Args {
    std::string scenario;
    std::vector<std::string> sets;
    std::string out;
    bool profile = false;
    bool quiet = false;
    bool verbose = false;
  };
  auto args = std::make_shared<Args>();
  auto* run = app.add_subcommand("run", "Run one mission of a scenario and write its run directory");
  run->add_option("scenario", args->scenario, "scenario file (YAML)")->required();
  run->add_option("--set", args->sets,
                  "override a scenario key, e.g. --set map.resolution_m=0.3 (repeatable; "
                  "`cavebench options` lists every key)")
      ->type_name("KEY=VALUE");
  run->add_option("--out", args->out, "run directory (default: results/runs/<scenario name>)");
  run->add_flag("--profile", args->profile, "print the time per stage and the real-time factor");
  run->add_flag("--quiet", args->quiet, "no progress lines");
  run->add_flag("--verbose", args->verbose, "debug lines: every planning decision and path failure");
  run->callback([args] {
    const sim::LoadedScenario loaded = sim::LoadScenario(args->scenario, args->sets);
    sim::RunOptions ro;
    ro.out_dir = args->out.empty() ? DefaultOutDir(args->scenario) : args->out;
    // The output folder is made, probed and locked before the mission flies, not found
    // unwritable after it.
    std::error_code exists_ec;
    const bool existed = std::filesystem::exists(ro.out_dir, exists_ec);
    EnsureWritableDir(ro.out_dir, "--out");
    std::optional<DirLock> lock;
    lock.emplace(ro.out_dir, "cavebench run " + args->scenario);
    ro.profile = args->profile;
    ro.quiet = args->quiet;
    if (args->verbose) GlobalLogLevel() = LogLevel::kDebug;
    ro.stop_flag = &g_stop;
    if (!loaded.scenario.outputs.snapshots_s.empty()) ro.snapshot = MakeSnapshotHook();
    std::signal(SIGINT, HandleStopSignal);
    std::signal(SIGTERM, HandleStopSignal);
    std::signal(SIGHUP, HandleStopSignal);  // a closed terminal stops the run as SIGTERM does
    sim::RunSummary s;
    try {
      s = sim::RunMission(loaded, ro);
    } catch (const InputError&) {
      // Bad input found while setting up (a mesh file): leave no empty folder of our own behind.
      lock.reset();
      std::error_code ec;
      if (!existed && std::filesystem::is_empty(ro.out_dir, ec)) std::filesystem::remove(ro.out_dir, ec);
      throw;
    }
    sim::FinishRunDir(ro.out_dir, loaded.scenario.outputs);
    std::printf(
        "%s: %s (%s) after %.1f s: explored %.1f m3, distance %.1f m, coverage %.3f, "
        "collisions %d, real-time factor %.1f\n",
        ro.out_dir.c_str(), sim::ToString(s.status), s.status_reason.c_str(), s.sim_time_s, s.explored_volume_m3,
        s.distance_m, s.coverage, s.collisions, s.wall_time_s > 0 ? s.sim_time_s / s.wall_time_s : 0.0);
    if (s.status == sim::EndStatus::kInterrupted) throw CLI::RuntimeError(130);
  });

  auto* opts = app.add_subcommand("options", "List every scenario key with its default and constraint");
  opts->callback([] { std::cout << FormatOptionDocs(OptionLister::List(sim::Scenario{})); });

  struct DumpArgs {
    std::string scenario;
    std::vector<std::string> sets;
    bool diff = false;
  };
  auto dargs = std::make_shared<DumpArgs>();
  auto* dump = app.add_subcommand("dump-config", "Print a scenario's resolved configuration (YAML)");
  dump->add_option("scenario", dargs->scenario, "scenario file (YAML)")->required();
  dump->add_option("--set", dargs->sets, "override a key (repeatable)")->type_name("KEY=VALUE");
  dump->add_flag("--diff", dargs->diff, "print only what differs from the defaults");
  dump->callback([dargs] {
    const sim::LoadedScenario loaded = sim::LoadScenario(dargs->scenario, dargs->sets);
    std::cout << ToYamlString(sim::ResolvedConfig(loaded.scenario, dargs->diff)) << "\n";
  });
}

}  // namespace cb::cli
