// The edge of the known space (mission.known_space_only): where a path flown through mapped free
// space would enter unknown space, and the unknown voxels taken for unmapped rock. The rules the
// navigator (sim/navigator.h) applies to every path it hands the controller, and after each scan.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "core/geometry.h"
#include "mapping/occupancy_map.h"

namespace cb::sim {

// An unknown voxel beside mapped rock (one of its 26 neighbours occupied), taken for the unmapped
// continuation of that rock surface: the blind-cone rock of known_space_only.
inline bool SuspectedRock(const mapping::OccupancyMap& map, const Vec3& q) {
  if (map.State(q) != mapping::VoxelState::kUnknown) return false;
  const double res = map.resolution_m();
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        if ((dx | dy | dz) != 0 && map.State(q + res * Vec3(dx, dy, dz)) == mapping::VoxelState::kOccupied) return true;
  return false;
}

// +1 climbing, -1 descending, 0 level: whether a move along d is steeper than the sensor's
// vertical half field of view, into its blind cone above or below.
inline int ClimbOf(const Vec3& d, double vertical_half_fov_rad) {
  const double len = d.norm();
  if (len <= 0.0 || std::abs(d.z()) <= std::sin(vertical_half_fov_rad) * len) return 0;
  return d.z() > 0.0 ? 1 : -1;
}

// Whether a vehicle at p moving with velocity v, climbing or descending steeper than the sensor's
// vertical half field of view and faster than min_climb_mps, brings the top (or bottom) of its
// body into suspected rock within lookahead_s (sampled every 0.1 s, straight-line motion).
inline bool ClimbMeetsSuspectedRock(const mapping::OccupancyMap& map, const Vec3& p, const Vec3& v,
                                    double body_radius_m, double vertical_half_fov_rad, double min_climb_mps,
                                    double lookahead_s) {
  const int climb = ClimbOf(v, vertical_half_fov_rad);
  if (climb == 0 || std::abs(v.z()) <= min_climb_mps) return false;
  for (int i = 0; i <= static_cast<int>(std::floor(lookahead_s / 0.1 + 1e-9)); ++i)
    if (SuspectedRock(map, p + (0.1 * i) * v + Vec3(0.0, 0.0, climb * body_radius_m))) return true;
  return false;
}

// known_space_only: cuts `path` (a polyline), sampled every quarter voxel, where the vehicle
// would fly into unknown space. Two cases, told apart by the segment's slope against the
// sensor's vertical half field of view (a VLP-16 sees +-15 deg):
//  - A shallow segment is checked at the centre only. A run of unknown samples no longer than two
//    voxels, with known samples on both sides, is flown through: at 0.3 m a tunnel's free space
//    has such holes between the LiDAR's rings, and cutting there would stop the vehicle in the
//    first tunnel. The body is not probed above and below on shallow segments: voxels a body
//    radius above and below a level path close to the sensor lie in its blind cone and stay
//    unknown while the vehicle waits, so such a probe would stop it for good.
//  - A steep segment (climbing or descending faster than the field of view's edge) flies the
//    body into the blind cone itself: above the body on the way up, below it on the way down, is
//    space the sensor could not see from anywhere along the path. There the point body_radius_m
//    ahead in the climb is probed too. A probe in suspected rock (SuspectedRock) cuts at once: no
//    gap is flown through, and not even at the very start (the vehicle stops where it is). Other
//    unknown probes count like unknown centres. This is the case of a climb up a chimney into an
//    unknown voxel beside mapped rock that holds an overhang just above the body. Cutting at every
//    unknown probe on a climb instead would stop every mission at its start (D*+'s grid paths
//    step up and down a voxel at a time, and the space right above the hovering vehicle is
//    blind), and so would probing half a voxel further.
// The polyline is kept up to the last clear sample before the cut. Unclear samples at the very
// start (the vehicle is already there) do not cut. Returns the last clear point kept, or NaN
// when nothing was cut. body_radius_m = 0 checks the centre only. Only the first horizon_m of
// path are examined (a path that reaches past it is not cut for what lies beyond).
//
// probe_surfaces (mission.blind_probe_surfaces, the project's own, off by default): on a steep
// segment a probe in a free voxel whose neighbour beyond it in the climb (below it on the way
// down, above on the way up) is unknown counts as unknown too. Such a voxel was carved free by
// rays that crossed part of it, and the floor (or ceiling) under it was never returned: the rock
// can lie anywhere in it up to its far face, as D*+'s unseen surfaces assume. Without it a descent
// can stop with the body's lowest point inside that voxel, centimetres above a floor lying in its
// lower part, and the vehicle settling a little below its stop point then touches that floor.
inline Vec3 CutAtUnknown(const mapping::OccupancyMap& map, std::vector<Vec3>* path, double body_radius_m = 0.0,
                         double vertical_half_fov_rad = 0.2617993877991494,
                         double horizon_m = std::numeric_limits<double>::infinity(), bool probe_surfaces = false) {
  const double step = 0.25 * map.resolution_m();
  const double max_gap_m = 2.0 * map.resolution_m();
  const double r = body_radius_m;
  auto known = [&](const Vec3& q) { return map.State(q) != mapping::VoxelState::kUnknown; };
  enum Sample { kClear, kUnclear, kBlocked };
  // climb: +1 climbing, -1 descending (the side of the body that sweeps new space), 0 level.
  auto classify = [&](const Vec3& q, int climb) {
    if (!known(q)) return kUnclear;
    if (climb == 0 || r <= 0.0) return kClear;
    const Vec3 probe = q + Vec3(0.0, 0.0, climb * r);
    if (known(probe)) {
      if (probe_surfaces && map.State(probe) == mapping::VoxelState::kFree &&
          !known(probe + Vec3(0.0, 0.0, climb * map.resolution_m())))
        return kUnclear;
      return kClear;
    }
    return SuspectedRock(map, probe) ? kBlocked : kUnclear;
  };
  const Vec3 nan = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  if (path->empty()) return nan;
  bool seen_clear = classify(path->front(), 0) == kClear;
  Vec3 last = path->front();  // last clear sample
  size_t last_segment = 1;    // the segment (index of its end vertex) holding `last`
  double gap_m = 0.0;         // length of the current run of unclear samples
  auto cut = [&]() {
    path->resize(last_segment);
    if ((path->back() - last).norm() > 1e-9) path->push_back(last);
    return last;
  };
  double along_m = 0.0;  // arc length of the samples so far
  for (size_t i = 1; i < path->size(); ++i) {
    const Vec3 a = (*path)[i - 1], b = (*path)[i];
    const double len = (b - a).norm();
    if (along_m > horizon_m) return nan;
    const int climb = ClimbOf(b - a, vertical_half_fov_rad);
    const int n = std::max(1, static_cast<int>(std::ceil(len / step)));
    for (int j = 1; j <= n; ++j) {
      const Vec3 q = a + (b - a) * (double(j) / n);
      along_m += len / n;
      if (along_m > horizon_m) return nan;
      const Sample sample = classify(q, climb);
      if (sample == kBlocked) {
        if (!seen_clear) {  // still in the skipped start: stop where the vehicle is
          last = path->front();
          last_segment = 1;
        }
        return cut();
      }
      if (sample == kClear) {
        seen_clear = true;
        gap_m = 0.0;
        last = q;
        last_segment = i;
      } else if (seen_clear) {
        gap_m += len / n;
        if (gap_m > max_gap_m) return cut();
      } else {
        last = q;
        last_segment = i;
      }
    }
  }
  if (gap_m > 0.0) return cut();  // the path ends in unknown space
  return nan;
}

}  // namespace cb::sim
