// The plant: the simulated vehicle and what is measured on it at every dynamics step: its
// distance flown, its yaw rate, its clearance to the true rock (through ClearanceMonitor's
// Lipschitz bound, a closest-point query only where the minimum or a collision could change), its
// collisions, and whether it is stuck (no progress of 0.5 m for mission.stuck_timeout_s).
#pragma once

#include <limits>

#include "core/geometry.h"
#include "vehicle/collision.h"
#include "vehicle/quadrotor.h"

namespace cb::world {
class EmbreeScene;
}

namespace cb::sim {

class Plant {
 public:
  // Logged clearance saturates here (m): beyond it the exact value does not matter to anyone.
  static constexpr double kClearanceCapM = 10.0;
  // Progress is a move of more than this from the last point of progress (m).
  static constexpr double kProgressM = 0.5;

  /// `scene` must outlive the plant.
  Plant(const vehicle::VehicleOptions& vehicle, const vehicle::State& initial, const world::EmbreeScene& scene,
        double stuck_timeout_s);

  struct StepResult {
    bool collision = false;                                         // the body touches rock after the step
    double clearance_m = std::numeric_limits<double>::quiet_NaN();  // at a collision: the exact clearance
    bool stuck = false;                                             // no progress for stuck_timeout_s
  };
  /// One dynamics step of dt from simulated time t.
  StepResult Step(const vehicle::Command& command, double t, double dt);

  const vehicle::State& state() const { return quad_.state(); }
  const vehicle::EffortIntegrals& effort() const { return quad_.effort(); }
  double distance_m() const { return distance_m_; }
  int collisions() const { return collisions_; }
  /// The exact clearance at the last step's position (a closest-point query if it is not known).
  double Clearance() { return clearance_.Clearance(); }
  double min_clearance() const { return clearance_.min_clearance(); }
  /// The mean |yaw rate| over the steps since the last call (0 without steps), and a new mean.
  double TakeMeanYawRate();

 private:
  vehicle::Quadrotor quad_;
  vehicle::CollisionChecker collision_;
  vehicle::ClearanceMonitor clearance_;
  double stuck_timeout_s_;
  double distance_m_ = 0.0;
  int collisions_ = 0;
  double yaw_rate_abs_acc_ = 0.0;
  int yaw_rate_samples_ = 0;
  double prev_yaw_;
  double last_progress_s_ = 0.0;
  Vec3 last_progress_p_;
};

}  // namespace cb::sim
