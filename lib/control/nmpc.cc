#include "control/nmpc.h"

#include <nlopt.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

#include "control/polyline.h"
#include "core/error.h"
#include "core/log.h"

namespace cb::control {

namespace {

constexpr int kNx = 8;

nlopt_algorithm AlgorithmOf(const std::string& name) {
  if (name == "lbfgs") return NLOPT_LD_LBFGS;
  if (name == "slsqp") return NLOPT_LD_SLSQP;
  if (name == "mma") return NLOPT_LD_MMA;
  throw InputError("", "controller.nmpc.algorithm", "expected one of lbfgs, slsqp, mma (got '" + name + "')");
}

/// The APF barrier u(x) = (1/x − 1/ρ)² for ε ≤ x < ρ, its linear continuation below ε, 0 beyond ρ;
/// returns u and writes du/dx.
double Barrier(double x, double rho, double eps, double* dudx) {
  if (x >= rho) {
    *dudx = 0.0;
    return 0.0;
  }
  const double xe = std::max(x, eps);
  const double a = 1.0 / xe - 1.0 / rho;
  const double u = a * a;
  const double du = -2.0 * a / (xe * xe);
  *dudx = du;
  return x >= eps ? u : u + du * (x - eps);
}

}  // namespace

// ------------------------------------------------------------------------------------------------
// NmpcProblem

NmpcProblem::NmpcProblem(const vehicle::VehicleOptions& vehicle, const NmpcOptions& nmpc, const ApfOptions& apf)
    : vehicle_(vehicle), options_(nmpc), apf_(apf) {
  const double h = options_.step_s;
  a_roll_ = std::exp(-h / vehicle_.roll_time_constant_s);
  a_pitch_ = std::exp(-h / vehicle_.pitch_time_constant_s);
  m_roll_ = vehicle_.roll_time_constant_s * (1.0 - a_roll_) / h;
  m_pitch_ = vehicle_.pitch_time_constant_s * (1.0 - a_pitch_) / h;
}

std::vector<double> NmpcProblem::LowerBounds() const {
  std::vector<double> lb(num_variables());
  for (int k = 0; k < horizon(); ++k) {
    lb[3 * k] = vehicle_.min_thrust_mps2;
    lb[3 * k + 1] = lb[3 * k + 2] = -vehicle_.max_tilt_rad;
  }
  return lb;
}

std::vector<double> NmpcProblem::UpperBounds() const {
  std::vector<double> ub(num_variables());
  for (int k = 0; k < horizon(); ++k) {
    ub[3 * k] = vehicle_.max_thrust_mps2;
    ub[3 * k + 1] = ub[3 * k + 2] = vehicle_.max_tilt_rad;
  }
  return ub;
}

std::vector<NmpcProblem::X> NmpcProblem::Rollout(const double* u) const {
  std::vector<X> xs(static_cast<size_t>(horizon()) + 1);
  if (plain_evaluation_) {
    RolloutPlain(u, xs.data());
  } else {
    std::vector<StepTrig> trig(static_cast<size_t>(horizon()));
    Forward(u, xs.data(), trig.data());
  }
  return xs;
}

void NmpcProblem::Forward(const double* u, X* xs, StepTrig* trig) const {
  const int N = horizon();
  const double h = options_.step_s;
  const double Kr = vehicle_.roll_gain, Kp = vehicle_.pitch_gain;
  const double D[3] = {vehicle_.drag_x_per_s, vehicle_.drag_y_per_s, vehicle_.drag_z_per_s};
  xs[0] = setup_.x0;
  for (int k = 0; k < N; ++k) {
    const X& x = xs[k];
    X& y = xs[k + 1];
    StepTrig& t = trig[k];
    const double T = u[3 * k], fr = u[3 * k + 1], tr = u[3 * k + 2];
    const double phib = Kr * fr + (x[6] - Kr * fr) * m_roll_;
    const double thb = Kp * tr + (x[7] - Kp * tr) * m_pitch_;
    t.sf = std::sin(phib);
    t.cf = std::cos(phib);
    t.st = std::sin(thb);
    t.ct = std::cos(thb);
    const double cy = cos_yaw_[static_cast<size_t>(k)], sy = sin_yaw_[static_cast<size_t>(k)];
    const double c0 = t.st * t.cf, c1 = -t.sf, c2 = t.ct * t.cf;
    const double w[3] = {cy * c0 - sy * c1, sy * c0 + cy * c1, c2};
    for (int i = 0; i < 3; ++i) {
      const double acc = T * w[i] - (i == 2 ? kGravity : 0.0) - D[i] * x[3 + i];
      y[i] = x[i] + h * x[3 + i] + 0.5 * h * h * acc;
      y[3 + i] = x[3 + i] + h * acc;
    }
    y[6] = a_roll_ * x[6] + (1.0 - a_roll_) * Kr * fr;
    y[7] = a_pitch_ * x[7] + (1.0 - a_pitch_) * Kp * tr;
  }
}

void NmpcProblem::Set(Setup setup) {
  setup_ = std::move(setup);
  assert(static_cast<int>(setup_.yaw.size()) == horizon());
  cos_yaw_.resize(setup_.yaw.size());
  sin_yaw_.resize(setup_.yaw.size());
  for (size_t k = 0; k < setup_.yaw.size(); ++k) {
    cos_yaw_[k] = std::cos(setup_.yaw[k]);
    sin_yaw_[k] = std::sin(setup_.yaw[k]);
  }
  ObstacleGrid& G = grid_;
  G.points.clear();
  G.unbucketed.clear();
  G.cell_start.clear();
  G.nx = G.ny = G.nz = 0;
  G.cell_m = vehicle_.radius_m + apf_.margin_m + apf_.influence_m;
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const Vec3& o : setup_.obstacles) {
    if (!o.allFinite()) {
      G.unbucketed.push_back(o);
      continue;
    }
    lo = lo.cwiseMin(o);
    hi = hi.cwiseMax(o);
  }
  if (!(lo.x() <= hi.x()) || !(G.cell_m > 0.0)) return;  // no finite point
  G.origin = lo;
  // Wider cells when the points are spread far (a test, a huge influence): at most ~65³ cells.
  G.cell_m = std::max(G.cell_m, (hi - lo).maxCoeff() / 64.0);
  if (!bucket_obstacles_) G.cell_m = std::numeric_limits<double>::max();  // one cell
  const Vec3 extent = (hi - lo) / G.cell_m;
  G.nx = static_cast<int>(std::floor(extent.x())) + 1;
  G.ny = static_cast<int>(std::floor(extent.y())) + 1;
  G.nz = static_cast<int>(std::floor(extent.z())) + 1;
  auto cell_of = [&](const Vec3& o) {
    const int ix = std::min(G.nx - 1, static_cast<int>(std::floor((o.x() - lo.x()) / G.cell_m)));
    const int iy = std::min(G.ny - 1, static_cast<int>(std::floor((o.y() - lo.y()) / G.cell_m)));
    const int iz = std::min(G.nz - 1, static_cast<int>(std::floor((o.z() - lo.z()) / G.cell_m)));
    return static_cast<size_t>((iz * G.ny + iy) * G.nx + ix);
  };
  const size_t cells = static_cast<size_t>(G.nx) * static_cast<size_t>(G.ny) * static_cast<size_t>(G.nz);
  G.cell_start.assign(cells + 1, 0);
  for (const Vec3& o : setup_.obstacles)
    if (o.allFinite()) ++G.cell_start[cell_of(o) + 1];
  for (size_t c = 0; c < cells; ++c) G.cell_start[c + 1] += G.cell_start[c];
  G.points.resize(static_cast<size_t>(G.cell_start[cells]));
  std::vector<int> fill(G.cell_start.begin(), G.cell_start.end() - 1);
  for (const Vec3& o : setup_.obstacles)
    if (o.allFinite()) G.points[static_cast<size_t>(fill[cell_of(o)]++)] = o;
}

