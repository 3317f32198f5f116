// The body's reach (mission.known_space_only), the unknown-space half of the mission's safety rule
// (docs/safety.md). Every point q the vehicle is sent to must
//  - lie in space the map knows (or taken for free: the start's surroundings, AssumedFree): the
//    path flown stops where it would enter unknown space; and
//  - hold no unknown voxel (not taken for free) within its reach, the body's radius plus the
//    safety margin, that the sensor will not see before the body gets there: one outside the
//    sensor's vertical view from q (the elevation of its box's nearest point beyond the view's
//    half angle: above or below the body, where a VLP-16's +-15 deg never look from close by), or
//    one beside mapped rock (an occupied voxel among its 26 neighbours: rock surfaces are
//    continuous, so it may hold the unmapped rest of that surface). An unknown voxel in view and
//    away from mapped rock is seen as the vehicle comes closer, and the path is cut again then.
// The rock half of the rule (the body's clearance from occupied voxels and from every return) is
// the path planner's (planning/dstar_plus.h). The navigator (sim/navigator.h) cuts every path it
// hands the controller where the rule first fails, re-checks the path ahead and the vehicle's own
// predicted motion after every scan, and brakes when the vehicle itself is about to break it.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_set>
#include <vector>

#include "core/geometry.h"
#include "mapping/occupancy_map.h"
#include "mapping/voxel_key.h"

namespace cb::sim {

// Calls f(key) for every voxel of `map`'s leaf grid whose box comes strictly closer than r to q.
template <class F>
void ForEachVoxelInBall(const mapping::OccupancyMap& map, const Vec3& q, double r, F&& f) {
  const double res = map.resolution_m();
  octomap::OcTreeKey lo, hi;
  if (!map.Key(q - Vec3::Constant(r), &lo) || !map.Key(q + Vec3::Constant(r), &hi)) return;
  for (int z = lo[2]; z <= hi[2]; ++z)
    for (int y = lo[1]; y <= hi[1]; ++y)
      for (int x = lo[0]; x <= hi[0]; ++x) {
        const octomap::OcTreeKey k(static_cast<uint16_t>(x), static_cast<uint16_t>(y), static_cast<uint16_t>(z));
        const Vec3 c = map.Center(k);
        double g2 = 0.0;
        for (int i = 0; i < 3; ++i) {
          const double gap = std::max(0.0, std::abs(q[i] - c[i]) - 0.5 * res);
          g2 += gap * gap;
        }
        if (g2 < r * r) f(k);
      }
}

// Unknown voxels taken for free space: the start's surroundings (mission.start_clear_m). A
// vehicle is set down where it can move level, and the sensor cannot see the space right above and
// below it before it moves; without this the rule would hold it at the start for good. Taken for
// free is the space within start_clear_m horizontally and within the body's reach vertically of
// the start: a ceiling or floor just beyond the reach above or below stays unknown, so a climb or
// descent from the start is still held to what the sensor has seen. Nothing else is taken for
// free: not even the space the vehicle has flown through, which would make any place the vehicle
// drifts to clear by its being there.
class AssumedFree {
 public:
  /// Takes for free every voxel whose box meets the vertical cylinder around p of the given radius
  /// and half height.
  void AddCylinder(const mapping::OccupancyMap& map, const Vec3& p, double radius_m, double half_height_m) {
    const double res = map.resolution_m();
    octomap::OcTreeKey lo, hi;
    const Vec3 half(radius_m, radius_m, half_height_m);
    if (!map.Key(p - half, &lo) || !map.Key(p + half, &hi)) return;
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y)
        for (int x = lo[0]; x <= hi[0]; ++x) {
          const octomap::OcTreeKey k(static_cast<uint16_t>(x), static_cast<uint16_t>(y), static_cast<uint16_t>(z));
          const Vec3 c = map.Center(k);
          const double gx = std::max(0.0, std::abs(p.x() - c.x()) - 0.5 * res);
          const double gy = std::max(0.0, std::abs(p.y() - c.y()) - 0.5 * res);
          const double gz = std::abs(p.z() - c.z()) - 0.5 * res;
          if (gx * gx + gy * gy < radius_m * radius_m && gz < half_height_m) keys_.insert(mapping::PackKey(k));
        }
  }
  bool Contains(const octomap::OcTreeKey& k) const { return keys_.count(mapping::PackKey(k)) != 0; }
  size_t size() const { return keys_.size(); }

