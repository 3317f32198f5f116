// One sensor sweep, as the sensor module produces it and the mapping module consumes it. Kept in
// core so that mapping does not depend on sensor (DESIGN.md: dependencies point down only).
#pragma once

#include <cstdint>
#include <vector>

#include "core/geometry.h"

namespace cb {

struct PointScan {
  double t_s = 0.0;          // simulated time of the sweep (s)
  Iso3 T_world_sensor = Iso3::Identity();
  float max_range_m = 0.0f;  // range at which a ray without return was cut off (m)
  // One entry per ray, in the sensor's fixed ray order (deterministic, whatever the thread count).
  // For a return: the measured point (noise included). For a miss or dropout: the point at
  // max_range_m along the ray, with hit = 0, so mapping can clear free space along it.
  std::vector<Vec3f> points_sensor;
  std::vector<Vec3f> points_world;
  std::vector<uint8_t> hit;  // 1 return, 0 miss or dropout

  Vec3 origin_world() const { return T_world_sensor.translation(); }
  size_t size() const { return hit.size(); }
  size_t num_hits() const {
    size_t n = 0;
    for (uint8_t h : hit) n += h;
    return n;
  }
};

}  // namespace cb