// Input and input-rate penalties (the first rate against the last applied command); sets grad
// to their gradient when it is not null. Shared by both evaluations.
double NmpcProblem::InputPenalties(const double* u, double* grad) const {
  double J = 0.0;
  for (int k = 0; k < horizon(); ++k) {
    const double* uk = u + 3 * k;
    const double* up = k == 0 ? setup_.previous_input.data() : u + 3 * (k - 1);
    const double dT = uk[0] - kGravity;
    J += options_.thrust_weight * dT * dT + options_.tilt_weight * (uk[1] * uk[1] + uk[2] * uk[2]);
    const double r0 = uk[0] - up[0], r1 = uk[1] - up[1], r2 = uk[2] - up[2];
    J += options_.thrust_rate_weight * r0 * r0 + options_.tilt_rate_weight * (r1 * r1 + r2 * r2);
    if (grad) {
      grad[3 * k] = 2.0 * options_.thrust_weight * dT + 2.0 * options_.thrust_rate_weight * r0;
      grad[3 * k + 1] = 2.0 * options_.tilt_weight * uk[1] + 2.0 * options_.tilt_rate_weight * r1;
      grad[3 * k + 2] = 2.0 * options_.tilt_weight * uk[2] + 2.0 * options_.tilt_rate_weight * r2;
      if (k > 0) {
        grad[3 * (k - 1)] -= 2.0 * options_.thrust_rate_weight * r0;
        grad[3 * (k - 1) + 1] -= 2.0 * options_.tilt_rate_weight * r1;
        grad[3 * (k - 1) + 2] -= 2.0 * options_.tilt_rate_weight * r2;
      }
    }
  }
  return J;
}

