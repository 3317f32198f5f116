#include "sim/summary.h"

#include <embree3/rtcore.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "sim/results.h"

namespace cb::sim {

nlohmann::json LibraryVersions() {
  nlohmann::json j;
  j["embree"] = RTC_VERSION_STRING;
  j["eigen"] = std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) + "." +
               std::to_string(EIGEN_MINOR_VERSION);
  j["octomap"] = CAVEBENCH_OCTOMAP_VERSION;
  j["pcl"] = CAVEBENCH_PCL_VERSION;
  j["nlopt"] = CAVEBENCH_NLOPT_VERSION;
  j["assimp"] = CAVEBENCH_ASSIMP_VERSION;
  return j;
}

namespace {

// The controller's figures: solve time median, 99th percentile and maximum, fallbacks.
nlohmann::json ControllerJson(const control::Controller& controller) {
  std::vector<double> times = controller.solve_times_ms();
  nlohmann::json c;
  c["name"] = controller.name();
  c["computes"] = controller.computes();
  c["fallbacks"] = controller.fallbacks();
  if (!times.empty()) {
    std::sort(times.begin(), times.end());
    auto pct = [&](double q) { return times[std::min(times.size() - 1, static_cast<size_t>(q * times.size()))]; };
    c["solve_ms_median"] = pct(0.5);
    c["solve_ms_p99"] = pct(0.99);
    c["solve_ms_max"] = times.back();
  }
  return c;
}

}  // namespace

RunSummary SummarizeMission(const LoadedScenario& loaded, const MissionComponents& c, MissionLoop& loop,
                            const StageTimes& st, double sim_time, double wall_s, bool snapshots_rendered,
                            const std::filesystem::path& out_dir) {
  const Scenario& sc = loaded.scenario;
  const MissionEnd& end = loop.end();
  const mapping::OccupancyMap& map = loop.map_stage().map();
  Plant& plant = loop.plant();
  const Recorder& recorder = loop.recorder();
  const NavigatorCounters& nav = loop.navigator().counters();
  const mapping::VolumeStats vol = map.TrackedVolumes();
  RunSummary out;
  out.status = end.status;
  out.status_reason = end.reason;
  out.sim_time_s = sim_time;
  out.wall_time_s = wall_s;
  out.explored_volume_m3 = vol.explored_volume_m3;
  out.distance_m = plant.distance_m();
  out.coverage = recorder.series().back().coverage;  // the map at the end, as the last row holds it
  out.collisions = plant.collisions();

  nlohmann::json& j = out.json;
  // The planner's own name: planner.name for the bundled planners, the plugin's name for a plugin.
  j["planner"] = c.planner->name();
  j["world"] = c.world.name;
  j["world_file"] = SummaryWorldFile(loaded.world_path, out_dir);
  j["scenario_file"] = loaded.file;
  j["seed"] = sc.seed;
  j["voxel_res_m"] = sc.map.resolution_m;
  j["duration_s"] = sim_time;
  j["mission_duration_s"] = sc.mission.duration_s;
  j["status"] = ToString(end.status);
  j["status_reason"] = end.reason;
  j["explored_volume_m3"] = vol.explored_volume_m3;
  j["free_volume_m3"] = vol.free_volume_m3;
  j["occupied_volume_m3"] = vol.occupied_volume_m3;
  j["surface_volume_m3"] = loop.map_stage().surface().volume_m3();
  j["ground_truth_free_volume_m3"] = c.truth.volume_m3;
  j["distance_m"] = plant.distance_m();
  j["coverage"] = out.coverage;
  j["coverage_known"] = recorder.series().back().coverage_known;
  j["collisions"] = plant.collisions();
  j["min_clearance_m"] = plant.min_clearance();
  // Each contact: what the loop recorded when it began, and how deep and long it went.
  nlohmann::json contacts = loop.contact_records();
  for (size_t i = 0; i < contacts.size() && i < plant.contacts().size(); ++i) {
    contacts[i]["min_clearance_m"] = plant.contacts()[i].min_clearance_m;
    contacts[i]["duration_s"] = plant.contacts()[i].duration_s;
  }
  j["contacts"] = contacts;
  j["completed"] = end.status == EndStatus::kCompleted;
  j["completion_time_s"] =
      std::isnan(end.completion_time_s) ? nlohmann::json(nullptr) : nlohmann::json(end.completion_time_s);
  j["homed"] = end.homed;
  j["real_time_factor"] = wall_s > 0 ? sim_time / wall_s : 0.0;
  j["wall_time_s"] = wall_s;
  j["peak_rss_mb"] = PeakRssMb();
  j["checkpoints"] = recorder.checkpoints();
  j["actuation_effort"] = plant.effort().actuation_effort();
  j["yaw_effort"] = plant.effort().yaw_effort;
  j["controller"] = ControllerJson(*c.controller);
  j["scans"] = loop.scans();
  j["unreachable_goals"] = nav.unreachable_goals;
  j["start_escapes"] = nav.escapes;
  j["goal_shifts"] = nav.goal_shifts;
  j["trail_retraces"] = nav.retraces;
  j["blind_stops"] = nav.blind_stops;
  j["blind_repeats"] = nav.blind_repeats;
  j["blind_stop_events"] = nav.blind_stop_events;
  j["progress_timeouts"] = nav.progress_timeouts;
  j["progress_timeout_events"] = nav.progress_timeout_events;
  j["surface_waivers"] = nav.surface_waivers;
  j["snapshots"] = recorder.snapshots();
  if (recorder.snapshots_asked() && !snapshots_rendered) j["snapshots_skipped"] = "no renderer installed";
  j["map_memory_mb"] = static_cast<double>(map.MemoryBytes()) / (1024.0 * 1024.0);
  j["path_map_memory_mb"] = static_cast<double>(c.path_planner->GridBytes()) / (1024.0 * 1024.0);
  j["stage_times"] = st.ToJson();
  j["config"] = YamlToJson(ResolvedConfig(sc));
  j["overrides"] = loaded.overrides;
  nlohmann::json prov = Provenance();
  prov["libraries"] = LibraryVersions();
  j["provenance"] = prov;
  return out;
}

}  // namespace cb::sim
