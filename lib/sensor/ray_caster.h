// The raycasting engine behind every Sensor model: casts a fixed RayPattern from a pose into the
// world's Embree scene and turns the hits into a cb::PointScan, with Gaussian range noise, dropouts
// and a minimum range.
//
// How it is fast, and deterministic in its output order whatever the number of threads:
// directions are precomputed in the sensor frame and grouped into coherent 16-ray packets (tiles of
// neighbouring channels and azimuths) cast with rtcIntersect16; packets are split into fixed-size
// blocks run by tbb::parallel_for, each ray writing its own preallocated output slot. Noise and
// dropouts are drawn from a cb::CounterRng keyed by (scan_index, ray index), so a scan depends on
// the seed, pose and scan index only, never on the thread count or schedule.
// Range noise is Gaussian with standard deviation noise_std_m, added along the ray to returns only
// (the range is clamped at 0); dropouts and returns inside min_range_m are reported as no return.
//
// It is not a physical LiDAR simulation: no beam divergence, no intensity, no motion distortion
// (a sweep is instantaneous at its pose), and no multiple returns.
#pragma once

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "core/geometry.h"
#include "core/point_scan.h"
#include "core/rng.h"
#include "sensor/ray_pattern.h"
#include "sensor/sensor_options.h"
#include "world/embree_scene.h"

struct RTCRayHit16;

namespace cb::sensor {

/// How rays are handed to Embree. kPacket16 is the production path; kSingle (one rtcIntersect1
/// call per ray, still in parallel blocks) is the plain alternative, kept for tests and benchmarks.
enum class CastMode { kPacket16, kSingle };

class RayCaster {
 public:
  /// `resolved` must be valid and resolved (SensorOptions::Resolved()). The scene must outlive the
  /// caster. `seed` is the run's seed; the caster derives its own sub-stream from it.
  RayCaster(const world::EmbreeScene& scene, RayPattern pattern, const SensorOptions& resolved, uint64_t seed);
  ~RayCaster();
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  /// One scan from T_world_sensor into *out (its vectors are resized only when the ray count
  /// changes, so a reused PointScan costs no allocation). Thread safe: const, no shared state.
  void Cast(const Iso3& T_world_sensor, double t_s, uint64_t scan_index, PointScan* out) const;

  /// Limits the worker threads of Cast to n (a private tbb::task_arena); 0 = TBB's default (all
  /// cores). The output does not depend on it. Not to be called concurrently with Cast.
  void set_num_threads(int n);
  int num_threads() const { return num_threads_; }

  void set_mode(CastMode mode) { mode_ = mode; }
  CastMode mode() const { return mode_; }

  /// Re-tiles the packets (tile_rows * tile_cols must be 16); by default ChooseTile(pattern).
  void set_tile(int tile_rows, int tile_cols);
  std::pair<int, int> tile() const { return tile_; }

  /// Whether Cast fills PointScan::points_sensor (true by default). The mission reads only the
  /// world-frame points, so it turns them off: 12 bytes a ray that nobody reads, written in
  /// the raycast, which lies on the flight's critical path. Off, points_sensor is left empty; the rest of the scan is
  /// the same.
  void set_sensor_frame_points(bool on) { sensor_frame_points_ = on; }
  bool sensor_frame_points() const { return sensor_frame_points_; }

  /// Packets per parallel block (the unit of work a thread takes); 8 by default.
  void set_block_packets(int n) { block_packets_ = n < 1 ? 1 : n; }

  const RayPattern& pattern() const { return pattern_; }
  const SensorOptions& options() const { return options_; }
  size_t num_packets() const { return packets_.size(); }

 private:
  void CastBlock(size_t first_packet, size_t last_packet, const Eigen::Matrix3f& R, const Vec3f& origin,
                 uint64_t scan_index, PointScan* out) const;
  // A return's dropout (then kNoReturn at max range) or range noise, keyed by (scan_index, ray i).
  void DropoutAndNoise(uint32_t i, uint64_t scan_index, uint8_t* code, float* r) const;
  // Turns one ray's raw Embree answer into its output slot.
  void Finish(uint32_t i, bool hit, float t, const Vec3f& dir_world, const Vec3f& origin, uint64_t scan_index,
              PointScan* out) const;
  // The same for every lane of a packet that rtcIntersect16 has answered.
  void FinishPacket(const RayPacket16& k, const RTCRayHit16& rh, const Vec3f& origin, uint64_t scan_index,
                    PointScan* out) const;

  const world::EmbreeScene& scene_;
  RayPattern pattern_;
  SensorOptions options_;
  CounterRng rng_;
  std::vector<RayPacket16> packets_;
  std::pair<int, int> tile_;
  CastMode mode_ = CastMode::kPacket16;
  int block_packets_ = 8;
  bool sensor_frame_points_ = true;
  int num_threads_ = 0;
  struct Arena;  // a tbb::task_arena, kept out of this header
  std::unique_ptr<Arena> arena_;
};

}  // namespace cb::sensor
