// Measuring the LiDAR, shared by `cavebench bench-lidar` and the Google
// Benchmark binary: the plain alternative (one rtcIntersect1 call per ray, one thread), timed
// scans of each model at 1 and 2 threads, and a cave-like stand-in mesh for when no world file is
// at hand.
//
// This measures the wall clock and so is not deterministic; nothing in a run depends on it.
#pragma once

#include <string>
#include <vector>

#include "core/geometry.h"
#include "sensor/ray_pattern.h"
#include "sensor/sensor_options.h"
#include "world/embree_scene.h"
#include "world/mesh.h"

namespace cb::sensor {

/// The plain alternative: casts every ray of the pattern from T_world_sensor with one
/// rtcIntersect1 call each, serially, writing the range (max_range_m for a miss). Returns the
/// number of hits.
size_t CastOneRayAtATime(const world::EmbreeScene& scene, const RayPattern& pattern, const Iso3& T_world_sensor,
                         float max_range_m, std::vector<float>* range_m);

/// A meandering 120 m tunnel of radius about 3 m with rough walls, closed at both ends, finely
/// tessellated (201,768 triangles): a cave-like benchmark world. Its centre line at x is
/// SyntheticTunnelCentre(x).
world::TriangleMesh SyntheticTunnelMesh();
Vec3 SyntheticTunnelCentre(double x);

struct ScanBenchRow {
  std::string label;  // model and method, e.g. "vlp16 packet16"
  size_t rays = 0;
  int threads = 0;
  double median_ms = 0;  // per scan
  double min_ms = 0;
  double hit_fraction = 0;
  double mrays_per_s() const { return median_ms > 0 ? rays / (median_ms * 1e3) : 0; }
};

/// For each sensor: `scans` timed scans (after 3 untimed) with packets on 1 and 2 threads, and the
/// plain loop on 1 thread; the pose is T_world_start turned by k * 45 deg about z for scan k.
std::vector<ScanBenchRow> RunScanBenchmark(const world::EmbreeScene& scene, const Iso3& T_world_start,
                                           const std::vector<SensorOptions>& sensors, int scans);

/// A fixed-width table of the rows, then per model the packet speed-up over the plain loop and the
/// scaling from 1 to 2 threads.
std::string FormatScanBenchmark(const std::vector<ScanBenchRow>& rows);

}  // namespace cb::sensor