double NmpcProblem::Cost(const double* u, double* grad) const {
  if (plain_evaluation_) return CostPlain(u, grad);
  const int N = horizon();
  const double h = options_.step_s;
  const double Kr = vehicle_.roll_gain, Kp = vehicle_.pitch_gain;
  const double D[3] = {vehicle_.drag_x_per_s, vehicle_.drag_y_per_s, vehicle_.drag_z_per_s};
  // The predicted states and the attitude sines and cosines of each step, from one forward pass,
  // on the stack for every horizon the options allow (no allocation per evaluation).
  std::array<X, kStackSteps + 1> xs_stack;
  std::array<StepTrig, kStackSteps> trig_stack;
  std::vector<X> xs_heap;
  std::vector<StepTrig> trig_heap;
  X* xs = xs_stack.data();
  StepTrig* trig = trig_stack.data();
  if (N > kStackSteps) {
    xs_heap.resize(static_cast<size_t>(N) + 1);
    trig_heap.resize(static_cast<size_t>(N));
    xs = xs_heap.data();
    trig = trig_heap.data();
  }
  Forward(u, xs, trig);
  const double vmax2 = setup_.max_speed_mps * setup_.max_speed_mps;
  const double r_hull = vehicle_.radius_m + apf_.margin_m, rho = apf_.influence_m, eps = apf_.epsilon_m;
  const double w_rep = apf_.repulsion_weight;
  constexpr double kAttractionSmoothing = 0.5;  // m: the cone is rounded within this distance
  // A point with squared distance above skip_d2 certainly has dist − r_hull ≥ ρ in floating point
  // (the relative margin 1e-9 dwarfs the rounding of the square root and the subtraction), so it
  // contributes nothing and its square root is skipped; every other point takes the exact test,
  // which decides as in CostPlain. NaN distances never compare greater and take the exact path.
  const double reach = r_hull + rho;
  const double skip_d2 = (r_hull >= 0.0 && rho > 0.0 && std::isfinite(reach))
                             ? (reach * (1.0 + 1e-9)) * (reach * (1.0 + 1e-9))
                             : std::numeric_limits<double>::infinity();

  // Stage cost at step k = 1..N; accumulates ∂/∂x_k into g (8 entries) when g is not null.
  auto stage = [&](int k, const X& x, double* g) {
    const double wk = (k == N) ? options_.terminal_factor : 1.0;
    double J = 0.0;
    const Vec3 p(x[0], x[1], x[2]), v(x[3], x[4], x[5]);
    const Vec3 ep = p - setup_.position_ref[k - 1], ev = v - setup_.velocity_ref[k - 1];
    J += wk * (options_.position_weight * ep.squaredNorm() + options_.velocity_weight * ev.squaredNorm());
    Vec3 gp = 2.0 * wk * options_.position_weight * ep;
    Vec3 gv = 2.0 * wk * options_.velocity_weight * ev;
    const double excess = v.squaredNorm() - vmax2;
    if (excess > 0.0) {
      J += options_.speed_limit_weight * excess * excess;
      gv += options_.speed_limit_weight * 4.0 * excess * v;
    }
    if (w_rep > 0.0) {
      auto repel = [&](const Vec3& o) {
        const Vec3 d = p - o;
        const double d2 = d.squaredNorm();
        if (d2 > skip_d2) return;
        const double dist = std::sqrt(d2);  // = d.norm()
        // NaN distances fall through to the barrier so a corrupt point shows in the cost.
        if (dist - r_hull >= rho) return;
        double du = 0.0;
        J += w_rep * Barrier(dist - r_hull, rho, eps, &du);
        if (dist > 1e-12) gp += (w_rep * du / dist) * d;
      };
      const ObstacleGrid& G = grid_;
      if (!p.allFinite()) {
        for (const Vec3& o : G.points) repel(o);  // a non-finite position: every point, visibly
      } else if (G.nx > 0) {
        // Cell range around p. The cell coordinate q is clamped to [−2, n + 1] first (p may be far
        // away): beyond it the range clamps below give the same (empty) cells. In that range
        // floor(q) is the truncation, less one when that rounded up (no libm call).
        int lo[3], hi[3];
        const int n[3] = {G.nx, G.ny, G.nz};
        bool inside = true;
        for (int a = 0; a < 3; ++a) {
          const double q = std::clamp((p[a] - G.origin[a]) / G.cell_m, -2.0, n[a] + 1.0);
          const int qi = static_cast<int>(q);
          const double c = static_cast<double>(qi - (qi > q ? 1 : 0));
          lo[a] = static_cast<int>(std::clamp(c - 1.0, 0.0, static_cast<double>(n[a])));
          hi[a] = static_cast<int>(std::clamp(c + 1.0, -1.0, static_cast<double>(n[a] - 1)));
          inside = inside && lo[a] <= hi[a];
        }
        if (inside)
          for (int z = lo[2]; z <= hi[2]; ++z)
            for (int y = lo[1]; y <= hi[1]; ++y) {
              const int row = (z * G.ny + y) * G.nx;
              const Vec3* first = G.points.data() + G.cell_start[static_cast<size_t>(row + lo[0])];
              const Vec3* last = G.points.data() + G.cell_start[static_cast<size_t>(row + hi[0] + 1)];
              for (const Vec3* o = first; o != last; ++o) repel(*o);
            }
      }
      for (const Vec3& o : G.unbucketed) repel(o);
    }
    if (k == N && apf_.attraction_weight > 0.0) {
      const Vec3 e = p - setup_.attractor;
      const double n = std::sqrt(e.squaredNorm() + kAttractionSmoothing * kAttractionSmoothing);
      J += apf_.attraction_weight * (n - kAttractionSmoothing);
      gp += (apf_.attraction_weight / n) * e;
    }
    if (g) {
      for (int i = 0; i < 3; ++i) {
        g[i] += gp[i];
        g[3 + i] += gv[i];
      }
    }
    return J;
  };

  double J = InputPenalties(u, grad);
  if (!grad) {
    for (int k = 1; k <= N; ++k) J += stage(k, xs[k], nullptr);
    return J;
  }

  // Adjoint sweep: lam = ∂J/∂x_{k+1}, carried back through step k, with the forward pass's trig.
  double lam[kNx] = {0};
  J += stage(N, xs[N], lam);
  for (int k = N - 1; k >= 0; --k) {
    const double T = u[3 * k];
    const double sf = trig[k].sf, cf = trig[k].cf, st = trig[k].st, ct = trig[k].ct;
    const double cy = cos_yaw_[static_cast<size_t>(k)], sy = sin_yaw_[static_cast<size_t>(k)];
    const double c0 = st * cf, c1 = -sf, c2 = ct * cf;
    const double w[3] = {cy * c0 - sy * c1, sy * c0 + cy * c1, c2};
    const double dc0 = -st * sf, dc1 = -cf, dc2 = -ct * sf;  // ∂c/∂φ̄
    const double dw[3] = {cy * dc0 - sy * dc1, sy * dc0 + cy * dc1, dc2};
    const double ec0 = ct * cf, ec2 = -st * cf;  // ∂c/∂θ̄ (∂c1/∂θ̄ = 0)
    const double ew[3] = {cy * ec0, sy * ec0, ec2};
    double gacc[3], gT = 0.0, gphib = 0.0, gthb = 0.0;
    double prev[kNx];
    for (int i = 0; i < 3; ++i) {
      gacc[i] = 0.5 * h * h * lam[i] + h * lam[3 + i];
      gT += gacc[i] * w[i];
      gphib += gacc[i] * dw[i];
      gthb += gacc[i] * ew[i];
      prev[i] = lam[i];
      prev[3 + i] = lam[3 + i] + h * lam[i] - D[i] * gacc[i];
    }
    gphib *= T;
    gthb *= T;
    prev[6] = a_roll_ * lam[6] + m_roll_ * gphib;
    prev[7] = a_pitch_ * lam[7] + m_pitch_ * gthb;
    grad[3 * k] += gT;
    grad[3 * k + 1] += (1.0 - a_roll_) * Kr * lam[6] + Kr * (1.0 - m_roll_) * gphib;
    grad[3 * k + 2] += (1.0 - a_pitch_) * Kp * lam[7] + Kp * (1.0 - m_pitch_) * gthb;
    std::copy(prev, prev + kNx, lam);
    if (k >= 1) J += stage(k, xs[k], lam);
  }
  return J;
}

