// The controller seam: turns the planner's path into vehicle commands (thrust, roll and pitch
// references, yaw rate) at the control rate (mission.control_rate_hz, 20 Hz by default). Two
// implementations: `nmpc` — the REF paper's navigation scheme, a nonlinear MPC on the vehicle
// model of vehicle/quadrotor.h with artificial-potential-field terms (after COMPRA, Lindqvist et
// al.), solved with NLopt and exact adjoint gradients (nmpc.h); and `pd` — a cascaded
// position/velocity controller with a carrot on the path (pd_controller.h), simple and robust, for
// first mission loops and as a baseline.
//
// Obstacles reach a controller as plain points (occupied voxel centres or scan points near the
// vehicle, world frame), never as an octree: control/ depends on vehicle/ and core/ only.
// It is not a planner: it follows the path it is given, with local avoidance only.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/geometry.h"
#include "core/options.h"
#include "vehicle/quadrotor.h"

namespace cb::control {

/// What the controller should fly.
struct Reference {
  /// Waypoints from the path planner, world frame (m), starting near the vehicle. Empty: hold the
  /// position where the path became empty. One point: fly to it and stop.
  std::vector<Vec3> path;
  /// Heading to regulate toward when has_yaw (for example the frontier's direction); otherwise the
  /// controller turns toward the direction of travel.
  double desired_yaw_rad = 0.0;
  bool has_yaw = false;
  /// Speed limit for this path (m/s); the effective limit is min(this, vehicle.max_speed_mps);
  /// zero or negative means the vehicle's limit.
  double max_speed_mps = 1.5;
};

// The controller's option blocks. The help string of each key in Visit() is its user-facing
// documentation (`cavebench options`); a comment here only adds why.

/// Heading regulation shared by both controllers: a proportional yaw-rate law with the vehicle's
/// rate limit. The paper wants little yaw motion, so a dead zone keeps the heading when the
/// direction of travel is undefined (near the goal, hovering).
struct YawOptions {
  double gain_per_s = 1.0;
  double min_travel_m = 0.5;
  double lookahead_m = 1.5;

  template <class V>
  void Visit(V& v) {
    v("gain_per_s", gain_per_s, "heading error to yaw-rate command gain (1/s)", Check::Positive());
    v("min_travel_m", min_travel_m, "below this horizontal distance to the look-ahead point the heading is kept (m)",
      Check::NonNegative());
    v("lookahead_m", lookahead_m, "look-ahead along the path that defines the direction of travel (m)",
      Check::Positive());
  }
};

/// The cascaded PD controller (pd_controller.h).
struct PdOptions {
  double lookahead_m = 1.0;
  double position_gain_per_s = 1.0;
  double velocity_gain_per_s = 1.5;
  double max_accel_mps2 = 2.5;
  double brake_accel_mps2 = 0.6;

  template <class V>
  void Visit(V& v) {
    v("brake_accel_mps2", brake_accel_mps2,
      "deceleration of the braking speed profile sqrt(2 a d) near the goal (m/s^2)", Check::Positive());
    v("lookahead_m", lookahead_m, "carrot distance ahead of the vehicle's projection on the path (m)",
      Check::Positive());
    v("position_gain_per_s", position_gain_per_s,
      "position error to desired velocity gain (1/s); the velocity is capped at the limit", Check::Positive());
    v("velocity_gain_per_s", velocity_gain_per_s, "velocity error to desired acceleration gain (1/s)",
      Check::Positive());
    v("max_accel_mps2", max_accel_mps2, "cap on the horizontal and vertical desired acceleration (m/s^2)",
      Check::Positive());
  }
};

/// Artificial potential field terms (nmpc.h explains how they enter the NMPC).
struct ApfOptions {
  double influence_m = 1.0;
  // The points are voxel centres and nearby returns; rock can lie up to half a voxel nearer than a
  // centre.
  double margin_m = 0.0;
  double repulsion_weight = 0.05;
  // Finite, still pushing out.
  double epsilon_m = 0.05;
  double attraction_weight = 0.5;
  // Bounds the solve time.
  int max_points = 256;

