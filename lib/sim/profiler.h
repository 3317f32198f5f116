// The mission's own measurements of the host: wall time per stage (summary.json stage_times and
// `run --profile`), the per-second stage times of timeseries.csv's *_ms columns, the main thread's
// waits for a map update running beside the flight, and the raycast-only bound on the real-time
// factor. None of it feeds back into the flight: the simulated clock alone decides what happens.
#pragma once

#include <nlohmann/json.hpp>

#include <vector>

#include "core/geometry.h"
#include "sensor/sensor.h"

namespace cb::sim {

/// Where the loop joined a map update that ran beside the flight (timing.map_pipeline): the next
/// scan (the update had the scan period beside the flight), a planning call, a path plan, and
/// everywhere else (a log row, a snapshot, a retrace, the end of the mission).
enum class JoinSite { kAtScan, kAtPlanning, kAtPathPlan, kElsewhere };

/// Per-stage wall-time totals (s).
struct StageTimes {
  // mapping includes filter (the range crop and the voxel grid inside OccupancyMap::Integrate).
  double setup = 0, ground_truth = 0, sensor = 0, filter = 0, mapping = 0, frontiers = 0, path_map = 0, planner = 0,
         path_planning = 0, control = 0, dynamics = 0, logging = 0, rendering = 0;
  // Stage time that ran beside other stages (timing.parallel_stages): the stages' sum less the
  // wall time of the groups they ran in.
  double overlap = 0;
  // timing.map_pipeline: the wall time the main thread spent joining the map update (waiting for
  // it, or helping with its parallel parts): the flight's share of the critical path the map holds.
  double map_wait = 0;
  // map_wait by JoinSite.
  double map_wait_at[4] = {0, 0, 0, 0};

  void AddMapWait(JoinSite site, double s) {
    map_wait += s;
    map_wait_at[static_cast<int>(site)] += s;
  }
  nlohmann::json ToJson() const;
};

/// The stage times of the current simulated second (timeseries.csv's sensor_ms, mapping_ms,
/// planner_ms and control_ms, in s here), reset at each row.
struct SecondTimes {
  double sensor = 0, mapping = 0, planner = 0, control = 0;
};

/// The loop's stage clocks: the totals and the current second's share; with `run --profile`, the
/// totals as they stood at each scan (so the cost per scan over any stretch of the mission is a
/// difference of two of them).
struct Profiler {
  StageTimes stages;
  SecondTimes second;
  std::vector<StageTimes> at_scan;
};

/// Peak resident set size of this process so far (MB), from getrusage.
double PeakRssMb();

/// One scan as cast: where the sensor was and when, to cast it again.
struct ScanPose {
  Iso3 T_world_sensor;
  double t_s;
};

/// What `run --profile` prints after a mission: the real-time factor, the raycast-only bound
/// (the same scans cast again with nothing else done, in this run, on this machine: the same
/// poses, times and scan indices, so the same rays and noise), peak memory (with the map's and the
/// D*+ grid's), every stage's wall time and share, with the map pipeline where the main thread
/// waited for the map, and each stage's wall time per scan over the first and the last tenth of
/// the scans (`at_scan`, the totals at each scan; a map update that runs beside the flight is
/// counted at its join, at most a scan late), so growth with the mission's length shows as their
/// ratio.
void PrintProfile(const StageTimes& st, double sim_time_s, double wall_s, double map_memory_mb,
                  double path_map_memory_mb, bool map_waits, sensor::Sensor& sensor, const std::vector<ScanPose>& scans,
                  const std::vector<StageTimes>& at_scan);

}  // namespace cb::sim