// The plain evaluation (a heap-allocated rollout per evaluation, every sine and cosine recomputed
// in the adjoint sweep, a square root per visited obstacle point): the plain alternative for the
// benchmark and the bit-identity oracle test.
void NmpcProblem::RolloutPlain(const double* u, X* xs) const {
  const int N = horizon();
  const double h = options_.step_s;
  const double Kr = vehicle_.roll_gain, Kp = vehicle_.pitch_gain;
  const double D[3] = {vehicle_.drag_x_per_s, vehicle_.drag_y_per_s, vehicle_.drag_z_per_s};
  xs[0] = setup_.x0;
  for (int k = 0; k < N; ++k) {
    const X& x = xs[k];
    X& y = xs[k + 1];
    const double T = u[3 * k], fr = u[3 * k + 1], tr = u[3 * k + 2];
    const double phib = Kr * fr + (x[6] - Kr * fr) * m_roll_;
    const double thb = Kp * tr + (x[7] - Kp * tr) * m_pitch_;
    const double sf = std::sin(phib), cf = std::cos(phib), st = std::sin(thb), ct = std::cos(thb);
    const double cy = std::cos(setup_.yaw[k]), sy = std::sin(setup_.yaw[k]);
    const double c0 = st * cf, c1 = -sf, c2 = ct * cf;
    const double w[3] = {cy * c0 - sy * c1, sy * c0 + cy * c1, c2};
    for (int i = 0; i < 3; ++i) {
      const double acc = T * w[i] - (i == 2 ? kGravity : 0.0) - D[i] * x[3 + i];
      y[i] = x[i] + h * x[3 + i] + 0.5 * h * h * acc;
      y[3 + i] = x[3 + i] + h * acc;
    }
    y[6] = a_roll_ * x[6] + (1.0 - a_roll_) * Kr * fr;
    y[7] = a_pitch_ * x[7] + (1.0 - a_pitch_) * Kp * tr;
  }
}

