#include "control/nmpc.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "closed_loop.h"

namespace cb::control {
namespace {

using testing::Fly;
using testing::Overshoot;

ControllerOptions Nmpc() {
  ControllerOptions o;
  o.name = "nmpc";
  return o;
}

NmpcProblem::Setup RandomSetup(const NmpcOptions& o, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  NmpcProblem::Setup s;
  s.x0 = {0.1, -0.2, 1.0, 0.8 * u(rng), 0.5 * u(rng), 0.2 * u(rng), 0.1 * u(rng), 0.1 * u(rng)};
  for (int k = 0; k < o.horizon_steps; ++k) {
    s.position_ref.emplace_back(0.15 * (k + 1), 0.05 * k, 1.0 + 0.01 * k);
    s.velocity_ref.emplace_back(1.5, 0.1, 0.0);
    s.yaw.push_back(0.3 + 0.02 * k);
  }
  s.attractor = Vec3(5, 1, 1);
  s.max_speed_mps = 1.0;  // low so the soft speed limit is active
  s.previous_input = {10.0, 0.05, -0.05};
  // Obstacle points ahead and around, some within the influence radius and some in the linear
  // barrier zone.
  for (int i = 0; i < 30; ++i) s.obstacles.emplace_back(1.5 + u(rng), 0.8 * u(rng), 1.0 + 0.5 * u(rng));
  return s;
}

TEST(NmpcProblem, ExactGradientMatchesFiniteDifferences) {
  vehicle::VehicleOptions vo;
  ControllerOptions co = Nmpc();
  NmpcProblem problem(vo, co.nmpc, co.apf);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  for (int trial = 0; trial < 5; ++trial) {
    problem.Set(RandomSetup(co.nmpc, rng));
    std::vector<double> u(problem.num_variables());
    for (int k = 0; k < problem.horizon(); ++k) {
      u[3 * k] = kGravity + 3.0 * uni(rng);
      u[3 * k + 1] = 0.3 * uni(rng);
      u[3 * k + 2] = 0.3 * uni(rng);
    }
    std::vector<double> g(u.size()), gfd(u.size());
    const double J = problem.Cost(u.data(), g.data());
    const double Jfd = problem.CostWithFiniteDifferences(u.data(), gfd.data(), 1e-6);
    EXPECT_NEAR(J, Jfd, 1e-9 * std::abs(J));
    EXPECT_NEAR(J, problem.Cost(u.data(), nullptr), 1e-9 * std::abs(J));
    double gnorm = 0.0;
    for (double x : gfd) gnorm = std::max(gnorm, std::abs(x));
    for (size_t i = 0; i < u.size(); ++i)
      ASSERT_NEAR(g[i], gfd[i], 1e-5 * gnorm + 1e-6) << "trial " << trial << " variable " << i;
  }
}

// The repulsion term (bucketed obstacle grid inside the problem) against a brute-force sum over
// every obstacle point and every predicted position: cost(w_rep) − cost(0) = w_rep Σ_k Σ_o u(x),
// with u the barrier written out here, for clouds from tight (one cell) to spread over many cells
// and a point far outside the horizon.
// With apf.margin_m the hull distances are measured from radius + margin (a second pass).
TEST(NmpcProblem, RepulsionEqualsBruteForceSumOverAllPoints) {
  for (const double margin : {0.0, 0.15}) {
    SCOPED_TRACE("margin_m " + std::to_string(margin));
    vehicle::VehicleOptions vo;
    ControllerOptions co = Nmpc();
    co.apf.margin_m = margin;
    ControllerOptions off = co;
    off.apf.repulsion_weight = 0.0;
    NmpcProblem with(vo, co.nmpc, co.apf), without(vo, off.nmpc, off.apf), plain(vo, co.nmpc, co.apf);
    plain.set_bucket_obstacles(false);
    const double r = vo.radius_m + margin, rho = co.apf.influence_m, eps = co.apf.epsilon_m,
                 w = co.apf.repulsion_weight;
    auto barrier = [&](double x) {
      if (x >= rho) return 0.0;
      const double xe = std::max(x, eps);
      const double a = 1.0 / xe - 1.0 / rho;
      return x >= eps ? a * a : a * a + (-2.0 * a / (xe * xe)) * (x - eps);
    };
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> uni(-1.0, 1.0);
    for (double spread : {0.3, 2.0, 6.0, 20.0}) {
      NmpcProblem::Setup s = RandomSetup(co.nmpc, rng);
      s.obstacles.clear();
      for (int i = 0; i < 400; ++i)
        s.obstacles.emplace_back(1.5 + spread * uni(rng), spread * uni(rng), 1.0 + 0.5 * spread * uni(rng));
      s.obstacles.emplace_back(500.0, -300.0, 40.0);
      with.Set(s);
      without.Set(s);
      plain.Set(s);
      std::vector<double> u(with.num_variables());
      for (int k = 0; k < with.horizon(); ++k) {
        u[3 * k] = kGravity + 2.0 * uni(rng);
        u[3 * k + 1] = 0.2 * uni(rng);
        u[3 * k + 2] = 0.2 * uni(rng);
      }
      const auto xs = with.Rollout(u.data());
      double brute = 0.0;
      size_t active = 0;
      for (int k = 1; k <= with.horizon(); ++k)
        for (const Vec3& o : s.obstacles) {
          const double x = (Vec3(xs[k][0], xs[k][1], xs[k][2]) - o).norm() - r;
          brute += barrier(x);
          active += x < rho;
        }
      const double diff = with.Cost(u.data(), nullptr) - without.Cost(u.data(), nullptr);
      EXPECT_NEAR(diff, w * brute, 1e-9 * std::max(1.0, w * brute)) << "spread " << spread;
      // And the gradient equals the one over every point in one cell.
      std::vector<double> g(u.size()), gp(u.size());
      const double Jb = with.Cost(u.data(), g.data()), Jp = plain.Cost(u.data(), gp.data());
      EXPECT_NEAR(Jb, Jp, 1e-9 * std::abs(Jp));
      for (size_t i = 0; i < g.size(); ++i) EXPECT_NEAR(g[i], gp[i], 1e-9 * (1.0 + std::abs(gp[i])));
      if (spread <= 6.0) {
        EXPECT_GT(active, 0u) << "spread " << spread;  // the case is not vacuous
      }
    }
  }
}

// The prediction model against the simulator: the NMPC rollout and the vehicle's 100 Hz RK4 agree
// to a few centimetres over the 2 s horizon under varying inputs at constant yaw.
TEST(NmpcProblem, RolloutAgreesWithTheVehicleModel) {
  vehicle::VehicleOptions vo;
  ControllerOptions co = Nmpc();
  NmpcProblem problem(vo, co.nmpc, co.apf);
  std::mt19937 rng(5);
  NmpcProblem::Setup s = RandomSetup(co.nmpc, rng);
  for (auto& y : s.yaw) y = 0.3;
  problem.Set(s);
  std::vector<double> u(problem.num_variables());
  for (int k = 0; k < problem.horizon(); ++k) {
    u[3 * k] = kGravity + std::sin(0.3 * k);
    u[3 * k + 1] = 0.2 * std::cos(0.2 * k);
    u[3 * k + 2] = 0.25 * std::sin(0.25 * k + 1);
  }
  const auto xs = problem.Rollout(u.data());
  vehicle::State st;
  st.p = Vec3(s.x0[0], s.x0[1], s.x0[2]);
  st.v = Vec3(s.x0[3], s.x0[4], s.x0[5]);
  st.roll = s.x0[6];
  st.pitch = s.x0[7];
  st.yaw = 0.3;
  vehicle::Quadrotor q(vo, st);
  for (int k = 0; k < problem.horizon(); ++k) {
    q.Step({u[3 * k], u[3 * k + 1], u[3 * k + 2], 0.0}, co.nmpc.step_s);
    const auto& x = xs[k + 1];
    ASSERT_NEAR(x[6], q.state().roll, 1e-9);  // the attitude discretisation is exact
    ASSERT_NEAR(x[7], q.state().pitch, 1e-9);
    ASSERT_LT((Vec3(x[0], x[1], x[2]) - q.state().p).norm(), 0.05) << "step " << k;
    ASSERT_LT((Vec3(x[3], x[4], x[5]) - q.state().v).norm(), 0.05) << "step " << k;
  }
}

void ExpectWithinBounds(const std::vector<vehicle::Command>& cmds, const vehicle::VehicleOptions& vo) {
  for (const auto& c : cmds) {
    ASSERT_GE(c.thrust_mps2, vo.min_thrust_mps2);
    ASSERT_LE(c.thrust_mps2, vo.max_thrust_mps2);
    ASSERT_LE(std::abs(c.roll_ref_rad), vo.max_tilt_rad);
    ASSERT_LE(std::abs(c.pitch_ref_rad), vo.max_tilt_rad);
    ASSERT_LE(std::abs(c.yaw_rate_ref_rad_s), vo.max_yaw_rate_rad_s);
  }
}

TEST(NmpcController, ReachesGoalInFreeSpaceWithSmallOvershoot) {
  vehicle::VehicleOptions vo;
  auto c = MakeController(Nmpc(), vo);
  vehicle::State s;
  s.p = Vec3(0, 0, 1);
  const Vec3 goal(10, 2, 2);
  Reference ref;
  ref.path = {s.p, goal};
  const auto f = Fly(*c, vo, s, ref, {}, 25.0);
  EXPECT_LT((f.states.back().p - goal).norm(), 0.1);
  EXPECT_LT(f.states.back().v.norm(), 0.05);
  // Stated bound: overshoot along the direction of travel under 0.2 m.
  EXPECT_LT(Overshoot(f, s.p, goal), 0.2);
  EXPECT_LE(f.max_speed, vo.max_speed_mps * 1.05);
  EXPECT_EQ(c->fallbacks(), 0);
  ExpectWithinBounds(f.commands, vo);
  EXPECT_GT(c->actuation_effort(), 0.0);
}

TEST(NmpcController, HoldsHover) {
  vehicle::VehicleOptions vo;
  auto c = MakeController(Nmpc(), vo);
  vehicle::State s;
  s.p = Vec3(1, 2, 1.5);
  s.yaw = 0.4;
  Reference ref;
  ref.path = {s.p};
  const auto f = Fly(*c, vo, s, ref, {}, 10.0);
  for (const auto& st : f.states) ASSERT_LT((st.p - s.p).norm(), 0.01);
  EXPECT_NEAR(f.states.back().yaw, 0.4, 1e-9);  // no direction of travel: heading kept
  EXPECT_EQ(c->yaw_effort(), 0.0);
  EXPECT_EQ(c->fallbacks(), 0);
}

TEST(NmpcController, FliesPastAPillarWithClearance) {
  vehicle::VehicleOptions vo;
  auto c = MakeController(Nmpc(), vo);
  vehicle::State s;
  s.p = Vec3(0, 0, 1.5);
  const Vec3 goal(12, 0, 1.5);
  Reference ref;
  ref.path = {s.p, goal};
  // A thin vertical pillar (points every 0.1 m from the floor to 3 m) 5 cm off the straight path:
  // the vehicle would hit it head on.
  const Vec3 pillar(6.0, 0.05, 0.0);
  std::vector<Vec3> obstacles;
  for (int i = 0; i <= 30; ++i) obstacles.push_back(pillar + Vec3(0, 0, 0.1 * i));
  const auto f = Fly(*c, vo, s, ref, obstacles, 30.0);
  double min_clearance = 1e9;
  for (const auto& st : f.states) min_clearance = std::min(min_clearance, (st.p - pillar).head<2>().norm());
  EXPECT_GT(min_clearance, vo.radius_m);
  EXPECT_LT((f.states.back().p - goal).norm(), 0.2);
  ExpectWithinBounds(f.commands, vo);
  EXPECT_EQ(c->fallbacks(), 0);
  RecordProperty("min_clearance_m", std::to_string(min_clearance));
}

// apf.margin_m keeps more room: the same pillar flight passes it wider with a 0.2 m margin.
TEST(NmpcController, MarginWidensTheClearanceAtThePillar) {
  vehicle::VehicleOptions vo;
  const Vec3 goal(12, 0, 1.5), pillar(6.0, 0.05, 0.0);
  std::vector<Vec3> obstacles;
  for (int i = 0; i <= 30; ++i) obstacles.push_back(pillar + Vec3(0, 0, 0.1 * i));
  auto clearance = [&](double margin) {
    ControllerOptions co = Nmpc();
    co.apf.margin_m = margin;
    auto c = MakeController(co, vo);
    vehicle::State s;
    s.p = Vec3(0, 0, 1.5);
    Reference ref;
    ref.path = {s.p, goal};
    const auto f = Fly(*c, vo, s, ref, obstacles, 30.0);
    double min_clearance = 1e9;
    for (const auto& st : f.states) min_clearance = std::min(min_clearance, (st.p - pillar).head<2>().norm());
    EXPECT_LT((f.states.back().p - goal).norm(), 0.2) << "margin " << margin;
    EXPECT_EQ(c->fallbacks(), 0) << "margin " << margin;
    return min_clearance;
  };
  const double without = clearance(0.0), with = clearance(0.2);
  EXPECT_GT(with, without);
  EXPECT_GT(with, vo.radius_m);
  RecordProperty("min_clearance_m_margin0", std::to_string(without));
  RecordProperty("min_clearance_m_margin02", std::to_string(with));
}

TEST(NmpcController, PlanStaysWithinInputBounds) {
  vehicle::VehicleOptions vo;
  vo.max_tilt_rad = 0.2;  // tight, so the bounds are active on an aggressive reference
  ControllerOptions co = Nmpc();
  NmpcController c(co, vo);
  vehicle::State s;
  s.p = Vec3(0, 0, 1);
  Reference ref;
  ref.path = {s.p, Vec3(0, 20, 6)};
  ref.max_speed_mps = 3.0;
  vo.max_speed_mps = 3.0;
  bool at_bound = false;
  vehicle::Quadrotor q(vo, s);
  for (int i = 0; i < 60; ++i) {
    const auto cmd = c.Compute(q.state(), ref, {}, 0.05 * i);
    const auto& plan = c.plan();
    for (size_t j = 0; j < plan.size(); j += 3) {
      ASSERT_GE(plan[j], vo.min_thrust_mps2);
      ASSERT_LE(plan[j], vo.max_thrust_mps2);
      ASSERT_LE(std::abs(plan[j + 1]), vo.max_tilt_rad);
      ASSERT_LE(std::abs(plan[j + 2]), vo.max_tilt_rad);
      at_bound |= std::abs(plan[j + 1]) > vo.max_tilt_rad - 1e-6;
    }
    ExpectWithinBounds({cmd}, vo);
    q.Step(cmd, 0.05);
  }
  EXPECT_TRUE(at_bound);
}

TEST(NmpcController, FallsBackToLastPlanThenHoverAndCounts) {
  vehicle::VehicleOptions vo;
  ControllerOptions co = Nmpc();
  NmpcController c(co, vo);
  vehicle::State s;
  s.p = Vec3(0, 0, 1);
  Reference ref;
  ref.path = {s.p, Vec3(10, 0, 1)};
  const auto good = c.Compute(s, ref, {Vec3(3, 3, 1)}, 0.0);
  EXPECT_FALSE(c.last_stats().fallback);
  const std::vector<double> plan = c.plan();
  // A NaN obstacle point near the vehicle makes the cost non-finite: the solve is refused.
  const std::vector<Vec3> bad = {Vec3(1, std::nan(""), 1)};
  const auto fb = c.Compute(s, ref, bad, 0.1);  // one plan step later
  EXPECT_TRUE(c.last_stats().fallback);
  EXPECT_EQ(c.fallbacks(), 1);
  EXPECT_NEAR(fb.thrust_mps2, plan[3], 1e-12);  // the last valid plan, shifted by one step
  EXPECT_NEAR(fb.roll_ref_rad, plan[4], 1e-12);
  EXPECT_NEAR(fb.pitch_ref_rad, plan[5], 1e-12);
  EXPECT_EQ(c.plan(), plan);  // a failed solve does not replace the plan
  // Once the plan is used up (2 s horizon), hover.
  const auto hover = c.Compute(s, ref, bad, 5.0);
  EXPECT_EQ(c.fallbacks(), 2);
  EXPECT_EQ(hover.thrust_mps2, kGravity);
  EXPECT_EQ(hover.roll_ref_rad, 0.0);
  EXPECT_EQ(hover.pitch_ref_rad, 0.0);
  // And it recovers when the input is sane again.
  c.Compute(s, ref, {}, 5.05);
  EXPECT_FALSE(c.last_stats().fallback);
  EXPECT_EQ(c.fallbacks(), 2);
  EXPECT_EQ(c.computes(), 4);
  (void)good;
}

TEST(NmpcController, FiniteDifferenceVariantSolvesTheSameProblem) {
  vehicle::VehicleOptions vo;
  ControllerOptions exact = Nmpc(), fd = Nmpc();
  fd.nmpc.gradient = "finite-difference";
  NmpcController a(exact, vo), b(fd, vo);
  vehicle::State s;
  s.p = Vec3(0, 0, 1);
  Reference ref;
  ref.path = {s.p, Vec3(10, 3, 1)};
  const auto ca = a.Compute(s, ref, {}, 0.0);
  const auto cb = b.Compute(s, ref, {}, 0.0);
  EXPECT_NEAR(ca.thrust_mps2, cb.thrust_mps2, 0.05);
  EXPECT_NEAR(ca.roll_ref_rad, cb.roll_ref_rad, 0.01);
  EXPECT_NEAR(ca.pitch_ref_rad, cb.pitch_ref_rad, 0.01);
  EXPECT_NEAR(a.last_stats().cost, b.last_stats().cost, 1e-3 * std::abs(a.last_stats().cost));
}

/// Bitwise equality of two doubles (NaN equals NaN): the fast evaluation must not change a bit.
bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// The default evaluation (stack scratch, trig cached per Set() and per forward pass, the
// square root skipped for points certainly beyond reach, the cell range without floor) against
// the plain evaluation kept beside it: cost, gradient and rollout bit for bit. Cases: random
// clouds around the path, many points within the influence; points placed within a few ulps of
// the reach (radius + influence) of predicted positions, on both sides of it (the barrier is ~0
// there, so these guard against a crash or a NaN more than a wrong decision); clouds far to
// either side of the trajectory (cell coordinates clamped); a NaN point; a horizon longer than
// the stack scratch. (A skip radius 3 % short makes this test and the flight below fail.)
TEST(NmpcProblem, FastEvaluationIsBitIdenticalToPlainEvaluation) {
  vehicle::VehicleOptions vo;
  ControllerOptions co = Nmpc();
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  int cases = 0;
  long long boundary_active = 0, boundary_points = 0;
  for (int horizon : {20, 230}) {
    co.nmpc.horizon_steps = horizon;
    NmpcProblem fast(vo, co.nmpc, co.apf), plain(vo, co.nmpc, co.apf);
    plain.set_plain_evaluation(true);
    for (int trial = 0; trial < 6; ++trial) {
      NmpcProblem::Setup s = RandomSetup(co.nmpc, rng);
      std::vector<double> u(fast.num_variables());
      for (int k = 0; k < fast.horizon(); ++k) {
        u[3 * k] = kGravity + 2.0 * uni(rng);
        u[3 * k + 1] = 0.2 * uni(rng);
        u[3 * k + 2] = 0.2 * uni(rng);
      }
      fast.Set(s);
      const auto xs = fast.Rollout(u.data());
      if (trial == 1 || trial == 2) {
        // Points at the reach of predicted positions, nudged by −4..+4 ulps.
        const double reach = vo.radius_m + co.apf.influence_m;
        for (int k = 1; k <= fast.horizon(); k += 3) {
          const Vec3 p(xs[k][0], xs[k][1], xs[k][2]);
          const Vec3 dir = Vec3(uni(rng), uni(rng), uni(rng)).normalized();
          double r = reach;
          for (int i = 0; i < 4; ++i) r = std::nextafter(r, 0.0);
          for (int i = 0; i < 9; ++i, r = std::nextafter(r, 10.0)) {
            s.obstacles.push_back(p + r * dir);
            const Vec3 d = p - s.obstacles.back();
            boundary_active += d.norm() - vo.radius_m < co.apf.influence_m;
            ++boundary_points;
          }
        }
      }
      if (trial == 3)
        for (Vec3& o : s.obstacles) o += Vec3(40.0, -30.0, 5.0);  // all cells beyond the trajectory
      if (trial == 4)
        for (Vec3& o : s.obstacles) o -= Vec3(40.0, -30.0, 5.0);
      if (trial == 5) s.obstacles.emplace_back(1.0, std::nan(""), 1.0);
      fast.Set(s);
      plain.Set(s);
      std::vector<double> g(u.size()), gp(u.size());
      const double J = fast.Cost(u.data(), g.data()), Jp = plain.Cost(u.data(), gp.data());
      EXPECT_TRUE(SameBits(J, Jp)) << "horizon " << horizon << " trial " << trial << ": " << J << " vs " << Jp;
      for (size_t i = 0; i < g.size(); ++i)
        ASSERT_TRUE(SameBits(g[i], gp[i])) << "horizon " << horizon << " trial " << trial << " variable " << i;
      EXPECT_TRUE(SameBits(fast.Cost(u.data(), nullptr), plain.Cost(u.data(), nullptr)));
      const auto xp = plain.Rollout(u.data());
      ASSERT_EQ(xs.size(), xp.size());
      for (size_t k = 0; k < xs.size(); ++k)
        for (int i = 0; i < 8; ++i) ASSERT_TRUE(SameBits(xs[k][i], xp[k][i])) << "step " << k;
      if (trial == 5) {
        EXPECT_TRUE(std::isnan(J));
      }
      ++cases;
    }
  }
  EXPECT_EQ(cases, 12);
  // The boundary cases are not vacuous: some of the nudged points are inside the reach, some not.
  EXPECT_GT(boundary_active, 0);
  EXPECT_LT(boundary_active, boundary_points);
}

// The same closed-loop flight past a pillar with the plain and the fast evaluation: every command
// identical (the solver sees the same numbers, so it takes the same steps).
TEST(NmpcController, PlainAndFastEvaluationFlyTheSameFlight) {
  vehicle::VehicleOptions vo;
  NmpcController fast(Nmpc(), vo), plain(Nmpc(), vo);
  plain.set_plain_evaluation(true);
  vehicle::State s;
  s.p = Vec3(0, 0, 1.5);
  Reference ref;
  ref.path = {s.p, Vec3(8, 0, 1.5)};
  std::vector<Vec3> obstacles;
  for (int i = 0; i <= 30; ++i) obstacles.push_back(Vec3(4.0, 0.05, 0.1 * i));
  const auto ff = Fly(fast, vo, s, ref, obstacles, 6.0), fp = Fly(plain, vo, s, ref, obstacles, 6.0);
  ASSERT_EQ(ff.commands.size(), fp.commands.size());
  for (size_t i = 0; i < ff.commands.size(); ++i) {
    ASSERT_TRUE(SameBits(ff.commands[i].thrust_mps2, fp.commands[i].thrust_mps2)) << "step " << i;
    ASSERT_TRUE(SameBits(ff.commands[i].roll_ref_rad, fp.commands[i].roll_ref_rad)) << "step " << i;
    ASSERT_TRUE(SameBits(ff.commands[i].pitch_ref_rad, fp.commands[i].pitch_ref_rad)) << "step " << i;
  }
  EXPECT_EQ(fast.total_evaluations(), plain.total_evaluations());
  EXPECT_GT(fast.total_evaluations(), 0);
}

// lbfgs_memory reaches NLopt (a short memory takes different steps: other evaluation counts)
// and a short-memory controller still flies past the pillar to the goal.
TEST(NmpcController, LbfgsMemoryIsUsedAndShortMemoryStillFlies) {
  vehicle::VehicleOptions vo;
  ControllerOptions co = Nmpc(), short_memory = Nmpc();
  short_memory.nmpc.lbfgs_memory = 3;
  NmpcController a(co, vo), b(short_memory, vo);
  vehicle::State s;
  s.p = Vec3(0, 0, 1.5);
  const Vec3 goal(8, 0, 1.5), pillar(4.0, 0.05, 0.0);
  Reference ref;
  ref.path = {s.p, goal};
  std::vector<Vec3> obstacles;
  for (int i = 0; i <= 30; ++i) obstacles.push_back(pillar + Vec3(0, 0, 0.1 * i));
  const auto fa = Fly(a, vo, s, ref, obstacles, 15.0), fb = Fly(b, vo, s, ref, obstacles, 15.0);
  EXPECT_NE(a.total_evaluations(), b.total_evaluations());
  double min_clearance = 1e9;
  for (const auto& st : fb.states) min_clearance = std::min(min_clearance, (st.p - pillar).head<2>().norm());
  EXPECT_GT(min_clearance, vo.radius_m);
  EXPECT_LT((fb.states.back().p - goal).norm(), 0.2);
  EXPECT_EQ(b.fallbacks(), 0);
  ControllerOptions bad;
  EXPECT_THROW(YamlReader::ReadInto(YAML::Load("{nmpc: {lbfgs_memory: -1}}"), "s.yaml", "controller", bad), InputError);
}

TEST(ControllerOptions, ReadsYamlBlock) {
  ControllerOptions o;
  YamlReader::ReadInto(YAML::Load("{name: pd, nmpc: {horizon_steps: 10}, apf: {influence_m: 2.0}}"), "s.yaml",
                       "controller", o);
  EXPECT_EQ(o.name, "pd");
  EXPECT_EQ(o.nmpc.horizon_steps, 10);
  EXPECT_EQ(o.apf.influence_m, 2.0);
  ControllerOptions bad;
  EXPECT_THROW(YamlReader::ReadInto(YAML::Load("{name: lqr}"), "s.yaml", "controller", bad), InputError);
  EXPECT_THROW(YamlReader::ReadInto(YAML::Load("{nmpc: {algorithm: cobyla}}"), "s.yaml", "controller", bad),
               InputError);
}

}  // namespace
}  // namespace cb::control
