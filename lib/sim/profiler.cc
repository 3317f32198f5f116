#include "sim/profiler.h"

#include <sys/resource.h>

#include <cstdio>
#include <utility>

#include "core/point_scan.h"
#include "core/timer.h"

namespace cb::sim {

nlohmann::json StageTimes::ToJson() const {
  return {{"setup_s", setup},
          {"ground_truth_s", ground_truth},
          {"sensor_s", sensor},
          {"filter_s", filter},
          {"mapping_s", mapping},
          {"frontiers_s", frontiers},
          {"path_map_s", path_map},
          {"planner_s", planner},
          {"path_planning_s", path_planning},
          {"control_s", control},
          {"dynamics_s", dynamics},
          {"logging_s", logging},
          {"rendering_s", rendering},
          {"overlap_s", overlap},
          {"map_wait_s", map_wait},
          {"map_wait_scan_s", map_wait_at[static_cast<int>(JoinSite::kAtScan)]},
          {"map_wait_planning_s", map_wait_at[static_cast<int>(JoinSite::kAtPlanning)]},
          {"map_wait_path_planning_s", map_wait_at[static_cast<int>(JoinSite::kAtPathPlan)]},
          {"map_wait_other_s", map_wait_at[static_cast<int>(JoinSite::kElsewhere)]}};
}

double PeakRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

namespace {

// Each stage's wall time per scan (ms) over the first and the last tenth of the scans: the
// differences of the totals at the tenth's first scan and at the scan after its last (the end of
// the mission for the last tenth).
void PrintTenths(const StageTimes& end, const std::vector<StageTimes>& at_scan) {
  const size_t n = at_scan.size(), tenth = n / 10;
  if (tenth == 0) return;
  const StageTimes &a0 = at_scan[0], &a1 = at_scan[tenth], &b0 = at_scan[n - tenth];
  struct Row {
    const char* name;
    double StageTimes::*field;
  };
  const Row rows[] = {{"sensor", &StageTimes::sensor},
                      {"filter", &StageTimes::filter},
                      {"map update", &StageTimes::mapping},
                      {"frontiers", &StageTimes::frontiers},
                      {"path map", &StageTimes::path_map},
                      {"planning", &StageTimes::planner},
                      {"path planning", &StageTimes::path_planning},
                      {"control", &StageTimes::control}};
  std::printf("  per scan over the first and the last tenth of the scans (%zu each), ms:\n", tenth);
  std::printf("  %-14s %9s %9s %7s\n", "", "first", "last", "ratio");
  const double per = 1e3 / static_cast<double>(tenth);
  for (const Row& r : rows) {
    // The map update's row is the mapping stage less the filter, as in the table above.
    auto value = [&](const StageTimes& s) { return s.*r.field - (r.field == &StageTimes::mapping ? s.filter : 0.0); };
    const double first = (value(a1) - value(a0)) * per, last = (value(end) - value(b0)) * per;
    std::printf("  %-14s %9.3f %9.3f %7.2f\n", r.name, first, last, first > 0 ? last / first : 0.0);
  }
}

}  // namespace

void PrintProfile(const StageTimes& st, double sim_time, double wall_s, double map_memory_mb, double path_map_memory_mb,
                  bool map_waits, sensor::Sensor& sensor, const std::vector<ScanPose>& scans,
                  const std::vector<StageTimes>& at_scan) {
  PointScan again;
  Stopwatch cast_watch;
  for (size_t i = 0; i < scans.size(); ++i) sensor.ScanInto(scans[i].T_world_sensor, scans[i].t_s, i, &again);
  const double cast_s = cast_watch.ElapsedSeconds();
  const double rtf = wall_s > 0 ? sim_time / wall_s : 0.0;
  const double bound = cast_s > 0 ? sim_time / cast_s : 0.0;
  std::printf("profile: %.1f simulated s in %.2f wall s, real-time factor %.1f\n", sim_time, wall_s, rtf);
  std::printf(
      "  raycast-only bound: the same %zu scans cast again in %.2f s, real-time factor %.1f "
      "(this run reached %.0f %% of it)\n",
      scans.size(), cast_s, bound, bound > 0 ? 100.0 * rtf / bound : 0.0);
  std::printf("  peak memory (RSS): %.0f MB; map %.1f MB; path map grid %.1f MB\n", PeakRssMb(), map_memory_mb,
              path_map_memory_mb);
  const std::pair<const char*, double> rows[] = {{"setup", st.setup},
                                                 {"ground truth", st.ground_truth},
                                                 {"sensor", st.sensor},
                                                 {"filter", st.filter},
                                                 {"map update", st.mapping - st.filter},
                                                 {"frontiers", st.frontiers},
                                                 {"path map", st.path_map},
                                                 {"planning", st.planner},
                                                 {"path planning", st.path_planning},
                                                 {"control", st.control},
                                                 {"dynamics", st.dynamics},
                                                 {"logging", st.logging},
                                                 {"rendering", st.rendering}};
  double listed = 0.0;
  for (const auto& [name, secs] : rows) {
    listed += secs;
    std::printf("  %-14s %9.3f s  %5.1f %%\n", name, secs, wall_s > 0 ? 100.0 * secs / wall_s : 0.0);
  }
  // Stages that ran side by side (timing.parallel_stages) count in full above; the overlap is
  // what they saved, so listed - overlap + other = wall.
  std::printf("  %-14s %9.3f s  %5.1f %%\n", "overlap", -st.overlap, wall_s > 0 ? -100.0 * st.overlap / wall_s : 0.0);
  const double other = wall_s - listed + st.overlap;
  std::printf("  %-14s %9.3f s  %5.1f %%\n", "other", other, wall_s > 0 ? 100.0 * other / wall_s : 0.0);
  if (map_waits)
    std::printf(
        "  the main thread waited %.3f s (%.1f %%) for the map update beside the flight: %.3f s at the next scan, "
        "%.3f s at planning calls, %.3f s at path plans, %.3f s elsewhere\n",
        st.map_wait, wall_s > 0 ? 100.0 * st.map_wait / wall_s : 0.0,
        st.map_wait_at[static_cast<int>(JoinSite::kAtScan)], st.map_wait_at[static_cast<int>(JoinSite::kAtPlanning)],
        st.map_wait_at[static_cast<int>(JoinSite::kAtPathPlan)],
        st.map_wait_at[static_cast<int>(JoinSite::kElsewhere)]);
  PrintTenths(st, at_scan);
}

}  // namespace cb::sim
