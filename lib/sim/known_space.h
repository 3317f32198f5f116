// The body's reach (mission.known_space_only), the unknown-space half of the mission's safety rule
// (docs/safety.md). Every point q the vehicle is sent to must
//  - lie in space the map knows, or that the body has flown through (FlownSpace): the path flown
//    stops where it would enter unknown space; and
//  - hold no unknown voxel (not flown through) within its reach, the body's radius plus the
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

// The voxels the body has occupied: every voxel whose box came within the radius of the vehicle's
// centre along its flight (marked every quarter voxel of travel, and at the start). The vehicle was
// there without touching rock, so this space is free whatever the map says of it.
class FlownSpace {
 public:
  explicit FlownSpace(double radius_m) : radius_m_(radius_m) {}
  void Add(const mapping::OccupancyMap& map, const Vec3& p) {
    if (last_.allFinite() && (p - last_).norm() < 0.25 * map.resolution_m()) return;
    last_ = p;
    // The ball grown by the step between marks, so the marks' union covers the swept body.
    ForEachVoxelInBall(map, p, radius_m_ + 0.25 * map.resolution_m(),
                       [&](const octomap::OcTreeKey& k) { keys_.insert(mapping::PackKey(k)); });
  }
  /// Takes every voxel within radius_m of p for flown space (the start's surroundings).
  void AddBall(const mapping::OccupancyMap& map, const Vec3& p, double radius_m) {
    ForEachVoxelInBall(map, p, radius_m, [&](const octomap::OcTreeKey& k) { keys_.insert(mapping::PackKey(k)); });
  }
  bool Contains(const octomap::OcTreeKey& k) const { return keys_.count(mapping::PackKey(k)) != 0; }
  size_t size() const { return keys_.size(); }

 private:
  double radius_m_;
  Vec3 last_ = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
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
inline bool ReachClear(const mapping::OccupancyMap& map, const FlownSpace* flown, const Vec3& q, const Reach& reach) {
  auto unknown = [&](const octomap::OcTreeKey& k) {
    return map.State(k) == mapping::VoxelState::kUnknown && !(flown && flown->Contains(k));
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
// holds where it is: its own place is flown space). A reach radius of 0 checks the centre only. Only the first horizon_m of path are examined. Returns the last point
// kept, or NaN when nothing was cut.
inline Vec3 CutAtUnknownReach(const mapping::OccupancyMap& map, const FlownSpace* flown, std::vector<Vec3>* path,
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
      if (!ReachClear(map, flown, q, reach)) {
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