double NmpcProblem::CostPlain(const double* u, double* grad) const {
  const int N = horizon();
  const double h = options_.step_s;
  const double Kr = vehicle_.roll_gain, Kp = vehicle_.pitch_gain;
  const double D[3] = {vehicle_.drag_x_per_s, vehicle_.drag_y_per_s, vehicle_.drag_z_per_s};
  std::vector<X> xs(static_cast<size_t>(N) + 1);
  RolloutPlain(u, xs.data());
  const double vmax2 = setup_.max_speed_mps * setup_.max_speed_mps;
  const double r_hull = vehicle_.radius_m + apf_.margin_m, rho = apf_.influence_m, eps = apf_.epsilon_m;
  const double w_rep = apf_.repulsion_weight;
  constexpr double kAttractionSmoothing = 0.5;  // m: the cone is rounded within this distance

  // Stage cost at step k = 1..N; accumulates ∂/∂x_k into g (8 entries) when g is not null.
  auto stage = [&](int k, const X& x, double* g) {
    const double wk = (k == N) ? options_.terminal_factor : 1.0;
    double J = 0.0;
    const Vec3 p(x[0], x[1], x[2]), v(x[3], x[4], x[5]);
    const Vec3 ep = p - setup_.position_ref[k - 1], ev = v - setup_.velocity_ref[k - 1];
    J += wk * (options_.position_weight * ep.squaredNorm() + options_.velocity_weight * ev.squaredNorm());
    Vec3 gp = 2.0 * wk * options_.position_weight * ep;
    Vec3 gv = 2.0 * wk * options_.velocity_weight * ev;
    const double excess = v.squaredNorm() - vmax2;
    if (excess > 0.0) {
      J += options_.speed_limit_weight * excess * excess;
      gv += options_.speed_limit_weight * 4.0 * excess * v;
    }
    if (w_rep > 0.0) {
      auto repel = [&](const Vec3& o) {
        const Vec3 d = p - o;
        const double dist = d.norm();
        // NaN distances fall through to the barrier so a corrupt point shows in the cost.
        if (dist - r_hull >= rho) return;
        double du = 0.0;
        J += w_rep * Barrier(dist - r_hull, rho, eps, &du);
        if (dist > 1e-12) gp += (w_rep * du / dist) * d;
      };
      const ObstacleGrid& G = grid_;
      if (!p.allFinite()) {
        for (const Vec3& o : G.points) repel(o);  // a non-finite position: every point, visibly
      } else if (G.nx > 0) {
        // Cell range around p, clamped in double before the conversion (p may be far away).
        int lo[3], hi[3];
        const int n[3] = {G.nx, G.ny, G.nz};
        bool inside = true;
        for (int a = 0; a < 3; ++a) {
          const double c = std::floor((p[a] - G.origin[a]) / G.cell_m);
          lo[a] = static_cast<int>(std::clamp(c - 1.0, 0.0, static_cast<double>(n[a])));
          hi[a] = static_cast<int>(std::clamp(c + 1.0, -1.0, static_cast<double>(n[a] - 1)));
          inside = inside && lo[a] <= hi[a];
        }
        if (inside)
          for (int z = lo[2]; z <= hi[2]; ++z)
            for (int y = lo[1]; y <= hi[1]; ++y) {
              const int row = (z * G.ny + y) * G.nx;
              const int first = G.cell_start[static_cast<size_t>(row + lo[0])];
              const int last = G.cell_start[static_cast<size_t>(row + hi[0] + 1)];
              for (int i = first; i < last; ++i) repel(G.points[static_cast<size_t>(i)]);
            }
      }
      for (const Vec3& o : G.unbucketed) repel(o);
    }
    if (k == N && apf_.attraction_weight > 0.0) {
      const Vec3 e = p - setup_.attractor;
      const double n = std::sqrt(e.squaredNorm() + kAttractionSmoothing * kAttractionSmoothing);
      J += apf_.attraction_weight * (n - kAttractionSmoothing);
      gp += (apf_.attraction_weight / n) * e;
    }
    if (g) {
      for (int i = 0; i < 3; ++i) {
        g[i] += gp[i];
        g[3 + i] += gv[i];
      }
    }
    return J;
  };

  double J = InputPenalties(u, grad);
  if (!grad) {
    for (int k = 1; k <= N; ++k) J += stage(k, xs[k], nullptr);
    return J;
  }

  // Adjoint sweep: lam = ∂J/∂x_{k+1}, carried back through step k.
  double lam[kNx] = {0};
  J += stage(N, xs[N], lam);
  for (int k = N - 1; k >= 0; --k) {
    const X& x = xs[k];
    const double T = u[3 * k], fr = u[3 * k + 1], tr = u[3 * k + 2];
    const double phib = Kr * fr + (x[6] - Kr * fr) * m_roll_;
    const double thb = Kp * tr + (x[7] - Kp * tr) * m_pitch_;
    const double sf = std::sin(phib), cf = std::cos(phib), st = std::sin(thb), ct = std::cos(thb);
    const double cy = std::cos(setup_.yaw[k]), sy = std::sin(setup_.yaw[k]);
    const double c0 = st * cf, c1 = -sf, c2 = ct * cf;
    const double w[3] = {cy * c0 - sy * c1, sy * c0 + cy * c1, c2};
    const double dc0 = -st * sf, dc1 = -cf, dc2 = -ct * sf;  // ∂c/∂φ̄
    const double dw[3] = {cy * dc0 - sy * dc1, sy * dc0 + cy * dc1, dc2};
    const double ec0 = ct * cf, ec2 = -st * cf;  // ∂c/∂θ̄ (∂c1/∂θ̄ = 0)
    const double ew[3] = {cy * ec0, sy * ec0, ec2};
    double gacc[3], gT = 0.0, gphib = 0.0, gthb = 0.0;
    double prev[kNx];
    for (int i = 0; i < 3; ++i) {
      gacc[i] = 0.5 * h * h * lam[i] + h * lam[3 + i];
      gT += gacc[i] * w[i];
      gphib += gacc[i] * dw[i];
      gthb += gacc[i] * ew[i];
      prev[i] = lam[i];
      prev[3 + i] = lam[3 + i] + h * lam[i] - D[i] * gacc[i];
    }
    gphib *= T;
    gthb *= T;
    prev[6] = a_roll_ * lam[6] + m_roll_ * gphib;
    prev[7] = a_pitch_ * lam[7] + m_pitch_ * gthb;
    grad[3 * k] += gT;
    grad[3 * k + 1] += (1.0 - a_roll_) * Kr * lam[6] + Kr * (1.0 - m_roll_) * gphib;
    grad[3 * k + 2] += (1.0 - a_pitch_) * Kp * lam[7] + Kp * (1.0 - m_pitch_) * gthb;
    std::copy(prev, prev + kNx, lam);
    if (k >= 1) J += stage(k, xs[k], lam);
  }
  return J;
}

