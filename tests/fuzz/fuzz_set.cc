// libFuzzer target: `--set` values (core/options.h ApplyOverride) applied to a scenario, one
// assignment per input line, then the scenario read and validated as `cavebench run` reads it.
// The scratch directory holds a world file with bounds (its mesh is never loaded).
// Contract: bad input throws cb::InputError (nothing else escapes, no crash or hang on aliases,
// empty values, non-finite numbers, absurd sizes). Oracle for accepted input: the resolved
// configuration reads back to itself, as in fuzz_scenario.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "fuzz_util.h"
#include "sim/scenario.h"

namespace {
const char* kBase =
    "world: w.yaml\nseed: 1\nmission: {duration_s: 30, checkpoints_s: [10, 20, 30]}\n"
    "sensor: {model: vlp16, max_range_m: 30}\nmap: {resolution_m: 0.5}\n"
    "planner: {name: waypoints, waypoints: [[6.3, 12.0, 6.5]]}\n";
}

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  std::ofstream(cb::fuzz::ScratchDir() / "w.yaml")
      << "name: w\nmeshes:\n  - {file: never_loaded.ply}\nstart: {x: 5, y: 10, z: 4}\n"
         "bounds: {min: [0, 0, 0], max: [40, 30, 12]}\n";
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::vector<std::string> sets;
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  for (std::string line; std::getline(in, line);) sets.push_back(line);
  const auto dir = cb::fuzz::ScratchDir();
  cb::sim::LoadedScenario s;
  try {
    s = cb::sim::LoadScenarioFromNode(YAML::Load(kBase), "base.yaml", dir, sets);
  } catch (const cb::InputError&) {
    return 0;
  }
  const YAML::Node resolved = cb::sim::ResolvedConfig(s.scenario);
  try {
    const cb::sim::LoadedScenario again = cb::sim::LoadScenarioFromNode(YAML::Clone(resolved), "resolved", dir);
    if (YAML::Dump(cb::sim::ResolvedConfig(again.scenario)) != YAML::Dump(resolved)) {
      std::fprintf(stderr, "resolved configuration does not read back to itself\n");
      std::abort();
    }
  } catch (const cb::InputError& e) {
    std::fprintf(stderr, "accepted --set values give a configuration that is refused: %s\n", e.what());
    std::abort();
  }
  return 0;
}
