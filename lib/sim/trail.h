// The breadcrumb trail of the navigator (sim/navigator.h): the flown trajectory, kept to lead the
// vehicle out of a pocket that the path planner's margin has closed behind it.
#pragma once

#include <algorithm>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "core/geometry.h"
#include "mapping/voxel_key.h"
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
// than a voxel, so the retrace stays 26-connected). At most `max_tries` distinct cells are tried,
// each once: D*+ plans from cells and the map does not change during the walk, so a cell met again
// (the trail crosses itself wherever the vehicle flew back and forth in the pocket) would get
// D*+'s answer again, and counting it again would spend the budget before the walk gets out.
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
    // Every cell met so far -> index of its first visit in *retrace. A cell enters it when first
    // met, and that is when it is tried, so it also holds the cells already tried.
    std::unordered_map<uint64_t, size_t> first;
    retrace->assign(1, from);
    int tries = 0;
    for (size_t i = points.size(); i-- > 0 && tries < max_tries;) {
      octomap::OcTreeKey k;
      if (!map.Key(points[i], &k)) return false;
      const uint64_t key = mapping::PackKey(k);
      // A cell met again: cut the loop back to its first visit (if that visit was not itself cut
      // away by a later loop; then this is a first visit again).
      const auto it = first.find(key);
      const bool met_before = it != first.end();
      octomap::OcTreeKey there;
      if (met_before && it->second < retrace->size() && map.Key((*retrace)[it->second], &there) &&
          mapping::PackKey(there) == key)
        retrace->resize(it->second);
      else
        first[key] = retrace->size();
      retrace->push_back(points[i]);
      if (met_before) continue;  // tried when first met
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

}  // namespace cb::sim
