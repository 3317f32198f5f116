// libFuzzer target: a run's summary.json as `table` and `collect` read it (batch/run_summary.h
// ReadRunSummary). Contract: a bad summary throws cb::InputError naming the file (nothing else
// escapes). Oracle for an accepted summary: every read `table` and `collect` make of it (typed
// lookups with defaults, the checkpoints' fields) succeeds without a JSON type error.
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "core/error.h"
#include "fuzz_util.h"
#include "batch/run_summary.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = (cb::fuzz::ScratchDir() / "summary.json").string();
  cb::fuzz::WriteInput(path, data, size);
  nlohmann::json s;
  try {
    s = cb::batch::ReadRunSummary(path);
  } catch (const cb::InputError& e) {
    if (e.file() != path) {
      std::fprintf(stderr, "error does not name the file: %s\n", e.what());
      std::abort();
    }
    return 0;
  }
  try {
    (void)s.value("status", std::string());
    (void)s.value("status_reason", std::string());
    (void)s.value("planner", std::string("?"));
    (void)s.value("duration_s", 0.0);
    (void)s.value("explored_volume_m3", 0.0);
    (void)s.value("distance_m", 0.0);
    (void)s.value("collisions", 0);
    (void)s.value("homed", false);
    (void)s.value("wall_time_s", 0.0);
    for (const auto& cp : s.value("checkpoints", nlohmann::json::array())) {
      (void)cp.value("t_s", 0.0);
      (void)cp.value("explored_volume_m3", 0.0);
      (void)cp.value("distance_m", 0.0);
    }
  } catch (const nlohmann::json::exception& e) {
    std::fprintf(stderr, "an accepted summary fails a reader's lookup: %s\n", e.what());
    std::abort();
  }
  return 0;
}
