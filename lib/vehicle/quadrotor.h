// The MAV model (the NMPC model of the Lindqvist et al. line of work): position p and
// velocity v in the world frame (Z up), roll φ and pitch θ with a first-order response to their
// references, yaw ψ rate-commanded (handled apart from the attitude loop, as in the paper's NMPC),
// mass-normalised thrust T along the body z axis and linear drag:
//
//   ṗ = v
//   v̇ = R(φ,θ,ψ)·[0,0,T]ᵀ − [0,0,g]ᵀ − diag(A_x,A_y,A_z)·v
//   φ̇ = (K_φ·φ_ref − φ)/τ_φ,   θ̇ = (K_θ·θ_ref − θ)/τ_θ
//   ψ̇ = yaw_rate_ref  (clamped to max_yaw_rate_rad_s)
//
// integrated with classical RK4 at a fixed step (integration_step_s, 0.01 s = 100 Hz by default).
// Input limits (thrust range, tilt references, yaw rate) are applied to the command by Step(); the
// speed limit max_speed_mps is NOT enforced by the dynamics — it is the controller's job (the NMPC
// and the PD controller never reference a faster speed), as on the real vehicle where the
// airframe could fly faster than the mission allows.
//
// This is not a rigid-body simulator: no rotor dynamics, no body rates, no mass or inertia. It also
// keeps effort integrals (the paper's actuation effort) so the mission loop can log them.
#pragma once

#include "core/geometry.h"
#include "core/options.h"

namespace cb::vehicle {

/// The scenario's `vehicle:` block. Defaults follow the Lindqvist et al. NMPC model identification
/// (A = 0.1, 0.1, 0.2; K = 1; τ = 0.5 s is on the slow side, which keeps the model honest about
/// attitude lag) and the REF paper (1.5 m/s, DJI M100 sized radius).
struct VehicleOptions {
  /// Speed limit (m/s), the paper's maximum forward velocity; enforced by the controller.
  double max_speed_mps = 1.5;
  /// Collision radius (m): the vehicle collides when the mesh is closer than this to its centre.
  double radius_m = 0.4;
  /// Linear drag coefficients A_x, A_y, A_z (1/s), mass-normalised, world axes.
  double drag_x_per_s = 0.1;
  double drag_y_per_s = 0.1;
  double drag_z_per_s = 0.2;
  /// First-order roll/pitch response: time constant τ (s) and static gain K (unitless).
  double roll_time_constant_s = 0.5;
  double pitch_time_constant_s = 0.5;
  double roll_gain = 1.0;
  double pitch_gain = 1.0;
  /// Bound on |roll_ref| and |pitch_ref| (rad); 0.35 rad ≈ 20°.
  double max_tilt_rad = 0.35;
  /// Mass-normalised thrust range (m/s²); hover is g = 9.81.
  double min_thrust_mps2 = 2.0;
  double max_thrust_mps2 = 18.0;
  /// Bound on the commanded yaw rate (rad/s).
  double max_yaw_rate_rad_s = 1.0;
  /// RK4 integration step (s); 0.01 = 100 Hz.
  double integration_step_s = 0.01;

