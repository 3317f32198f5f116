// Test rig for the mission loop's stages (stages_test.cc, navigator_test.cc): a serial map stage
// that feeds a D*+ grid, on a map built by hand from single rays, and the helpers around it.
#pragma once

#include <memory>
#include <vector>

#include "core/point_scan.h"
#include "exploration/planner_registry.h"
#include "exploration/waypoint_planner.h"
#include "mapping/occupancy_map.h"
#include "planning/dstar_plus.h"
#include "sim/map_stage.h"
#include "sim/navigator.h"
#include "world/ground_truth.h"

namespace cb::sim::testing {

inline vehicle::State At(const Vec3& p) {
  vehicle::State s;
  s.p = p;
  return s;
}

/// The exploration planner a map stage needs: a waypoint planner (never called by these rigs).
inline std::unique_ptr<exploration::ExplorationPlanner> AWaypointPlanner() {
  exploration::PlannerOptions po;
  po.name = "waypoints";
  po.mutable_block<exploration::Waypoints>("waypoints") = {Vec3(4.0, 0.25, 0.25)};
  return exploration::MakePlanner(po);
}

/// One ray of a hand-built scan: from `origin` by `offset`, ending on a surface (kReturn) or not
/// (kMiss: misses clear free space up to the insertion range).
struct Ray {
  Vec3 origin, offset;
  uint8_t hit = PointScan::kMiss;
};

/// A serial map stage (no pipeline, no parallel stages) over 0.5 m voxels with a 5 m insertion
/// range, feeding `dsp`, and a navigator on it; the ground truth is empty (nothing to tally).
struct MapRig {
  static constexpr double kRes = 0.5;
  Profiler profiler;
  world::GroundTruth truth;
  std::unique_ptr<exploration::ExplorationPlanner> planner = AWaypointPlanner();
  planning::DStarPlus dsp;
  MapStage map;
  uint64_t scans = 0;

  static mapping::MapOptions Options() {
    mapping::MapOptions o;
    o.resolution_m = kRes;
    o.insert_range_m = 5.0;
    return o;
  }
  explicit MapRig(const planning::DStarPlusOptions& path_planner = {})
      : dsp(path_planner),
        map(MapStage::Options{.pipeline = false, .parallel_stages = false, .resolution_m = kRes}, Options(),
            Aabb{Vec3(-10, -10, -10), Vec3(20, 10, 10)}, truth, planner.get(), &dsp, &profiler) {}

  /// Integrates the rays as scans, one scan per ray, in order (the map stage also updates D*+).
  void Cast(const std::vector<Ray>& rays) {
    for (const Ray& r : rays) {
      PointScan& scan = map.ScanBuffer(scans++);
      scan = PointScan{};
      scan.T_world_sensor = Iso3::Identity();
      scan.T_world_sensor.translation() = r.origin;
      scan.max_range_m = 30.0f;
      scan.points_sensor.push_back(r.offset.cast<float>());
      scan.points_world.push_back((r.origin + r.offset).cast<float>());
      scan.hit.push_back(r.hit);
      map.Submit(scan, At(r.origin), 0.0);
    }
  }
};

}  // namespace cb::sim::testing
