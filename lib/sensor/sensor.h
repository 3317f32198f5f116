// The simulated range sensors the MAV carries: a
// spinning multi-channel LiDAR (presets vlp16 and os1-64, or custom) and a pinhole depth camera,
// both raycast against the world's one Embree scene and both producing a cb::PointScan, the
// interface to mapping. The paper's pipeline takes either a LiDAR scan or a depth cloud.
//
// This is the seam where models differ; the casting itself (packets, threads, noise, dropouts) is
// shared, in ray_caster.h. Sensor frame: x forward, y left, z up; for the camera the optical axis
// is +x. A sensor is not mounted here: the caller passes T_world_sensor (body pose times mount).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/geometry.h"
#include "core/point_scan.h"
#include "sensor/ray_caster.h"
#include "sensor/ray_pattern.h"
#include "sensor/sensor_options.h"
#include "world/embree_scene.h"

namespace cb::sensor {

/// A range sensor. Contract: Scan is const and thread safe; its output depends only on the seed
/// given at construction, T_world_sensor, t_s and scan_index (not on the thread count, nor on
/// earlier calls). Rays come in the model's fixed order (see RayPattern).
class Sensor {
 public:
  virtual ~Sensor() = default;

  /// One sweep (LiDAR) or frame (camera) taken at T_world_sensor at simulated time t_s; scan_index
  /// keys the noise and dropout draws (use the sweep's sequence number in the run).
  virtual PointScan Scan(const Iso3& T_world_sensor, double t_s, uint64_t scan_index) const = 0;

  /// As Scan, into a reused PointScan (no allocation once sized).
  virtual void ScanInto(const Iso3& T_world_sensor, double t_s, uint64_t scan_index, PointScan* out) const = 0;

  /// Sweeps or frames per simulated second (Hz).
  virtual double rate_hz() const = 0;

  /// The model name (vlp16, os1-64, custom, depth-camera).
  virtual const std::string& model() const = 0;

  /// The ray layout (directions in the sensor frame, rows x cols, ray order).
  virtual const RayPattern& pattern() const = 0;

  /// The resolved options (every geometry key filled from the model).
  virtual const SensorOptions& options() const = 0;

  /// Limits the threads a scan uses (0 = all cores); the output does not change.
  virtual void set_num_threads(int n) = 0;

  /// Whether scans fill PointScan::points_sensor (on by default); off, it is left empty and the
  /// rest of the scan is the same.
  virtual void set_sensor_frame_points(bool on) = 0;

  size_t num_rays() const { return pattern().size(); }
};

/// A sensor whose rays come from a fixed pattern cast by a RayCaster: the common base of the
/// spinning LiDAR and the depth camera. `caster()` exposes the engine (mode, tiling) to tests and
/// benchmarks.
class RaycastSensor : public Sensor {
 public:
  RaycastSensor(const world::EmbreeScene& scene, RayPattern pattern, const SensorOptions& resolved, uint64_t seed)
      : caster_(scene, std::move(pattern), resolved, seed) {}

  PointScan Scan(const Iso3& T_world_sensor, double t_s, uint64_t scan_index) const override {
    PointScan scan;
    caster_.Cast(T_world_sensor, t_s, scan_index, &scan);
    return scan;
  }
  void ScanInto(const Iso3& T_world_sensor, double t_s, uint64_t scan_index, PointScan* out) const override {
    caster_.Cast(T_world_sensor, t_s, scan_index, out);
  }
  double rate_hz() const override { return caster_.options().rate_hz; }
  const std::string& model() const override { return caster_.options().model; }
  const RayPattern& pattern() const override { return caster_.pattern(); }
  const SensorOptions& options() const override { return caster_.options(); }
  void set_num_threads(int n) override { caster_.set_num_threads(n); }
  void set_sensor_frame_points(bool on) override { caster_.set_sensor_frame_points(on); }

  RayCaster& caster() { return caster_; }
  const RayCaster& caster() const { return caster_; }

 private:
  RayCaster caster_;
};

/// A spinning multi-channel LiDAR (vlp16, os1-64, custom): channels evenly spread over the
/// vertical FOV, azimuth steps evenly over the horizontal FOV, one instantaneous sweep per scan.
class SpinningLidar final : public RaycastSensor {
 public:
  SpinningLidar(const world::EmbreeScene& scene, const SensorOptions& resolved, uint64_t seed)
      : RaycastSensor(scene, MakeLidarPattern(resolved), resolved, seed) {}
};

/// A pinhole depth camera (depth-camera): one ray per pixel centre, range cut at max_range_m
/// along the ray (not along the optical axis).
class DepthCamera final : public RaycastSensor {
 public:
  DepthCamera(const world::EmbreeScene& scene, const SensorOptions& resolved, uint64_t seed)
      : RaycastSensor(scene, MakeDepthCameraPattern(resolved), resolved, seed) {}
};

/// Validates the options (throws InputError with key "sensor.<key>"), resolves the model's
/// defaults and builds the sensor. The scene must outlive the sensor; `seed` is the run's seed.
std::unique_ptr<Sensor> MakeSensor(const SensorOptions& options, const world::EmbreeScene& scene, uint64_t seed);

}  // namespace cb::sensor