  template <class V>
  void Visit(V& v) {
    v("max_speed_mps", max_speed_mps, "speed limit, enforced by the controller (m/s)", Check::Positive());
    v("radius_m", radius_m, "collision radius (m)", Check::Positive());
    v("drag_x_per_s", drag_x_per_s, "linear drag A_x (1/s)", Check::NonNegative());
    v("drag_y_per_s", drag_y_per_s, "linear drag A_y (1/s)", Check::NonNegative());
    v("drag_z_per_s", drag_z_per_s, "linear drag A_z (1/s)", Check::NonNegative());
    v("roll_time_constant_s", roll_time_constant_s, "roll response time constant tau_phi (s)", Check::Positive());
    v("pitch_time_constant_s", pitch_time_constant_s, "pitch response time constant tau_theta (s)", Check::Positive());
    v("roll_gain", roll_gain, "roll response static gain K_phi", Check::Positive());
    v("pitch_gain", pitch_gain, "pitch response static gain K_theta", Check::Positive());
    v("max_tilt_rad", max_tilt_rad, "bound on |roll_ref|, |pitch_ref| (rad)", Check::Interval(0.0, 1.2, true, false));
    v("min_thrust_mps2", min_thrust_mps2, "minimum mass-normalised thrust (m/s^2)", Check::NonNegative());
    v("max_thrust_mps2", max_thrust_mps2, "maximum mass-normalised thrust (m/s^2), above g",
      Check::Interval(kGravity, 100.0, true, false));
    v("max_yaw_rate_rad_s", max_yaw_rate_rad_s, "bound on the commanded yaw rate (rad/s)", Check::Positive());
    v("integration_step_s", integration_step_s, "RK4 step (s)", Check::Range(1e-4, 0.1));
  }
};

/// Vehicle state. Angles in rad; roll and pitch small (|.| < π/2), yaw wrapped to [-π, π).
/// Also used for time derivatives (Derivative() returns ṗ in p, v̇ in v, φ̇ in roll, ...).
struct State {
  Vec3 p = Vec3::Zero();  // position, world frame (m)
  Vec3 v = Vec3::Zero();  // velocity, world frame (m/s)
  double roll = 0.0;
  double pitch = 0.0;
  double yaw = 0.0;
};

/// One input to the vehicle, held constant between controller updates.
struct Command {
  double thrust_mps2 = kGravity;  // mass-normalised thrust along body z (m/s²)
  double roll_ref_rad = 0.0;
  double pitch_ref_rad = 0.0;
  double yaw_rate_ref_rad_s = 0.0;

  static Command Hover() { return {}; }
};

/// The command with the input limits of `o` applied (thrust range, tilt, yaw rate). NaN inputs
/// become the hover value (a broken controller must not poison the simulation).
Command ClampCommand(const VehicleOptions& o, const Command& c);

/// The model's right-hand side: the time derivative of `s` under `c`. Pure; applies no limits
/// (callers clamp first). Reused by the NMPC's rollout and its tests.
State Derivative(const VehicleOptions& o, const State& s, const Command& c);

/// Integrals of the paper's actuation effort, accumulated over simulated time:
/// actuation_effort = ∫ (T − g)² + φ̇² + θ̇² dt, yaw_effort = ∫ ψ̇² dt; the thrust part and the
/// attitude-rate part are also kept apart.
struct EffortIntegrals {
  double thrust_dev_sq = 0.0;  // ∫ (T − g)² dt  (m²/s³)
  double tilt_rate_sq = 0.0;   // ∫ φ̇² + θ̇² dt  (rad²/s)
  double yaw_effort = 0.0;     // ∫ ψ̇² dt        (rad²/s)
  double actuation_effort() const { return thrust_dev_sq + tilt_rate_sq; }
};

class Quadrotor {
 public:
  /// Throws InputError if the options are inconsistent (min thrust above hover).
  Quadrotor(const VehicleOptions& options, const State& initial);

  /// Advances by dt_s (≥ 0) with the clamped command held constant: whole RK4 steps of
  /// integration_step_s and one shorter final step for the remainder.
  void Step(const Command& command, double dt_s);

  /// One RK4 step of exactly h seconds (no sub-stepping); for convergence tests.
  static State Rk4Step(const VehicleOptions& o, const State& s, const Command& clamped, double h);

  State Derivative(const State& s, const Command& c) const { return vehicle::Derivative(options_, s, c); }

  const State& state() const { return state_; }
  void set_state(const State& s) { state_ = s; }
  const VehicleOptions& options() const { return options_; }
  const EffortIntegrals& effort() const { return effort_; }
  double time_s() const { return time_s_; }

 private:
  VehicleOptions options_;
  State state_;
  EffortIntegrals effort_;
  double time_s_ = 0.0;
};

}  // namespace cb::vehicle
