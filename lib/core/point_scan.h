// One sensor sweep, as the sensor module produces it and the mapping module consumes it. Kept in
// core so that mapping does not depend on sensor (the modules' dependencies point down only).
#pragma once

#include <cstdint>
#include <vector>

#include "core/geometry.h"

namespace cb {

struct PointScan {
  double t_s = 0.0;  // simulated time of the sweep (s)
  Iso3 T_world_sensor = Iso3::Identity();
  float max_range_m = 0.0f;  // range at which a ray without return was cut off (m)
  // One entry per ray, in the sensor's fixed ray order (deterministic, whatever the thread count).
  // For a return: the measured point (noise included). Otherwise the point at max_range_m along
  // the ray, with hit = kMiss when no surface lies within range (mapping clears free space along
  // it, as the REF authors' code does with max-range points) or hit = kNoReturn when a surface
  // was there but gave nothing (a dropout, or closer than the minimum range): such a ray carries
  // no information and clears nothing.
  static constexpr uint8_t kMiss = 0, kReturn = 1, kNoReturn = 2;
  std::vector<Vec3f> points_sensor;  // empty when the sensor was set not to fill it (the mission)
  std::vector<Vec3f> points_world;
  std::vector<uint8_t> hit;  // kReturn, kMiss or kNoReturn

  Vec3 origin_world() const { return T_world_sensor.translation(); }
  size_t size() const { return hit.size(); }
  size_t num_hits() const {
    size_t n = 0;
    for (uint8_t h : hit) n += h == kReturn;
    return n;
  }
};

}  // namespace cb
