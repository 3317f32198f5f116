#include "sim/plant.h"

#include <cmath>

namespace cb::sim {

Plant::Plant(const vehicle::VehicleOptions& vehicle, const vehicle::State& initial, const world::EmbreeScene& scene,
             double stuck_timeout_s)
    : quad_(vehicle, initial),
      collision_(scene, vehicle.radius_m),
      clearance_(collision_, kClearanceCapM),
      stuck_timeout_s_(stuck_timeout_s),
      prev_yaw_(initial.yaw),
      last_progress_p_(initial.p) {}

Plant::StepResult Plant::Step(const vehicle::Command& command, double t, double dt) {
  StepResult out;
  const Vec3 before = quad_.state().p;
  quad_.Step(command, dt);
  const vehicle::State& after = quad_.state();
  distance_m_ += (after.p - before).norm();
  yaw_rate_abs_acc_ += std::abs(WrapAngle(after.yaw - prev_yaw_)) / dt;
  ++yaw_rate_samples_;
  prev_yaw_ = after.yaw;
  if (clearance_.Step(after.p)) {
    out.collision = true;
    out.clearance_m = clearance_.Clearance();
    ++collisions_;
  }
  if ((after.p - last_progress_p_).norm() > kProgressM) {
    last_progress_p_ = after.p;
    last_progress_s_ = t;
  } else if (t - last_progress_s_ > stuck_timeout_s_) {
    out.stuck = true;
  }
  return out;
}

double Plant::TakeMeanYawRate() {
  const double mean = yaw_rate_samples_ ? yaw_rate_abs_acc_ / yaw_rate_samples_ : 0.0;
  yaw_rate_abs_acc_ = 0.0;
  yaw_rate_samples_ = 0;
  return mean;
}

}  // namespace cb::sim
