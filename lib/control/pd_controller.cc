#include "control/pd_controller.h"

#include <algorithm>
#include <cmath>

#include "control/polyline.h"

namespace cb::control {

PdController::PdController(const ControllerOptions& options, const vehicle::VehicleOptions& vehicle)
    : Controller(vehicle), options_(options) {}

vehicle::Command InvertAcceleration(const vehicle::VehicleOptions& vehicle, const Vec3& accel_mps2, double yaw,
                                    double roll, double pitch) {
  const Vec3 f = accel_mps2 + Vec3(0, 0, kGravity);
  // Into the yaw frame: f_b = Rz(−ψ) f. The body z axis there is [sθ cφ, −sφ, cθ cφ].
  const double cy = std::cos(yaw), sy = std::sin(yaw);
  const double fx = cy * f.x() + sy * f.y(), fy = -sy * f.x() + cy * f.y(), fz = std::max(f.z(), 0.1);
  const double pitch_des = std::atan2(fx, fz);
  const double roll_des = std::atan2(-fy, std::hypot(fx, fz));
  vehicle::Command c;
  // Vertical acceleration is T cφ cθ with the tilt the vehicle has now.
  const double tilt_cos = std::max(std::cos(roll) * std::cos(pitch), 0.5);
  c.thrust_mps2 = fz / tilt_cos;
  c.roll_ref_rad = roll_des / vehicle.roll_gain;
  c.pitch_ref_rad = pitch_des / vehicle.pitch_gain;
  return c;
}

vehicle::Command PdController::DoCompute(const vehicle::State& s, const Reference& reference,
                                         const std::vector<Vec3>& /*obstacles*/, double /*t_s*/) {
  stats_.status = 1;
  if (!s.p.allFinite() || !s.v.allFinite() || !std::isfinite(s.roll) || !std::isfinite(s.pitch) ||
      !std::isfinite(s.yaw)) {
    stats_.fallback = true;
    stats_.status = -1;
    return vehicle::Command::Hover();
  }
  const PdOptions& o = options_.pd;
  const Polyline path(PathOrHold(s, reference));
  const double s_proj = path.Project(s.p);
  const Vec3 carrot = path.PointAt(s_proj + o.lookahead_m);
  // Desired speed: the limit (enforced here), a braking profile sqrt(2·a·d) on the distance left
  // to the goal, and position_gain × that distance in the last metres; direction toward the carrot.
  const double to_goal = path.length_m() - s_proj + (path.PointAt(s_proj) - s.p).norm();
  const double v_limit = SpeedLimit(reference);
  // The braking profile starts one attitude time constant early: the tilt that brakes needs that
  // long to build up.
  const double tau = 0.5 * (vehicle_.roll_time_constant_s + vehicle_.pitch_time_constant_s);
  const double v_brake = std::sqrt(2.0 * o.brake_accel_mps2 * std::max(0.0, to_goal - tau * s.v.norm()));
  const double v_final = o.position_gain_per_s * to_goal;
  // Slow down for corners within two look-aheads: 90° halves the speed, 180° quarters it.
  const double turn_cos = path.TangentAt(s_proj).dot(path.TangentAt(s_proj + 2.0 * o.lookahead_m));
  const double v_turn = v_limit * (0.25 + 0.75 * std::clamp(0.5 + 0.5 * turn_cos, 0.0, 1.0));
  const double speed = std::min({v_limit, v_brake, v_final, v_turn});
  const Vec3 to_carrot = carrot - s.p;
  const double dist = to_carrot.norm();
  const Vec3 dir = dist > 1e-9 ? Vec3(to_carrot / dist) : Vec3::Zero();
  const Vec3 v_des = speed * dir;
  // Feed-forward of the desired speed's rate of change while braking (without it the velocity
  // loop lags a decelerating reference by a/k and overshoots the goal).
  double speed_rate = 0.0;
  if (speed == v_final && speed < v_limit) {
    speed_rate = -o.position_gain_per_s * speed;
  } else if (speed == v_brake && speed < v_limit && speed > 0.05) {  // not once braking is done
    speed_rate = -o.brake_accel_mps2;
  }
  const Vec3 a_ff = speed_rate * dir;
  // Attitude-lag compensation: compare against the velocity the vehicle will have once the
  // current tilt has acted for one attitude time constant (phase lead on the lagged loop).
  const Vec3 z_body = RotationRPY(s.roll, s.pitch, s.yaw).col(2);
  const double t_hover = kGravity / std::max(z_body.z(), 0.5);
  const Vec3 drag(vehicle_.drag_x_per_s * s.v.x(), vehicle_.drag_y_per_s * s.v.y(), vehicle_.drag_z_per_s * s.v.z());
  Vec3 a_now = t_hover * z_body - Vec3(0, 0, kGravity) - drag;
  a_now.z() = 0.0;  // thrust acts at once: no lag vertically
  const Vec3 v_pred = s.v + tau * a_now;
  Vec3 a = o.velocity_gain_per_s * (v_des - v_pred) + drag + a_ff;
  const double ah = a.head<2>().norm();
  if (ah > o.max_accel_mps2) a.head<2>() *= o.max_accel_mps2 / ah;
  a.z() = std::clamp(a.z(), -o.max_accel_mps2, o.max_accel_mps2);
  vehicle::Command c = InvertAcceleration(vehicle_, a, s.yaw, s.roll, s.pitch);
  c.yaw_rate_ref_rad_s = YawRate(options_.yaw, s, reference);
  stats_.cost = to_goal;
  return c;
}

}  // namespace cb::control
