#include "sensor/ray_caster.h"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cassert>
#include <cmath>

namespace cb::sensor {

namespace {
// Sub-stream of the run's seed reserved for sensor noise and dropouts ("SENSOR").
constexpr uint64_t kSensorStream = 0x53454E534F52ull;
// CounterRng keys per ray: (scan_index, ray index, kNoiseKey) for the Gaussian,
// (scan_index, ray index, kDropoutKey) for the dropout uniform.
constexpr uint64_t kNoiseKey = 1;
constexpr uint64_t kDropoutKey = 2;

// A standard normal from one keyed 64-bit draw: Box-Muller in float over two 24-bit uniforms
// (u1 in (0, 1], u2 in [0, 1)). Half the hashing and a third of the time of CounterRng::Normal
// (double log and cos over two draws), which matters at 300k rays per second per scan; the tails
// are cut at sqrt(2 ln 2^24) = 5.8 sigma (probability 1e-8).
inline float UnitNormal(uint64_t bits) {
  const float u1 = static_cast<float>((bits >> 40) + 1) * 0x1.0p-24f;
  const float u2 = static_cast<float>(bits & 0xFFFFFFull) * 0x1.0p-24f;
  return std::sqrt(-2.0f * std::log(u1)) * std::cos(6.2831853f * u2);
}
}  // namespace

struct RayCaster::Arena {
  explicit Arena(int n) : arena(n) {}
  tbb::task_arena arena;
};

RayCaster::RayCaster(const world::EmbreeScene& scene, RayPattern pattern, const SensorOptions& resolved, uint64_t seed)
    : scene_(scene), pattern_(std::move(pattern)), options_(resolved), rng_(DeriveSeed(seed, kSensorStream)) {
  assert(options_.IsValid());
  tile_ = ChooseTile(pattern_);
  packets_ = MakePackets(pattern_, tile_.first, tile_.second);
}

RayCaster::~RayCaster() = default;

void RayCaster::set_num_threads(int n) {
  num_threads_ = n < 0 ? 0 : n;
  if (num_threads_ == 0)
    arena_.reset();
  else
    arena_ = std::make_unique<Arena>(num_threads_);
}

void RayCaster::set_tile(int tile_rows, int tile_cols) {
  assert(tile_rows * tile_cols == 16);
  tile_ = {tile_rows, tile_cols};
  packets_ = MakePackets(pattern_, tile_rows, tile_cols);
}

void RayCaster::Cast(const Iso3& T_world_sensor, double t_s, uint64_t scan_index, PointScan* out) const {
  const size_t n = pattern_.size();
  out->t_s = t_s;
  out->T_world_sensor = T_world_sensor;
  out->max_range_m = static_cast<float>(options_.max_range_m);
  const size_t n_sensor = sensor_frame_points_ ? n : 0;
  if (out->hit.size() != n || out->points_sensor.size() != n_sensor || out->points_world.size() != n) {
    out->hit.assign(n, 0);
    out->points_sensor.assign(n_sensor, Vec3f::Zero());
    out->points_world.assign(n, Vec3f::Zero());
  }
  const Eigen::Matrix3f R = T_world_sensor.linear().cast<float>();
  const Vec3f origin = T_world_sensor.translation().cast<float>();
  const size_t np = packets_.size();
  const size_t block = static_cast<size_t>(block_packets_);
  const size_t num_blocks = (np + block - 1) / block;

  auto run = [&] {
    // Fixed-size blocks (simple_partitioner with grain 1 over block indices): every ray writes
    // only its own slot, so the result is the same for any split or thread count.
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, num_blocks, 1),
        [&](const tbb::blocked_range<size_t>& r) {
          for (size_t b = r.begin(); b != r.end(); ++b)
            CastBlock(b * block, std::min(np, (b + 1) * block), R, origin, scan_index, out);
        },
        tbb::simple_partitioner());
  };
  if (arena_)
    arena_->arena.execute(run);
  else
    run();
}