double NmpcProblem::CostWithFiniteDifferences(const double* u, double* grad, double step) const {
  const double J = Cost(u, nullptr);
  if (!grad) return J;
  std::vector<double> w(u, u + num_variables());
  for (int i = 0; i < num_variables(); ++i) {
    const double keep = w[i];
    w[i] = keep + step;
    const double jp = Cost(w.data(), nullptr);
    w[i] = keep - step;
    const double jm = Cost(w.data(), nullptr);
    w[i] = keep;
    grad[i] = (jp - jm) / (2.0 * step);
  }
  return J;
}

// ------------------------------------------------------------------------------------------------
// NmpcController

NmpcController::NmpcController(const ControllerOptions& options, const vehicle::VehicleOptions& vehicle)
    : Controller(vehicle),
      options_(options),
      problem_(vehicle, options.nmpc, options.apf),
      finite_difference_(options.nmpc.gradient == "finite-difference") {
  const int n = problem_.num_variables();
  nlopt_opt opt = nlopt_create(AlgorithmOf(options_.nmpc.algorithm), static_cast<unsigned>(n));
  if (!opt) throw InputError("", "controller.nmpc.algorithm", "NLopt could not create the solver");
  opt_ = opt;
  const std::vector<double> lb = problem_.LowerBounds(), ub = problem_.UpperBounds();
  nlopt_set_lower_bounds(opt, lb.data());
  nlopt_set_upper_bounds(opt, ub.data());
  nlopt_set_min_objective(opt, &NmpcController::Objective, this);
  nlopt_set_maxeval(opt, options_.nmpc.max_iterations);
  nlopt_set_ftol_rel(opt, options_.nmpc.relative_tolerance);
  if (options_.nmpc.lbfgs_memory > 0) nlopt_set_vector_storage(opt, static_cast<unsigned>(options_.nmpc.lbfgs_memory));
  if (options_.nmpc.max_time_s > 0.0) nlopt_set_maxtime(opt, options_.nmpc.max_time_s);
  Reset();
}