  template <class V>
  void Visit(V& v) {
    v("influence_m", influence_m,
      "repulsion acts on an obstacle point within this distance of the vehicle's hull (m, beyond vehicle.radius_m)",
      Check::Positive());
    v("margin_m", margin_m,
      "hull distances are measured from vehicle.radius_m + margin_m: the barrier keeps this much more room (m)",
      Check::NonNegative());
    v("repulsion_weight", repulsion_weight,
      "weight of the repulsive potential (1/x - 1/influence)^2, x the hull distance", Check::NonNegative());
    v("epsilon_m", epsilon_m, "below this hull distance the barrier continues linearly (m)", Check::Positive());
    v("attraction_weight", attraction_weight,
      "weight of the conic attraction of the terminal predicted position to the next waypoint", Check::NonNegative());
    v("max_points", max_points, "at most this many obstacle points (the nearest) enter a solve", Check::AtLeast(0));
  }
};

/// The NMPC (nmpc.h). Weights are per predicted step; positions in m, velocities in m/s, thrust in
/// m/s², angles in rad.
struct NmpcOptions {
  int horizon_steps = 20;  // 20 x 0.1 s = 2 s
  double step_s = 0.1;
  // All three take bounds and exact gradients.
  std::string algorithm = "lbfgs";
  // finite-difference costs 2n cost evaluations per gradient: for the benchmark comparison and
  // tests.
  std::string gradient = "exact";
  int max_iterations = 60;
  // Off by default: a wall-clock cap makes runs non-deterministic.
  double max_time_s = 0.0;
  double relative_tolerance = 1e-6;
  // NLopt's own choice (0), for max_iterations up to about 20000, is max_iterations itself: a
  // full-memory BFGS at 60, whose O(memory x variables) update per iteration costs about as much as
  // an evaluation of the cost. A short memory makes each iteration cheap while the solves' cost
  // stays close to full memory's (BM_NmpcSolve_RecordedFlight compares memory sizes on one
  // recorded flight; scripts/profile.sh and scenarios/safety_sweep.yaml compare whole missions).
  int lbfgs_memory = 10;
  double position_weight = 4.0;
  double velocity_weight = 1.0;
  double terminal_factor = 4.0;
  double thrust_weight = 0.02;
  double tilt_weight = 1.0;
  double thrust_rate_weight = 0.05;
  double tilt_rate_weight = 5.0;
  double speed_limit_weight = 20.0;
  double brake_accel_mps2 = 0.8;

  template <class V>
  void Visit(V& v) {
    v("horizon_steps", horizon_steps, "prediction horizon (steps of step_s)", Check::Range(2, 200));
    v("step_s", step_s, "prediction step (s)", Check::Interval(0.0, 1.0, true, false));
    v("algorithm", algorithm, "NLopt algorithm: lbfgs (LD_LBFGS), slsqp (LD_SLSQP), mma (LD_MMA)",
      Check::OneOf({"lbfgs", "slsqp", "mma"}));
    v("gradient", gradient,
      "gradient of the cost: exact (adjoint through the rollout) or finite-difference (central differences)",
      Check::OneOf({"exact", "finite-difference"}));
    v("max_iterations", max_iterations, "cap on objective evaluations per solve (NLopt maxeval)", Check::AtLeast(1));
    v("max_time_s", max_time_s, "wall-time cap per solve (s); 0 = off", Check::NonNegative());
    v("relative_tolerance", relative_tolerance, "relative cost tolerance (NLopt ftol_rel)", Check::Positive());
    v("lbfgs_memory", lbfgs_memory, "L-BFGS correction pairs kept (lbfgs only); 0 = NLopt's choice", Check::AtLeast(0));
    v("position_weight", position_weight, "position tracking weight", Check::NonNegative());
    v("velocity_weight", velocity_weight, "velocity tracking weight", Check::NonNegative());
    v("terminal_factor", terminal_factor, "multiplies the position and velocity weights at the last step",
      Check::NonNegative());
    v("thrust_weight", thrust_weight, "input penalty on (T - g)^2", Check::NonNegative());
    v("tilt_weight", tilt_weight, "input penalty on roll_ref^2 + pitch_ref^2", Check::NonNegative());
    v("thrust_rate_weight", thrust_rate_weight,
      "penalty on the thrust change between consecutive steps (the first against the last applied command)",
      Check::NonNegative());
    v("tilt_rate_weight", tilt_rate_weight, "penalty on the roll/pitch reference change between consecutive steps",
      Check::NonNegative());
    v("speed_limit_weight", speed_limit_weight, "soft speed limit: weight of max(0, |v|^2 - v_max^2)^2",
      Check::NonNegative());
    v("brake_accel_mps2", brake_accel_mps2,
      "deceleration the reference assumes when approaching the end of the path (m/s^2)", Check::Positive());
  }
};

/// The scenario's `controller:` block.
struct ControllerOptions {
  std::string name = "nmpc";
  YawOptions yaw;
  PdOptions pd;
  NmpcOptions nmpc;
  ApfOptions apf;

