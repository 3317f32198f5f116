// Test helper: flies a controller on the vehicle model in closed loop (dynamics at 100 Hz,
// controller at 20 Hz, as in the mission loop) and records what the tests check.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "control/controller.h"
#include "vehicle/quadrotor.h"

namespace cb::control::testing {

struct Flight {
  std::vector<vehicle::State> states;  // at the controller rate, before each command
  std::vector<vehicle::Command> commands;
  double max_speed = 0.0;
};

inline Flight Fly(Controller& controller, const vehicle::VehicleOptions& vo, const vehicle::State& start,
                  const Reference& ref, const std::vector<Vec3>& obstacles, double duration_s,
                  double control_period_s = 0.05) {
  vehicle::Quadrotor q(vo, start);
  Flight f;
  const int n = static_cast<int>(std::lround(duration_s / control_period_s));
  for (int i = 0; i < n; ++i) {
    const double t = i * control_period_s;
    const vehicle::Command c = controller.Compute(q.state(), ref, obstacles, t);
    f.states.push_back(q.state());
    f.commands.push_back(c);
    q.Step(c, control_period_s);
    f.max_speed = std::max(f.max_speed, q.state().v.norm());
  }
  f.states.push_back(q.state());
  return f;
}

/// The largest distance travelled beyond `goal` along the unit direction start→goal.
inline double Overshoot(const Flight& f, const Vec3& start, const Vec3& goal) {
  const Vec3 dir = (goal - start).normalized();
  double worst = 0.0;
  for (const auto& s : f.states) worst = std::max(worst, (s.p - goal).dot(dir));
  return worst;
}

}  // namespace cb::control::testing
