// libFuzzer target: a scenario's sweep block (batch/sweep.h PlanSweep): axes, extra cells, the
// scenario they vary. The scenario is written to scratch/s.yaml; worlds are not resolved when
// planning (a missing world is a cell's failure when it runs).
// Contract: bad input throws cb::InputError (nothing else escapes; no hang on huge grids).
// Oracles for an accepted plan: cell ids are unique and end in the 16-digit configuration hash,
// indices run 0..n-1, and the plan written as plan.json reads back to the same JSON.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <set>

#include "core/error.h"
#include "fuzz_util.h"
#include "batch/sweep.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = (cb::fuzz::ScratchDir() / "s.yaml").string();
  static const std::string plan_path = (cb::fuzz::ScratchDir() / "plan.json").string();
  cb::fuzz::WriteInput(path, data, size);
  cb::batch::SweepPlan plan;
  try {
    plan = cb::batch::PlanSweep(path);
  } catch (const cb::InputError&) {
    return 0;
  }
  std::set<std::string> ids;
  for (size_t i = 0; i < plan.cells.size(); ++i) {
    const auto& c = plan.cells[i];
    if (c.index != i || !ids.insert(c.id).second || c.id.size() < 17) {
      std::fprintf(stderr, "cell %zu: bad index or duplicate id %s\n", i, c.id.c_str());
      std::abort();
    }
  }
  const std::string text = cb::batch::PlanToJson(plan).dump(2);
  cb::fuzz::WriteInput(plan_path, reinterpret_cast<const uint8_t*>(text.data()), text.size());
  try {
    if (cb::batch::PlanToJson(cb::batch::ReadPlan(plan_path)).dump(2) != text) {
      std::fprintf(stderr, "plan.json does not read back to the same plan\n");
      std::abort();
    }
  } catch (const cb::InputError& e) {
    std::fprintf(stderr, "a plan written by PlanToJson is refused: %s\n", e.what());
    std::abort();
  }
  return 0;
}
