// libFuzzer target: the scenario reader (sim/scenario.h): YAML -> Scenario, every block validated.
// The scenario is written to scratch/scenarios/s.yaml with empty files at
// scratch/worlds/{small,paper,multilevel}_cave.yaml, so the committed scenarios' world references
// resolve as they do in the source tree (only their bounds are read; the meshes are fuzz_world's).
// Contract: bad input throws cb::InputError (nothing else escapes). Oracle for accepted input: the
// resolved configuration, written back out (the Drake-style write-back, ResolvedConfig), reads
// back to the same configuration.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>

#include "core/error.h"
#include "fuzz_util.h"
#include "sim/scenario.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const auto& dir = cb::fuzz::ScratchDir();
  std::filesystem::create_directories(dir / "worlds");
  std::filesystem::create_directories(dir / "scenarios");
  // World files with bounds (and a mesh that is never loaded: the bounds come from the file) so
  // that the checks against the world's bounds (waypoints, the memory estimate) run too.
  for (const char* name : {"small_cave.yaml", "paper_cave.yaml", "multilevel_cave.yaml"})
    std::ofstream(dir / "worlds" / name)
        << "name: w\nmeshes:\n  - {file: never_loaded.ply}\n"
           "start: {x: 5, y: 10, z: 4}\nbounds: {min: [0, 0, 0], max: [150, 100, 30]}\n";
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = (cb::fuzz::ScratchDir() / "scenarios" / "s.yaml").string();
  cb::fuzz::WriteInput(path, data, size);
  cb::sim::LoadedScenario s;
  try {
    s = cb::sim::LoadScenario(path);
  } catch (const cb::InputError&) {
    return 0;
  }
  const YAML::Node resolved = cb::sim::ResolvedConfig(s.scenario);
  try {
    const cb::sim::LoadedScenario again =
        cb::sim::LoadScenarioFromNode(YAML::Clone(resolved), "resolved", std::filesystem::path(path).parent_path());
    if (YAML::Dump(cb::sim::ResolvedConfig(again.scenario)) != YAML::Dump(resolved)) {
      std::fprintf(stderr, "resolved configuration does not read back to itself\n");
      std::abort();
    }
  } catch (const cb::InputError& e) {
    std::fprintf(stderr, "accepted scenario's resolved configuration is refused: %s\n", e.what());
    std::abort();
  }
  return 0;
}
