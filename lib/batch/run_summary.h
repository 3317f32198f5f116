// What the batch commands (`table`, `collect`, a sweep's cell states) read from a run's
// summary.json, checked before it is used (sim/results.h and docs/metrics.md describe the file).
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>

namespace cb::batch {

/// Reads a run's summary.json and checks what the readers of summaries (`table`, `collect`, a
/// sweep's finished cells) take from it: valid JSON, an object with planner, status and a
/// checkpoints list of {t_s, explored_volume_m3, distance_m}, and every other key they read of its
/// type when present. InputError naming the file and the key otherwise: a truncated or empty ({})
/// summary is not a finished run.
nlohmann::json ReadRunSummary(const std::filesystem::path& path);

}  // namespace cb::batch