void RayCaster::CastBlock(size_t first, size_t last, const Eigen::Matrix3f& R, const Vec3f& o, uint64_t scan_index,
                          PointScan* out) const {
  const RTCScene scene = scene_.handle();
  const float t_far = static_cast<float>(options_.max_range_m);
  if (mode_ == CastMode::kPacket16) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    alignas(64) RTCRayHit16 rh;  // Embree requires 64-byte alignment for 16-wide packets
    for (size_t p = first; p < last; ++p) {
      const RayPacket16& k = packets_[p];
      for (int l = 0; l < 16; ++l) {
        rh.ray.org_x[l] = o.x();
        rh.ray.org_y[l] = o.y();
        rh.ray.org_z[l] = o.z();
        rh.ray.dir_x[l] = R(0, 0) * k.dx[l] + R(0, 1) * k.dy[l] + R(0, 2) * k.dz[l];
        rh.ray.dir_y[l] = R(1, 0) * k.dx[l] + R(1, 1) * k.dy[l] + R(1, 2) * k.dz[l];
        rh.ray.dir_z[l] = R(2, 0) * k.dx[l] + R(2, 1) * k.dy[l] + R(2, 2) * k.dz[l];
        rh.ray.tnear[l] = 0.0f;
        rh.ray.tfar[l] = t_far;
        rh.ray.time[l] = 0.0f;
        rh.ray.mask[l] = 0xFFFFFFFFu;
        rh.ray.id[l] = static_cast<unsigned>(l);
        rh.ray.flags[l] = 0;
        rh.hit.geomID[l] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0][l] = RTC_INVALID_GEOMETRY_ID;
      }
      rtcIntersect16(k.valid, scene, &ctx, &rh);
      FinishPacket(k, rh, o, scan_index, out);
    }
  } else {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh;
    for (size_t p = first; p < last; ++p) {
      const RayPacket16& k = packets_[p];
      for (int l = 0; l < k.count; ++l) {
        const Vec3f dir_world = R * Vec3f(k.dx[l], k.dy[l], k.dz[l]);
        rh.ray.org_x = o.x();
        rh.ray.org_y = o.y();
        rh.ray.org_z = o.z();
        rh.ray.dir_x = dir_world.x();
        rh.ray.dir_y = dir_world.y();
        rh.ray.dir_z = dir_world.z();
        rh.ray.tnear = 0.0f;
        rh.ray.tfar = t_far;
        rh.ray.time = 0.0f;
        rh.ray.mask = 0xFFFFFFFFu;
        rh.ray.id = 0;
        rh.ray.flags = 0;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(scene, &ctx, &rh);
        Finish(k.index[l], rh.hit.geomID != RTC_INVALID_GEOMETRY_ID, rh.ray.tfar, dir_world, o, scan_index, out);
      }
    }
  }
}

void RayCaster::DropoutAndNoise(uint32_t i, uint64_t scan_index, uint8_t* code, float* r) const {
  if (options_.dropout_prob > 0.0 && rng_.Uniform(scan_index, i, kDropoutKey) < options_.dropout_prob) {
    *code = PointScan::kNoReturn;
    *r = static_cast<float>(options_.max_range_m);
    return;
  }
  if (options_.noise_std_m > 0.0)
    *r =
        std::max(0.0f, *r + static_cast<float>(options_.noise_std_m) * UnitNormal(rng_.Bits(scan_index, i, kNoiseKey)));
}

void RayCaster::Finish(uint32_t i, bool hit, float t, const Vec3f& dir_world, const Vec3f& origin, uint64_t scan_index,
                       PointScan* out) const {
  // A return closer than the minimum range is discarded, as the receiver would, and so is a
  // dropout: both are kNoReturn (no information), unlike a miss (no surface within range).
  uint8_t code = hit ? PointScan::kReturn : PointScan::kMiss;
  if (hit && t < options_.min_range_m) code = PointScan::kNoReturn;
  float r = code == PointScan::kReturn ? t : static_cast<float>(options_.max_range_m);
  if (code == PointScan::kReturn) DropoutAndNoise(i, scan_index, &code, &r);
  out->hit[i] = code;
  if (sensor_frame_points_) out->points_sensor[i] = pattern_.directions_sensor[i] * r;
  out->points_world[i] = origin + dir_world * r;
}

void RayCaster::FinishPacket(const RayPacket16& k, const RTCRayHit16& rh, const Vec3f& origin, uint64_t scan_index,
                             PointScan* out) const {
  // Finish() for the lanes of a packet, in two passes: the codes and ranges of all 16 lanes first
  // (a loop over the packet's arrays without calls or branches), then the writes to each ray's
  // slots. The arithmetic is Finish's, operation for operation (the paper cave's REF flight is
  // unchanged by it), the sensor-frame direction being the packet's copy of the pattern's;
  // tests/sensor compares packets with single rays.
  const float max_range = static_cast<float>(options_.max_range_m);
  alignas(64) float r[16];
  alignas(64) uint8_t code[16];
  for (int l = 0; l < 16; ++l) {
    const bool hit = rh.hit.geomID[l] != RTC_INVALID_GEOMETRY_ID;
    const float t = rh.ray.tfar[l];
    // As Finish: the float range against the double minimum.
    const bool near = static_cast<double>(t) < options_.min_range_m;
    code[l] = hit ? (near ? PointScan::kNoReturn : PointScan::kReturn) : PointScan::kMiss;
    r[l] = hit && !near ? t : max_range;
  }
  if (options_.dropout_prob > 0.0 || options_.noise_std_m > 0.0)
    for (int l = 0; l < k.count; ++l)
      if (code[l] == PointScan::kReturn) DropoutAndNoise(k.index[l], scan_index, &code[l], &r[l]);
  uint8_t* hit = out->hit.data();
  Vec3f* world = out->points_world.data();
  for (int l = 0; l < k.count; ++l) {
    const uint32_t i = k.index[l];
    hit[i] = code[l];
    world[i] = Vec3f(origin.x() + rh.ray.dir_x[l] * r[l], origin.y() + rh.ray.dir_y[l] * r[l],
                     origin.z() + rh.ray.dir_z[l] * r[l]);
  }
  if (sensor_frame_points_) {
    Vec3f* sensor = out->points_sensor.data();
    for (int l = 0; l < k.count; ++l) sensor[k.index[l]] = Vec3f(k.dx[l] * r[l], k.dy[l] * r[l], k.dz[l] * r[l]);
  }
}

}  // namespace cb::sensor
