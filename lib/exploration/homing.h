// Homing on the time budget, shared by the planners that fly home before mission.duration_s runs
// out (REF's planner.ref.budget_home, mbplanner, the frontier baselines): the time needed to fly
// home is estimated from the straight-line distance, lengthened by a path factor (paths in a cave
// wind), at a speed, plus a reserve; a planner turns home when the time left falls below it.
#pragma once

#include "core/geometry.h"

namespace cb::exploration {

struct BudgetHoming {
  double path_factor = 1.5;  // path length home over straight-line distance
  double speed_mps = 1.5;    // speed flown home (m/s)
  double reserve_s = 0.0;    // reserve on top (s)

  /// The time needed to fly home from p (s): path_factor * |p - home| / speed + reserve.
  double NeededS(const Vec3& p, const Vec3& home) const {
    return path_factor * (p - home).norm() / speed_mps + reserve_s;
  }
  /// Whether the time left is below what flying home from p needs; *needed_s gets that time.
  bool Due(const Vec3& p, const Vec3& home, double time_left_s, double* needed_s) const {
    *needed_s = NeededS(p, home);
    return time_left_s < *needed_s;
  }
};

}  // namespace cb::exploration
