// Two pieces of the mission loop's path handling, kept apart so tests can reach them:
// the breadcrumb trail that leads the vehicle out of a pocket the planner's margin has closed, and
// the cut of a path at the edge of the known space (mission.known_space_only).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>
#include <vector>

#include "core/geometry.h"
#include "exploration/frontiers.h"
#include "mapping/occupancy_map.h"
#include "planning/dstar_plus.h"

namespace cb::sim {

// The flown trajectory as breadcrumbs, for leaving a pocket. The box-to-box wall margin of D*+ is
// conservative, so a scan that maps more rock can close, for the planner, the way the vehicle came
// in by: its cell's component no longer holds the goal (PlanResult::start_isolated) although the
// vehicle just flew that way. Flying back along its own breadcrumbs is safe (the world is static)
// and leads out: walk the trail backwards to the most recent breadcrumb from which D*+ finds a
// path to the goal, and fly the trail back to it, then that path. Loops on the way back are cut
// (a cell met again truncates the retrace to its first visit; consecutive breadcrumbs are closer
// than a voxel, so the retrace stays 26-connected). At most `max_tries` distinct cells are tried.
struct Trail {
  static constexpr double kSpacingM = 0.25;
  std::vector<Vec3> points;

  void Add(const Vec3& p) {
    if (points.empty() || (p - points.back()).norm() >= kSpacingM) points.push_back(p);
  }

  // On success, *plan holds the path from the breadcrumb and *retrace the points flown back to it
  // (from the vehicle's position). `plan_from(b)` plans from breadcrumb b to the goal.
  template <class PlanFrom>
  bool Retrace(const mapping::OccupancyMap& map, const Vec3& from, PlanFrom&& plan_from, int max_tries,
               planning::PlanResult* plan, std::vector<Vec3>* retrace) const {
    std::unordered_map<uint64_t, size_t> first;  // cell -> index in *retrace
    retrace->assign(1, from);
    uint64_t last_tried = ~0ull;
    int tries = 0;
    for (size_t i = points.size(); i-- > 0 && tries < max_tries;) {
      octomap::OcTreeKey k;
      if (!map.Key(points[i], &k)) return false;
      const uint64_t key = exploration::PackKey(k);
      // A cell met again: cut the loop back to its first visit (if that visit was not itself cut
      // away by a later loop; then this is a first visit again).
      const auto it = first.find(key);
      octomap::OcTreeKey there;
      if (it != first.end() && it->second < retrace->size() && map.Key((*retrace)[it->second], &there) &&
          exploration::PackKey(there) == key)
        retrace->resize(it->second);
      else
        first[key] = retrace->size();
      retrace->push_back(points[i]);
      if (key == last_tried) continue;
      last_tried = key;
      ++tries;
      planning::PlanResult r = plan_from(points[i]);
      if (r.found()) {
        *plan = std::move(r);
        return true;
      }
      // Anything but "this breadcrumb is in the pocket too" means the goal is out of reach.
      if (!r.start_isolated && r.status != planning::PlanResult::kStartBlocked) return false;
    }
    return false;
  }
};

// known_space_only: cuts `path` (a polyline), sampled every quarter voxel, where the vehicle's
// body would reach into unknown space above or below it: the point itself, or the points
// body_radius_m above and below it, lie in an unknown voxel. Only the vertical is probed: it is
// the LiDAR's blind direction (a VLP-16 sees +-15 deg), where unmapped rock meets a climbing or
// descending body; sideways, unknown voxels within a radius are mostly holes in a mapped wall's
// shell. A run of unclear samples no longer than two voxels with clear samples on both sides is
// flown through: at 0.3 m a tunnel's free space has such holes between the LiDAR's rings, and
// cutting there stopped REF in its first tunnel (stuck after 91 s with 908 m^3). The polyline is
// kept up to the last clear sample before the first longer run (or one that reaches the path's
// end). Unclear samples at the very start (the vehicle is already there) do not cut. Returns the
// last clear point kept, or NaN when nothing was cut. body_radius_m = 0 checks the centre only.
inline Vec3 CutAtUnknown(const mapping::OccupancyMap& map, std::vector<Vec3>* path, double body_radius_m = 0.0) {
  const double step = 0.25 * map.resolution_m();
  const double max_gap_m = 2.0 * map.resolution_m();
  const double r = body_radius_m;
  auto clear = [&](const Vec3& q) {
    if (map.State(q) == mapping::VoxelState::kUnknown) return false;
    if (r <= 0.0) return true;
    for (double sign : {-1.0, 1.0})
      if (map.State(q + Vec3(0.0, 0.0, sign * r)) == mapping::VoxelState::kUnknown) return false;
    return true;
  };
  const Vec3 nan = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  if (path->empty()) return nan;
  bool seen_clear = clear(path->front());
  Vec3 last = path->front();  // last clear sample
  size_t last_segment = 1;    // the segment (index of its end vertex) holding `last`
  double gap_m = 0.0;         // length of the current run of unclear samples
  auto cut = [&]() {
    path->resize(last_segment);
    if ((path->back() - last).norm() > 1e-9) path->push_back(last);
    return last;
  };
  for (size_t i = 1; i < path->size(); ++i) {
    const Vec3 a = (*path)[i - 1], b = (*path)[i];
    const double len = (b - a).norm();
    const int n = std::max(1, static_cast<int>(std::ceil(len / step)));
    for (int j = 1; j <= n; ++j) {
      const Vec3 q = a + (b - a) * (double(j) / n);
      if (clear(q)) {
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
