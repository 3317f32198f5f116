// summary.json: what a finished mission reports about itself (docs/metrics.md lists every key).
// Assembled from the loop's stages once the mission has ended; written last, so that its presence
// marks a finished run.
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>

#include "sim/mission.h"
#include "sim/mission_loop.h"
#include "sim/mission_setup.h"

namespace cb::sim {

/// The library versions of the build (summary.json provenance.libraries).
nlohmann::json LibraryVersions();

/// The summary of a mission flown by `loop` on `components`, which ended at sim_time_s after
/// wall_s of wall time; `snapshots_rendered`: a renderer was installed. The world file is recorded
/// relative to the run directory `out_dir` where it can be (SummaryWorldFile).
RunSummary SummarizeMission(const LoadedScenario& loaded, const MissionComponents& components, MissionLoop& loop,
                            const StageTimes& stage_times, double sim_time_s, double wall_s, bool snapshots_rendered,
                            const std::filesystem::path& out_dir);

}  // namespace cb::sim
