#include "vehicle/quadrotor.h"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "core/error.h"

namespace cb::vehicle {

namespace {

State Axpy(const State& s, double h, const State& d) {
  State out;
  out.p = s.p + h * d.p;
  out.v = s.v + h * d.v;
  out.roll = s.roll + h * d.roll;
  out.pitch = s.pitch + h * d.pitch;
  out.yaw = s.yaw + h * d.yaw;
  return out;
}

double ClampFinite(double x, double lo, double hi, double fallback) {
  if (!std::isfinite(x)) return fallback;
  return std::clamp(x, lo, hi);
}

}  // namespace

Command ClampCommand(const VehicleOptions& o, const Command& c) {
  Command out;
  out.thrust_mps2 = ClampFinite(c.thrust_mps2, o.min_thrust_mps2, o.max_thrust_mps2, kGravity);
  out.roll_ref_rad = ClampFinite(c.roll_ref_rad, -o.max_tilt_rad, o.max_tilt_rad, 0.0);
  out.pitch_ref_rad = ClampFinite(c.pitch_ref_rad, -o.max_tilt_rad, o.max_tilt_rad, 0.0);
  out.yaw_rate_ref_rad_s = ClampFinite(c.yaw_rate_ref_rad_s, -o.max_yaw_rate_rad_s, o.max_yaw_rate_rad_s, 0.0);
  return out;
}

State Derivative(const VehicleOptions& o, const State& s, const Command& c) {
  const double cr = std::cos(s.roll), sr = std::sin(s.roll);
  const double cp = std::cos(s.pitch), sp = std::sin(s.pitch);
  const double cy = std::cos(s.yaw), sy = std::sin(s.yaw);
  // R(φ,θ,ψ)·e3 = Rz(ψ)·[sθ cφ, −sφ, cθ cφ]ᵀ (third column of Rz·Ry·Rx).
  const double bx = sp * cr, by = -sr, bz = cp * cr;
  State d;
  d.p = s.v;
  d.v = Vec3(c.thrust_mps2 * (cy * bx - sy * by) - o.drag_x_per_s * s.v.x(),
             c.thrust_mps2 * (sy * bx + cy * by) - o.drag_y_per_s * s.v.y(),
             c.thrust_mps2 * bz - kGravity - o.drag_z_per_s * s.v.z());
  d.roll = (o.roll_gain * c.roll_ref_rad - s.roll) / o.roll_time_constant_s;
  d.pitch = (o.pitch_gain * c.pitch_ref_rad - s.pitch) / o.pitch_time_constant_s;
  d.yaw = c.yaw_rate_ref_rad_s;
  return d;
}

Quadrotor::Quadrotor(const VehicleOptions& options, const State& initial) : options_(options), state_(initial) {
  if (options_.min_thrust_mps2 >= kGravity)
    throw InputError("", "vehicle.min_thrust_mps2", "must be below g = 9.81 so the vehicle can hover");
  if (options_.max_thrust_mps2 <= options_.min_thrust_mps2)
    throw InputError("", "vehicle.max_thrust_mps2", "must exceed vehicle.min_thrust_mps2");
  state_.yaw = WrapAngle(state_.yaw);
}

State Quadrotor::Rk4Step(const VehicleOptions& o, const State& s, const Command& c, double h) {
  const State k1 = vehicle::Derivative(o, s, c);
  const State k2 = vehicle::Derivative(o, Axpy(s, 0.5 * h, k1), c);
  const State k3 = vehicle::Derivative(o, Axpy(s, 0.5 * h, k2), c);
  const State k4 = vehicle::Derivative(o, Axpy(s, h, k3), c);
  State out;
  out.p = s.p + h / 6.0 * (k1.p + 2.0 * k2.p + 2.0 * k3.p + k4.p);
  out.v = s.v + h / 6.0 * (k1.v + 2.0 * k2.v + 2.0 * k3.v + k4.v);
  out.roll = s.roll + h / 6.0 * (k1.roll + 2.0 * k2.roll + 2.0 * k3.roll + k4.roll);
  out.pitch = s.pitch + h / 6.0 * (k1.pitch + 2.0 * k2.pitch + 2.0 * k3.pitch + k4.pitch);
  out.yaw = s.yaw + h / 6.0 * (k1.yaw + 2.0 * k2.yaw + 2.0 * k3.yaw + k4.yaw);
  return out;
}

void Quadrotor::Step(const Command& command, double dt_s) {
  assert(dt_s >= 0.0);
  const Command c = ClampCommand(options_, command);
  const double h_nominal = options_.integration_step_s;
  double remaining = dt_s;
  while (remaining > 1e-12) {
    const double h = std::min(h_nominal, remaining);
    // Effort integrals: thrust deviation and yaw rate are constant over a step; the attitude rates
    // (smooth, exponential within a step) are integrated with the trapezoid rule.
    const State k1 = Derivative(state_, c);
    state_ = Rk4Step(options_, state_, c, h);
    const State k4 = Derivative(state_, c);
    const double rate_sq_start = k1.roll * k1.roll + k1.pitch * k1.pitch;
    const double rate_sq_end = k4.roll * k4.roll + k4.pitch * k4.pitch;
    effort_.tilt_rate_sq += 0.5 * h * (rate_sq_start + rate_sq_end);
    effort_.thrust_dev_sq += h * (c.thrust_mps2 - kGravity) * (c.thrust_mps2 - kGravity);
    effort_.yaw_effort += h * c.yaw_rate_ref_rad_s * c.yaw_rate_ref_rad_s;
    state_.yaw = WrapAngle(state_.yaw);
    time_s_ += h;
    remaining -= h;
  }
}

}  // namespace cb::vehicle
