// The mission's clock: simulated time advances in dynamics steps of vehicle.integration_step_s,
// and every other rate is a whole number of those steps, so simulated time never drifts
// (t = k * dt, no accumulated sum). The sensor runs every sensor_every steps, the controller every
// control_every, a timeseries.csv row every log_every (one simulated second), a trajectory.csv
// row every traj_every.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace cb::sim {

/// Steps of dt in a period, rounded, at least one.
inline int StepsPer(double period_s, double dt_s) {
  return std::max(1, static_cast<int>(std::lround(period_s / dt_s)));
}

struct Schedule {
  double dt = 0.01;
  int sensor_every = 10, control_every = 5, log_every = 100, traj_every = 10;
  int64_t total_steps = 0;

  static Schedule Of(double dt, double sensor_rate_hz, double control_rate_hz, double trajectory_rate_hz,
                     double duration_s) {
    Schedule s;
    s.dt = dt;
    s.sensor_every = StepsPer(1.0 / sensor_rate_hz, dt);
    s.control_every = StepsPer(1.0 / control_rate_hz, dt);
    s.log_every = StepsPer(1.0, dt);
    s.traj_every = StepsPer(1.0 / trajectory_rate_hz, dt);
    s.total_steps = static_cast<int64_t>(std::llround(duration_s / dt));
    return s;
  }
  double TimeOf(int64_t k) const { return static_cast<double>(k) * dt; }
  static bool Due(int64_t k, int every) { return k % every == 0; }
};

}  // namespace cb::sim