  template <class V>
  void Visit(V& v) {
    v("name", name, "controller", Check::OneOf({"nmpc", "pd"}));
    v("yaw", yaw, "heading regulation");
    v("pd", pd, "cascaded PD controller");
    v("nmpc", nmpc, "nonlinear MPC");
    v("apf", apf, "artificial potential field");
  }
};

/// Per-solve figures (the PD controller fills time and status 1 only).
struct SolveStats {
  double solve_time_ms = 0.0;  // wall time of the last Compute (measured, never decides anything)
  int evaluations = 0;         // objective evaluations (NLopt iterations) of the last solve
  int status = 0;              // NLopt result code of the last solve (1..6 success, < 0 failure)
  double cost = 0.0;           // final cost of the last solve
  bool fallback = false;       // the last command came from a fallback
  int obstacle_points = 0;     // obstacle points that entered the last solve
};

class Controller {
 public:
  virtual ~Controller() = default;

  /// The command to hold from t_s until the next call. Calls must come with non-decreasing t_s.
  /// Never throws for bad numbers: non-finite inputs end in a fallback command within the input
  /// bounds. Not thread safe (keeps its warm start).
  vehicle::Command Compute(const vehicle::State& state, const Reference& reference, const std::vector<Vec3>& obstacles,
                           double t_s);

  virtual std::string name() const = 0;
  /// Forgets warm starts and held points (a new mission); keeps the accumulators.
  virtual void Reset() {}

  const SolveStats& last_stats() const { return stats_; }
  /// Wall time of every Compute so far (ms), for median and p99.
  const std::vector<double>& solve_times_ms() const { return solve_times_ms_; }
  /// Number of Computes whose command came from a fallback (NMPC failure), and of all Computes.
  int fallbacks() const { return fallbacks_; }
  int computes() const { return computes_; }
  /// Effort of the commands issued, each held until the next Compute: ∫(T − g)² + φ̇² + θ̇² dt
  /// (actuation_effort) and ∫ψ̇² dt (yaw_effort), with φ̇, θ̇ from the model at the state seen.
  /// The vehicle keeps the exact integrals at its integration step (vehicle::Quadrotor::effort);
  /// these are the controller's view, for runs without the simulator.
  double actuation_effort() const { return effort_.actuation_effort(); }
  double yaw_effort() const { return effort_.yaw_effort; }
  const vehicle::EffortIntegrals& effort() const { return effort_; }

 protected:
  explicit Controller(const vehicle::VehicleOptions& vehicle) : vehicle_(vehicle) {}
  /// The implementation: fills stats_ (except solve_time_ms) and returns an unclamped command.
  virtual vehicle::Command DoCompute(const vehicle::State& state, const Reference& reference,
                                     const std::vector<Vec3>& obstacles, double t_s) = 0;

  /// The effective speed limit for a reference (m/s).
  double SpeedLimit(const Reference& reference) const;
  /// The yaw-rate command toward the reference heading (or the direction of travel along `path`
  /// from p), within the vehicle's rate limit; target heading written to *target_yaw if given.
  double YawRate(const YawOptions& o, const vehicle::State& state, const Reference& reference,
                 double* target_yaw = nullptr) const;
  /// The path to follow: reference.path, or the held point when it is empty (set on the first
  /// empty reference, cleared when a path arrives).
  const std::vector<Vec3>& PathOrHold(const vehicle::State& state, const Reference& reference);

  vehicle::VehicleOptions vehicle_;
  SolveStats stats_;

 private:
  std::vector<double> solve_times_ms_;
  int fallbacks_ = 0;
  int computes_ = 0;
  vehicle::EffortIntegrals effort_;
  bool have_last_ = false;
  vehicle::Command last_command_;
  double last_t_s_ = 0.0;
  std::vector<Vec3> hold_;
};

/// Makes the controller named by options.name. Throws InputError for an unknown name or
/// inconsistent options (for example a vehicle that cannot hover within its thrust range).
std::unique_ptr<Controller> MakeController(const ControllerOptions& options, const vehicle::VehicleOptions& vehicle);

}  // namespace cb::control
