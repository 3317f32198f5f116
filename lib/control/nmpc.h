// The `nmpc` controller: the REF paper's navigation scheme, a nonlinear MPC on the vehicle model of
// vehicle/quadrotor.h with artificial potential fields, after COMPRA (Lindqvist et al.). The group
// solves it with PANOC; here NLopt (LD_LBFGS with bounds by default) with exact gradients.
//
// Problem. Decision variables: the input sequence u_k = (T_k, φref_k, θref_k), k = 0..N−1 (N =
// horizon_steps of step_s), inside the vehicle's thrust and tilt bounds. Rollout: x = (p, v, φ, θ),
// one step per u_k: roll and pitch follow their first-order response exactly (zero-order hold),
// the acceleration R(φ̄,θ̄,ψ_k)·[0,0,T] − g·e_z − D·v is evaluated at the interval's mean attitude
// φ̄, θ̄ (also exact for the linear attitude model), and v, p advance with it (p with the ½h²
// term). Yaw is handled apart: ψ_k is predicted from the yaw-rate law and enters as data.
// Cost: Σ_k position and velocity tracking of a reference that rides the path from the vehicle's
// projection at the speed limit (with a braking profile near the end), terminal factor on the last
// step; input penalties (T − g)², φref² + θref²; input-rate penalties against the previous step
// (the first against the last applied command); a soft speed limit max(0, |v|² − v_max²)².
// Gradient: exact, by the adjoint (reverse) sweep through the discretised rollout with the
// hand-written Jacobians of the step — one forward and one backward pass per evaluation. An
// evaluation allocates nothing; the yaw sines and cosines are computed once per Set(), those of
// the attitude once per forward pass and reused by the backward one (the plain evaluation,
// bit-identical, stays as the benchmark's alternative and the oracle test's). With the defaults a
// solve takes tens of evaluations and many stop at the cap (max_iterations); at that count NLopt's
// own L-BFGS update with full memory (max_iterations pairs) costs more than the evaluations, hence
// the 10 pairs of NmpcOptions::lbfgs_memory.
//
// APF. Both APF terms enter as cost terms on the predicted positions, not as a modified reference:
// the repulsion (1/x − 1/ρ)² from every obstacle point with hull distance x = |p_k − o| − radius
// below the influence ρ, summed over the horizon, so the whole predicted trajectory bends around
// an obstacle before the vehicle reaches it (a reference shift acts only at the current position
// and fights the tracking term); the attraction is a conic well at the next waypoint on the
// terminal position (constant pull, so it does not dominate near the goal), next to the tracking
// term that already attracts along the path. Below epsilon_m the barrier continues linearly so the
// cost stays finite and its gradient keeps pushing out.
//
// Speed limit: the reference never exceeds it and the soft penalty acts above it.
// Warm start: the previous solution shifted by the elapsed time (interpolated), last input repeated.
// Fallback (NLopt result < 0, except roundoff-limited at a finite cost no worse than the warm
// start's, or a non-finite cost or solution): the last valid plan shifted to now, and hover once
// that plan is used up; each fallback is counted (Controller::fallbacks) and logged.
// Not a global planner: APF minima (a wall straight across the path) are the planner's to solve.
#pragma once

#include <array>
#include <vector>

#include "control/controller.h"

namespace cb::control {

/// The NMPC's optimisation problem for one solve: set up from the state and the reference, then
/// evaluated (cost and exact gradient) by the solver. Public for tests and the benchmark.
class NmpcProblem {
 public:
  /// x = (px, py, pz, vx, vy, vz, roll, pitch).
  using X = std::array<double, 8>;

  NmpcProblem(const vehicle::VehicleOptions& vehicle, const NmpcOptions& nmpc, const ApfOptions& apf);

  struct Setup {
    X x0{};
    std::vector<Vec3> position_ref;  // N entries, for steps 1..N
    std::vector<Vec3> velocity_ref;  // N entries
    std::vector<double> yaw;         // N entries: ψ during step k (rad)
    Vec3 attractor = Vec3::Zero();   // next waypoint
    double max_speed_mps = 1.5;
    std::array<double, 3> previous_input{kGravity, 0.0, 0.0};
    std::vector<Vec3> obstacles;  // already filtered
  };
  /// Takes the setup and buckets its obstacle points (see ObstacleGrid below).
  void Set(Setup setup);
  /// Bucketing on (default) or off (one cell: every point checked at every position, the plain
  /// alternative, for the benchmark and the oracle test). Takes effect at the next Set().
  void set_bucket_obstacles(bool on) { bucket_obstacles_ = on; }
  /// Plain evaluation on or off (the default): the cost and gradient computed the plain way:
  /// a heap-allocated rollout and every sine and cosine recomputed per evaluation, a square root
  /// per visited obstacle point. Bit-identical results; the plain alternative for the benchmark and
  /// the oracle test. Takes effect at once.
  void set_plain_evaluation(bool on) { plain_evaluation_ = on; }
  const Setup& setup() const { return setup_; }

