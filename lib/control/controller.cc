#include "control/controller.h"

#include <algorithm>
#include <cmath>

#include "control/nmpc.h"
#include "control/pd_controller.h"
#include "control/polyline.h"
#include "core/error.h"
#include "core/timer.h"

namespace cb::control {

vehicle::Command Controller::Compute(const vehicle::State& state, const Reference& reference,
                                     const std::vector<Vec3>& obstacles, double t_s) {
  if (have_last_ && t_s > last_t_s_) {
    const double dt = t_s - last_t_s_;
    const vehicle::Command& c = last_command_;
    const double roll_rate = (vehicle_.roll_gain * c.roll_ref_rad - state.roll) / vehicle_.roll_time_constant_s;
    const double pitch_rate = (vehicle_.pitch_gain * c.pitch_ref_rad - state.pitch) / vehicle_.pitch_time_constant_s;
    if (std::isfinite(roll_rate) && std::isfinite(pitch_rate)) {
      effort_.thrust_dev_sq += dt * (c.thrust_mps2 - kGravity) * (c.thrust_mps2 - kGravity);
      effort_.tilt_rate_sq += dt * (roll_rate * roll_rate + pitch_rate * pitch_rate);
      effort_.yaw_effort += dt * c.yaw_rate_ref_rad_s * c.yaw_rate_ref_rad_s;
    }
  }
  Stopwatch watch;
  stats_ = SolveStats{};
  const vehicle::Command raw = DoCompute(state, reference, obstacles, t_s);
  const vehicle::Command out = vehicle::ClampCommand(vehicle_, raw);
  stats_.solve_time_ms = watch.ElapsedMs();
  solve_times_ms_.push_back(stats_.solve_time_ms);
  ++computes_;
  if (stats_.fallback) ++fallbacks_;
  have_last_ = true;
  last_command_ = out;
  last_t_s_ = t_s;
  return out;
}

double Controller::SpeedLimit(const Reference& reference) const {
  const double v = vehicle_.max_speed_mps;
  return reference.max_speed_mps > 0.0 ? std::min(v, reference.max_speed_mps) : v;
}

const std::vector<Vec3>& Controller::PathOrHold(const vehicle::State& state, const Reference& reference) {
  if (!reference.path.empty()) {
    hold_.clear();
    return reference.path;
  }
  if (hold_.empty()) hold_.push_back(state.p.allFinite() ? state.p : Vec3::Zero());
  return hold_;
}

double Controller::YawRate(const YawOptions& o, const vehicle::State& state, const Reference& reference,
                           double* target_yaw) const {
  double target = state.yaw;
  if (reference.has_yaw) {
    target = reference.desired_yaw_rad;
  } else if (!reference.path.empty()) {
    const Polyline path(reference.path);
    const Vec3 ahead = path.PointAt(path.Project(state.p) + o.lookahead_m) - state.p;
    if (ahead.head<2>().norm() > o.min_travel_m) target = std::atan2(ahead.y(), ahead.x());
  }
  if (target_yaw) *target_yaw = target;
  const double rate = o.gain_per_s * WrapAngle(target - state.yaw);
  if (!std::isfinite(rate)) return 0.0;
  return std::clamp(rate, -vehicle_.max_yaw_rate_rad_s, vehicle_.max_yaw_rate_rad_s);
}

std::unique_ptr<Controller> MakeController(const ControllerOptions& options, const vehicle::VehicleOptions& vehicle) {
  if (vehicle.min_thrust_mps2 >= kGravity || vehicle.max_thrust_mps2 <= kGravity)
    throw InputError("", "vehicle.min_thrust_mps2", "the thrust range must contain g = 9.81 (hover)");
  if (options.name == "pd") return std::make_unique<PdController>(options, vehicle);
  if (options.name == "nmpc") return std::make_unique<NmpcController>(options, vehicle);
  throw InputError("", "controller.name", "expected one of nmpc, pd (got '" + options.name + "')");
}

}  // namespace cb::control