 private:
  std::unordered_set<uint64_t> keys_;
};

// An unknown voxel beside mapped rock (one of its 26 neighbours occupied).
inline bool BesideRock(const mapping::OccupancyMap& map, const octomap::OcTreeKey& k) {
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if ((dx | dy | dz) == 0) continue;
        const octomap::OcTreeKey n(static_cast<uint16_t>(k[0] + dx), static_cast<uint16_t>(k[1] + dy),
                                   static_cast<uint16_t>(k[2] + dz));
        if (map.State(n) == mapping::VoxelState::kOccupied) return true;
      }
  return false;
}

/// What the rule needs of the body and the sensor.
struct Reach {
  double radius_m = 0.5;                              // vehicle.radius_m + mission.safety_margin_m
  double vertical_half_fov_rad = 0.2617993877991494;  // the sensor's (the smaller of its two limits)
};

// Whether a body at q keeps the rule (see the header).
inline bool ReachClear(const mapping::OccupancyMap& map, const AssumedFree* free, const Vec3& q, const Reach& reach) {
  auto unknown = [&](const octomap::OcTreeKey& k) {
    return map.State(k) == mapping::VoxelState::kUnknown && !(free && free->Contains(k));
  };
  octomap::OcTreeKey c;
  if (!map.Key(q, &c) || unknown(c)) return false;
  if (reach.radius_m <= 0.0) return true;
  const double res = map.resolution_m();
  const double tan_fov = std::tan(reach.vertical_half_fov_rad);
  bool clear = true;
  ForEachVoxelInBall(map, q, reach.radius_m, [&](const octomap::OcTreeKey& k) {
    if (!clear || !unknown(k)) return;
    const Vec3 lo = map.Center(k) - Vec3::Constant(0.5 * res);
    const Vec3 d = q.cwiseMax(lo).cwiseMin(lo + Vec3::Constant(res)) - q;  // to the box's nearest point
    if (std::abs(d.z()) > tan_fov * d.head<2>().norm() || BesideRock(map, k)) clear = false;
  });
  return clear;
}

// known_space_only: cuts `path` (a polyline, its first point where the vehicle is), sampled every
// quarter voxel, at the first sample that breaks the rule (ReachClear), keeping the polyline up to
// the last sample before it; a path whose first sample fails is cut to its start (the vehicle
// holds where it is, or backs off). A reach radius of 0 checks the centre only. Only the first horizon_m of path are examined. Returns the last point
// kept, or NaN when nothing was cut.
inline Vec3 CutAtUnknownReach(const mapping::OccupancyMap& map, const AssumedFree* free, std::vector<Vec3>* path,
                              const Reach& reach, double horizon_m = std::numeric_limits<double>::infinity()) {
  const Vec3 nan = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  if (path->empty()) return nan;
  const double step = 0.25 * map.resolution_m();
  Vec3 last = path->front();  // the last clear sample
  size_t last_segment = 1;  // the segment (index of its end vertex) holding `last`
  double along_m = 0.0;
  for (size_t i = 1; i < path->size(); ++i) {
    const Vec3 a = (*path)[i - 1], b = (*path)[i];
    const double len = (b - a).norm();
    const int n = std::max(1, static_cast<int>(std::ceil(len / step)));
    for (int j = 1; j <= n; ++j) {
      along_m += len / n;
      if (along_m > horizon_m) return nan;
      const Vec3 q = a + (b - a) * (double(j) / n);
      if (!ReachClear(map, free, q, reach)) {
        path->resize(last_segment);
        if ((path->back() - last).norm() > 1e-9) path->push_back(last);
        return last;
      }
      last = q;
      last_segment = i;
    }
  }
  return nan;
}

}  // namespace cb::sim