  int horizon() const { return options_.horizon_steps; }
  int num_variables() const { return 3 * options_.horizon_steps; }
  /// Input bounds per variable (thrust, roll ref, pitch ref repeated).
  std::vector<double> LowerBounds() const;
  std::vector<double> UpperBounds() const;

  /// Cost of input sequence u (num_variables() entries); the exact gradient into grad when not null.
  double Cost(const double* u, double* grad) const;
  /// Central finite-difference gradient of Cost (2n evaluations); for tests and the benchmark.
  double CostWithFiniteDifferences(const double* u, double* grad, double step = 1e-6) const;
  /// The predicted states x_0..x_N under u.
  std::vector<X> Rollout(const double* u) const;

 private:
  /// Sines and cosines of one step's mean attitude φ̄, θ̄, from the forward pass for the adjoint.
  struct StepTrig {
    double sf, cf, st, ct;
  };
  /// Horizons up to this (NmpcOptions::horizon_steps' validated maximum) evaluate with stack
  /// scratch; longer ones allocate.
  static constexpr int kStackSteps = 200;
  /// The rollout x_0..x_N into xs (N + 1 entries) and each step's attitude trig into trig (N).
  void Forward(const double* u, X* xs, StepTrig* trig) const;
  void RolloutPlain(const double* u, X* xs) const;
  double CostPlain(const double* u, double* grad) const;
  double InputPenalties(const double* u, double* grad) const;

  vehicle::VehicleOptions vehicle_;
  NmpcOptions options_;
  ApfOptions apf_;
  // Per-step constants of the exact attitude discretisation: decay a = e^{−h/τ}, mean factor
  // m = τ(1 − a)/h (φ̄ = Kφr + (φ − Kφr)·m).
  double a_roll_, a_pitch_, m_roll_, m_pitch_;
  Setup setup_;
  // cos ψ_k, sin ψ_k of the setup's yaw sequence, once per Set().
  std::vector<double> cos_yaw_, sin_yaw_;

  // The obstacle points bucketed in a uniform grid of cells as wide as the repulsion reach
  // (radius_m + influence_m), so a predicted position visits the points of its own and the 26
  // neighbouring cells instead of all of them: a point in any other cell is farther than the
  // reach on some axis and contributes nothing. The sum is the same as over all points, in a
  // fixed order (cell by cell, each cell in the setup's order). Non-finite points cannot be
  // bucketed; they are checked at every position (they make the cost non-finite on purpose).
  struct ObstacleGrid {
    Vec3 origin = Vec3::Zero();
    double cell_m = 1.0;
    int nx = 0, ny = 0, nz = 0;
    std::vector<int> cell_start;   // nx·ny·nz + 1 offsets into points (counting sort)
    std::vector<Vec3> points;      // finite points, sorted by cell
    std::vector<Vec3> unbucketed;  // non-finite points
  };
  ObstacleGrid grid_;
  bool bucket_obstacles_ = true;
  bool plain_evaluation_ = false;
};

class NmpcController : public Controller {
 public:
  NmpcController(const ControllerOptions& options, const vehicle::VehicleOptions& vehicle);
  ~NmpcController() override;
  NmpcController(const NmpcController&) = delete;
  NmpcController& operator=(const NmpcController&) = delete;

  std::string name() const override { return "nmpc"; }
  void Reset() override;

  /// The last accepted plan (inputs u_0..u_{N−1}, 3 per step) and the predicted states.
  const std::vector<double>& plan() const { return plan_; }
  std::vector<NmpcProblem::X> PredictedStates() const { return problem_.Rollout(plan_.data()); }
  const NmpcProblem& problem() const { return problem_; }
  /// The problem's plain evaluation (NmpcProblem::set_plain_evaluation), for the benchmark and
  /// the oracle test: the same solves, bit for bit, at the earlier cost.
  void set_plain_evaluation(bool on) { problem_.set_plain_evaluation(on); }
  /// Total objective evaluations over all solves.
  long long total_evaluations() const { return total_evaluations_; }

 protected:
  vehicle::Command DoCompute(const vehicle::State& state, const Reference& reference,
                             const std::vector<Vec3>& obstacles, double t_s) override;

 private:
  static double Objective(unsigned n, const double* x, double* grad, void* data);
  /// plan_ sampled at `offset` steps after its start (linear interpolation, last input held).
  std::array<double, 3> PlanAt(double offset_steps) const;

  ControllerOptions options_;
  NmpcProblem problem_;
  bool finite_difference_;    // options_.nmpc.gradient == "finite-difference"
  void* opt_ = nullptr;       // nlopt_opt (kept opaque so nlopt.h stays out of this header)
  std::vector<double> plan_;  // last valid plan
  double plan_t_s_ = 0.0;
  bool have_plan_ = false;
  std::array<double, 3> last_input_{kGravity, 0.0, 0.0};
  int evaluations_ = 0;
  long long total_evaluations_ = 0;
};

}  // namespace cb::control
