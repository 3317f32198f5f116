#include "vehicle/quadrotor.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"

namespace cb::vehicle {
namespace {

TEST(Quadrotor, HoverHoldsAltitudeExactly) {
  VehicleOptions o;
  State s0;
  s0.p = Vec3(1.0, -2.0, 3.5);
  s0.yaw = 0.7;
  Quadrotor q(o, s0);
  for (int i = 0; i < 1000; ++i) q.Step(Command::Hover(), 0.05);  // 50 s
  EXPECT_EQ(q.state().p, s0.p);
  EXPECT_EQ(q.state().v, Vec3::Zero());
  EXPECT_EQ(q.state().roll, 0.0);
  EXPECT_EQ(q.state().pitch, 0.0);
  EXPECT_NEAR(q.time_s(), 50.0, 1e-9);
}

// Small-angle oracle: with T = g and θ_ref small, sin θ ≈ θ and the x-velocity solves
// v̇ + A v = g K θr (1 − e^{−t/τ}), v(0) = 0:
//   v(t) = c/A (1 − e^{−At}) − c (e^{−t/τ} − e^{−At}) / (A − 1/τ),  c = g K θr.
TEST(Quadrotor, PitchStepMatchesLinearAnalyticSolution) {
  VehicleOptions o;
  const double theta_ref = 0.01, A = o.drag_x_per_s, tau = o.pitch_time_constant_s, K = o.pitch_gain, b = 1.0 / tau,
               c = kGravity * K * theta_ref;
  Quadrotor q(o, State{});
  Command cmd;
  cmd.pitch_ref_rad = theta_ref;
  for (int i = 1; i <= 300; ++i) {
    q.Step(cmd, 0.01);
    const double t = 0.01 * i;
    const double v = c / A * (1 - std::exp(-A * t)) - c * (std::exp(-b * t) - std::exp(-A * t)) / (A - b);
    const double theta = K * theta_ref * (1 - std::exp(-b * t));
    ASSERT_NEAR(q.state().pitch, theta, 1e-10) << "t=" << t;
    // Linearisation error ~ θ²/6 relative, 2e-5: well inside 1e-4 relative.
    ASSERT_NEAR(q.state().v.x(), v, 1e-4 * std::abs(v) + 1e-12) << "t=" << t;
  }
  EXPECT_GT(q.state().v.x(), 0.0);  // positive pitch accelerates along +x at yaw 0
  EXPECT_NEAR(q.state().p.y(), 0.0, 1e-12);
}

// Large-angle oracle, independent of the model code: θ(t) is analytic; v_x(t) and v_z(t) are the
// drag-filtered convolutions of T sin θ and T cos θ − g, integrated here by a fine trapezoid rule
// (dt = 1e-5) in the exponential form v(t+dt) = e^{−A dt} v(t) + ∫ e^{−A(t+dt−s)} f(s) ds.
TEST(Quadrotor, PitchStepMatchesFineQuadratureAtLargeAngle) {
  VehicleOptions o;
  const double theta_ref = 0.3, T = 11.0, tau = o.pitch_time_constant_s, K = o.pitch_gain;
  Quadrotor q(o, State{});
  Command cmd;
  cmd.thrust_mps2 = T;
  cmd.pitch_ref_rad = theta_ref;
  for (int i = 0; i < 200; ++i) q.Step(cmd, 0.01);  // 2 s

  const double dt = 1e-5;
  double vx = 0, vz = 0, x = 0, z = 0;
  auto theta = [&](double t) { return K * theta_ref * (1 - std::exp(-t / tau)); };
  for (int i = 0; i < 200000; ++i) {
    const double t = i * dt;
    const double fx0 = T * std::sin(theta(t)), fx1 = T * std::sin(theta(t + dt));
    const double fz0 = T * std::cos(theta(t)) - kGravity, fz1 = T * std::cos(theta(t + dt)) - kGravity;
    const double ex = std::exp(-o.drag_x_per_s * dt), ez = std::exp(-o.drag_z_per_s * dt);
    const double vx1 = ex * vx + 0.5 * dt * (ex * fx0 + fx1);
    const double vz1 = ez * vz + 0.5 * dt * (ez * fz0 + fz1);
    x += 0.5 * dt * (vx + vx1);
    z += 0.5 * dt * (vz + vz1);
    vx = vx1;
    vz = vz1;
  }
  EXPECT_NEAR(q.state().v.x(), vx, 1e-6);
  EXPECT_NEAR(q.state().v.z(), vz, 1e-6);
  EXPECT_NEAR(q.state().p.x(), x, 1e-6);
  EXPECT_NEAR(q.state().p.z(), z, 1e-6);
}

TEST(Quadrotor, AttitudeSignConventions) {
  VehicleOptions o;
  // Positive pitch at yaw π/2 accelerates along +y; positive roll at yaw 0 along −y.
  State s;
  s.yaw = kPi / 2;
  Command pitch;
  pitch.pitch_ref_rad = 0.2;
  Quadrotor q1(o, s);
  q1.Step(pitch, 1.0);
  EXPECT_GT(q1.state().v.y(), 0.1);
  EXPECT_NEAR(q1.state().v.x(), 0.0, 1e-9);
  Command roll;
  roll.roll_ref_rad = 0.2;
  Quadrotor q2(o, State{});
  q2.Step(roll, 1.0);
  EXPECT_LT(q2.state().v.y(), -0.1);
  EXPECT_NEAR(q2.state().v.x(), 0.0, 1e-9);
}

TEST(Quadrotor, Rk4IsFourthOrder) {
  VehicleOptions o;
  State s0;
  s0.v = Vec3(1.0, -0.5, 0.3);
  s0.roll = 0.1;
  s0.pitch = -0.2;
  s0.yaw = 0.4;
  Command c{12.0, 0.3, 0.25, 0.8};
  auto integrate = [&](int n) {
    State s = s0;
    const double h = 2.0 / n;
    for (int i = 0; i < n; ++i) s = Quadrotor::Rk4Step(o, s, c, h);
    return s;
  };
  auto error = [](const State& a, const State& b) {
    return std::sqrt((a.p - b.p).squaredNorm() + (a.v - b.v).squaredNorm() + std::pow(a.roll - b.roll, 2) +
                     std::pow(a.pitch - b.pitch, 2) + std::pow(a.yaw - b.yaw, 2));
  };
  const State ref = integrate(4096);
  const double e1 = error(integrate(16), ref);
  const double e2 = error(integrate(32), ref);
  const double e3 = error(integrate(64), ref);
  EXPECT_GT(e1, 1e-9);  // the problem is not trivially integrated exactly
  EXPECT_NEAR(e1 / e2, 16.0, 3.0);
  EXPECT_NEAR(e2 / e3, 16.0, 3.0);
}

TEST(Quadrotor, InputLimitsClamp) {
  VehicleOptions o;
  const Command c = ClampCommand(o, {100.0, 2.0, -2.0, 10.0});
  EXPECT_EQ(c.thrust_mps2, o.max_thrust_mps2);
  EXPECT_EQ(c.roll_ref_rad, o.max_tilt_rad);
  EXPECT_EQ(c.pitch_ref_rad, -o.max_tilt_rad);
  EXPECT_EQ(c.yaw_rate_ref_rad_s, o.max_yaw_rate_rad_s);
  const Command lo = ClampCommand(o, {-5.0, 0.0, 0.0, -10.0});
  EXPECT_EQ(lo.thrust_mps2, o.min_thrust_mps2);
  EXPECT_EQ(lo.yaw_rate_ref_rad_s, -o.max_yaw_rate_rad_s);
  const Command nan = ClampCommand(o, {std::nan(""), std::nan(""), 0.1, std::nan("")});
  EXPECT_EQ(nan.thrust_mps2, kGravity);
  EXPECT_EQ(nan.roll_ref_rad, 0.0);
  EXPECT_EQ(nan.pitch_ref_rad, 0.1);
  EXPECT_EQ(nan.yaw_rate_ref_rad_s, 0.0);

  // Through Step: an excessive pitch reference settles at K · max_tilt, never beyond.
  Quadrotor q(o, State{});
  double max_pitch = 0;
  for (int i = 0; i < 500; ++i) {
    q.Step({kGravity, 0.0, 5.0, 0.0}, 0.01);
    max_pitch = std::max(max_pitch, q.state().pitch);
  }
  EXPECT_LE(max_pitch, o.pitch_gain * o.max_tilt_rad + 1e-12);
  EXPECT_NEAR(q.state().pitch, o.pitch_gain * o.max_tilt_rad, 1e-3);
}

TEST(Quadrotor, YawIsRateCommandedAndWrapped) {
  VehicleOptions o;
  State s;
  s.yaw = 3.0;
  Quadrotor q(o, s);
  q.Step({kGravity, 0, 0, 0.5}, 1.0);
  EXPECT_NEAR(q.state().yaw, WrapAngle(3.5), 1e-12);
  EXPECT_LT(q.state().yaw, 0.0);
}

TEST(Quadrotor, EffortIntegralsMatchAnalytic) {
  VehicleOptions o;
  Quadrotor q(o, State{});
  const double theta_ref = 0.2, T = kGravity + 1.0, dur = 2.0;
  for (int i = 0; i < 40; ++i) q.Step({T, 0.0, theta_ref, 0.5}, 0.05);
  const double K = o.pitch_gain, tau = o.pitch_time_constant_s;
  // ∫ θ̇² = (Kθr/τ)² ∫ e^{−2t/τ} = (Kθr)²/(2τ) (1 − e^{−2 dur/τ}).
  const double tilt = std::pow(K * theta_ref, 2) / (2 * tau) * (1 - std::exp(-2 * dur / tau));
  EXPECT_NEAR(q.effort().tilt_rate_sq, tilt, 1e-3 * tilt);
  EXPECT_NEAR(q.effort().thrust_dev_sq, 1.0 * dur, 1e-9);
  EXPECT_NEAR(q.effort().yaw_effort, 0.25 * dur, 1e-9);
  EXPECT_NEAR(q.effort().actuation_effort(), tilt + dur, 1e-3 * tilt);
}

TEST(Quadrotor, RejectsThrustRangeThatCannotHover) {
  VehicleOptions o;
  o.min_thrust_mps2 = 10.0;
  EXPECT_THROW(Quadrotor(o, State{}), InputError);
}

TEST(VehicleOptions, ReadsYamlBlockAndRejectsBadValues) {
  VehicleOptions o;
  YamlReader::ReadInto(YAML::Load("{max_speed_mps: 2.0, radius_m: 0.3}"), "s.yaml", "vehicle", o);
  EXPECT_EQ(o.max_speed_mps, 2.0);
  EXPECT_EQ(o.radius_m, 0.3);
  VehicleOptions bad;
  EXPECT_THROW(YamlReader::ReadInto(YAML::Load("{radius_m: -1}"), "s.yaml", "vehicle", bad), InputError);
  EXPECT_THROW(YamlReader::ReadInto(YAML::Load("{radius: 1}"), "s.yaml", "vehicle", bad), InputError);
}

}  // namespace
}  // namespace cb::vehicle