NmpcController::~NmpcController() { nlopt_destroy(static_cast<nlopt_opt>(opt_)); }

void NmpcController::Reset() {
  plan_.assign(problem_.num_variables(), 0.0);
  for (int k = 0; k < problem_.horizon(); ++k) plan_[3 * k] = kGravity;
  have_plan_ = false;
  plan_t_s_ = 0.0;
  last_input_ = {kGravity, 0.0, 0.0};
}

double NmpcController::Objective(unsigned /*n*/, const double* x, double* grad, void* data) {
  auto* self = static_cast<NmpcController*>(data);
  ++self->evaluations_;
  if (grad && self->finite_difference_) return self->problem_.CostWithFiniteDifferences(x, grad);
  return self->problem_.Cost(x, grad);
}

std::array<double, 3> NmpcController::PlanAt(double offset) const {
  const int N = problem_.horizon();
  offset = std::max(0.0, offset);
  const int i0 = std::min(static_cast<int>(std::floor(offset)), N - 1);
  const int i1 = std::min(i0 + 1, N - 1);
  const double f = std::min(offset - i0, 1.0);
  std::array<double, 3> out;
  for (int j = 0; j < 3; ++j) out[j] = (1.0 - f) * plan_[3 * i0 + j] + f * plan_[3 * i1 + j];
  return out;
}

