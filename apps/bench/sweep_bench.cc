// Sweep planning micro-benchmarks: the configuration hash of one resolved scenario (the cell id's
// suffix), through the canonical JSON written straight from the options and through the YAML tree
// it replaces (ResolvedConfig, then YAML to JSON); and PlanSweep on a sweep of N extra cells (a
// different seed each), per cell.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "sim/results.h"
#include "sim/scenario.h"
#include "batch/sweep.h"

namespace {

using namespace cb;
using namespace cb::sim;
using namespace cb::batch;

Scenario RefScenario() {
  return LoadScenario(std::string(CAVEBENCH_SOURCE_DIR) + "/scenarios/smoke_ref.yaml").scenario;
}

void BM_ConfigHash(benchmark::State& state) {
  const Scenario s = RefScenario();
  for (auto _ : state) benchmark::DoNotOptimize(ConfigHash(s));
}
BENCHMARK(BM_ConfigHash)->Unit(benchmark::kMicrosecond);

void BM_ConfigHashThroughYaml(benchmark::State& state) {
  const Scenario s = RefScenario();
  for (auto _ : state) benchmark::DoNotOptimize(ContentHash(YamlToJson(ResolvedConfig(s)).dump()));
}
BENCHMARK(BM_ConfigHashThroughYaml)->Unit(benchmark::kMicrosecond);

void BM_PlanSweepPerCell(benchmark::State& state) {
  const auto dir = std::filesystem::temp_directory_path() / "cavebench_bench_sweep";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "s.yaml").string();
  {
    std::ofstream f(path);
    f << "world: " << CAVEBENCH_SOURCE_DIR << "/worlds/small_cave.yaml\nplanner: {name: ref-code}\nsweep:\n  cells:\n";
    for (int64_t i = 0; i < state.range(0); ++i) f << "    - {seed: " << i + 1 << "}\n";
  }
  for (auto _ : state) benchmark::DoNotOptimize(PlanSweep(path).cells.size());
  state.counters["cells/s"] =
      benchmark::Counter(static_cast<double>(state.range(0)), benchmark::Counter::kIsIterationInvariantRate);
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_PlanSweepPerCell)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
