#include "sim/mission.h"

#include <filesystem>

#include "core/atomic_file.h"
#include "core/timer.h"
#include "sim/mission_loop.h"
#include "sim/mission_setup.h"
#include "sim/profiler.h"
#include "sim/results.h"
#include "sim/summary.h"

namespace cb::sim {

const char* ToString(EndStatus s) {
  switch (s) {
    case EndStatus::kCompleted:
      return "completed";
    case EndStatus::kTimeLimit:
      return "time_limit";
    case EndStatus::kStuck:
      return "stuck";
    case EndStatus::kCollision:
      return "collision";
    case EndStatus::kInterrupted:
      return "interrupted";
  }
  return "unknown";
}

exploration::SensorFov SensorFovOf(const sensor::RayPattern& pattern) {
  exploration::SensorFov fov;
  if (pattern.size() == 0) return fov;
  fov.min_elevation_rad = kPi;
  fov.max_elevation_rad = -kPi;
  fov.half_azimuth_rad = 0.0;
  for (const Vec3f& d : pattern.directions_sensor) {
    const double elevation = std::atan2(double(d.z()), std::hypot(double(d.x()), double(d.y())));
    fov.min_elevation_rad = std::min(fov.min_elevation_rad, elevation);
    fov.max_elevation_rad = std::max(fov.max_elevation_rad, elevation);
    fov.half_azimuth_rad = std::max(fov.half_azimuth_rad, std::abs(std::atan2(double(d.y()), double(d.x()))));
  }
  // A spinning LiDAR's columns stop half a step short of +-pi: treat it as all round.
  if (pattern.column_major && pattern.cols > 0 && fov.half_azimuth_rad >= kPi * (1.0 - 2.0 / pattern.cols))
    fov.half_azimuth_rad = kPi;
  return fov;
}

RunSummary RunMission(const LoadedScenario& loaded, const RunOptions& run_options) {
  const Scenario& sc = loaded.scenario;
  Stopwatch wall;
  Profiler profiler;
  // Set-up: everything that can fail on bad input fails here, before any file is written.
  MissionComponents components = BuildMission(loaded, &profiler.stages);
  MissionLoop loop(loaded, components, run_options, &profiler, wall);
  std::filesystem::create_directories(run_options.out_dir);

  const double sim_time = loop.Run();

  // Outputs: data files first, summary.json last (its presence marks a finished run).
  const Recorder& recorder = loop.recorder();
  const mapping::OccupancyMap& map = loop.map_stage().map();
  WriteFileAtomic(run_options.out_dir / "timeseries.csv",
                  FormatTimeseriesCsv(recorder.series(), sc.outputs.wall_clock_columns));
  WriteFileAtomic(run_options.out_dir / "trajectory.csv", FormatTrajectoryCsv(recorder.trajectory()));
  if (sc.outputs.save_map) map.Save((run_options.out_dir / ("map." + sc.outputs.map_format)).string());
  profiler.stages.rendering = recorder.snapshot_wall_s();
  const double wall_s = wall.ElapsedSeconds();
  RunSummary out = SummarizeMission(loaded, components, loop, profiler.stages, sim_time, wall_s,
                                    static_cast<bool>(run_options.snapshot), run_options.out_dir);
  WriteFileAtomic(run_options.out_dir / "summary.json", out.json.dump(2) + "\n");
  if (run_options.profile)
    PrintProfile(profiler.stages, sim_time, wall_s, static_cast<double>(map.MemoryBytes()) / (1024.0 * 1024.0),
                 static_cast<double>(components.path_planner->GridBytes()) / (1024.0 * 1024.0),
                 sc.timing.map_pipeline && sc.timing.parallel_stages, *components.sensor, loop.scan_poses(),
                 profiler.at_scan);
  return out;
}

}  // namespace cb::sim