vehicle::Command NmpcController::DoCompute(const vehicle::State& s, const Reference& reference,
                                           const std::vector<Vec3>& obstacles, double t_s) {
  const NmpcOptions& o = options_.nmpc;
  const int N = problem_.horizon();
  const double h = o.step_s;
  const double vmax = SpeedLimit(reference);
  const Polyline path(PathOrHold(s, reference));

  // Reference riding the path from the vehicle's projection, at the speed limit, braking near the end.
  NmpcProblem::Setup setup;
  setup.x0 = {s.p.x(), s.p.y(), s.p.z(), s.v.x(), s.v.y(), s.v.z(), s.roll, s.pitch};
  setup.max_speed_mps = vmax;
  double arc = path.Project(s.p);
  const double L = path.length_m();
  auto speed_at = [&](double a) { return std::min(vmax, std::sqrt(2.0 * o.brake_accel_mps2 * std::max(0.0, L - a))); };
  for (int k = 1; k <= N; ++k) {
    arc = std::min(L, arc + h * speed_at(arc));
    setup.position_ref.push_back(path.PointAt(arc));
    setup.velocity_ref.push_back(path.TangentAt(arc) * speed_at(arc));
  }
  setup.attractor = path.points()[path.NextVertex(arc)];

  // Heading: the yaw-rate command now, and the predicted yaw during each step (data for the rollout).
  double target_yaw = s.yaw;
  const double yaw_rate = YawRate(options_.yaw, s, reference, &target_yaw);
  double psi = s.yaw;
  for (int k = 0; k < N; ++k) {
    const double r = std::clamp(options_.yaw.gain_per_s * WrapAngle(target_yaw - psi), -vehicle_.max_yaw_rate_rad_s,
                                vehicle_.max_yaw_rate_rad_s);
    setup.yaw.push_back(std::isfinite(psi + 0.5 * h * r) ? psi + 0.5 * h * r : 0.0);
    psi += h * (std::isfinite(r) ? r : 0.0);
  }

  // Obstacle points that the horizon can reach; the nearest max_points of them. Non-finite points
  // are kept on purpose: a NaN from perception makes the solve fail visibly (fallback counted)
  // instead of being silently ignored.
  const double reach = vmax * N * h + vehicle_.radius_m + options_.apf.margin_m + options_.apf.influence_m + 0.5;
  std::vector<std::pair<double, Vec3>> near;
  for (const Vec3& q : obstacles) {
    const double d2 = (q - s.p).squaredNorm();
    if (!(d2 > reach * reach)) near.emplace_back(std::isfinite(d2) ? d2 : -1.0, q);
  }
  const size_t cap = static_cast<size_t>(options_.apf.max_points);
  if (near.size() > cap) {
    std::nth_element(near.begin(), near.begin() + static_cast<std::ptrdiff_t>(cap), near.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    near.resize(cap);
  }
  for (const auto& [d2, q] : near) setup.obstacles.push_back(q);
  stats_.obstacle_points = static_cast<int>(setup.obstacles.size());
  setup.previous_input = last_input_;
  problem_.Set(std::move(setup));

  // Warm start: the last plan shifted to now; hover inputs when there is none.
  const double offset = have_plan_ ? (t_s - plan_t_s_) / h : 0.0;
  std::vector<double> u(problem_.num_variables());
  for (int k = 0; k < N; ++k) {
    const std::array<double, 3> w = have_plan_ ? PlanAt(offset + k) : std::array<double, 3>{kGravity, 0, 0};
    for (int j = 0; j < 3; ++j) u[3 * k + j] = w[j];
  }
  const std::vector<double> lb = problem_.LowerBounds(), ub = problem_.UpperBounds();
  for (size_t i = 0; i < u.size(); ++i) u[i] = std::isfinite(u[i]) ? std::clamp(u[i], lb[i], ub[i]) : lb[i];
  const std::vector<double> warm = u;

  evaluations_ = 0;
  double cost = std::numeric_limits<double>::quiet_NaN();
  const nlopt_result r = nlopt_optimize(static_cast<nlopt_opt>(opt_), u.data(), &cost);
  total_evaluations_ += evaluations_;
  stats_.evaluations = evaluations_;
  stats_.status = static_cast<int>(r);
  stats_.cost = cost;

  bool ok = std::isfinite(cost) && std::all_of(u.begin(), u.end(), [](double x) { return std::isfinite(x); });
  if (ok && r < 0) {
    // L-BFGS often stops "roundoff-limited" at a converged point: accept it when it improved.
    ok = (r == NLOPT_ROUNDOFF_LIMITED) && cost <= problem_.Cost(warm.data(), nullptr);
  }

  vehicle::Command c;
  if (ok) {
    for (size_t i = 0; i < u.size(); ++i) u[i] = std::clamp(u[i], lb[i], ub[i]);
    plan_ = u;
    plan_t_s_ = t_s;
    have_plan_ = true;
    c.thrust_mps2 = u[0];
    c.roll_ref_rad = u[1];
    c.pitch_ref_rad = u[2];
  } else {
    stats_.fallback = true;
    const bool plan_left = have_plan_ && offset < N - 1 && std::isfinite(offset);
    if (plan_left) {
      const std::array<double, 3> w = PlanAt(offset);
      c.thrust_mps2 = w[0];
      c.roll_ref_rad = w[1];
      c.pitch_ref_rad = w[2];
    } else {
      c = vehicle::Command::Hover();
    }
    if (fallbacks() == 0 || (fallbacks() + 1) % 100 == 0)
      CB_WARN("nmpc: solve failed (NLopt status " << static_cast<int>(r) << ", cost " << cost << ") at t=" << t_s
                                                  << " s; fallback to " << (plan_left ? "the last valid plan" : "hover")
                                                  << " (fallback #" << fallbacks() + 1 << ")");
  }
  last_input_ = {c.thrust_mps2, c.roll_ref_rad, c.pitch_ref_rad};
  c.yaw_rate_ref_rad_s = yaw_rate;
  return c;
}

}  // namespace cb::control
