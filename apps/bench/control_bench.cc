// NMPC solve time over a scripted flight: median and p99 per solve, exact adjoint
// gradients against the same problem with central finite-difference gradients (same NLopt
// algorithm, same caps) in the same run, plus the other gradient-based NLopt algorithms.
// The flight: 25 s through an L-shaped tunnel 3 m wide and 3 m high, walls sampled every 0.3 m
// as obstacle points (those within 4 m of the vehicle are passed each control step, as the
// mission loop passes nearby occupied voxels), and a pillar in the first leg near the path.
// Dynamics at 100 Hz, controller at 20 Hz. Counters: median_ms, p99_ms (per solve), evals (mean
// objective evaluations per solve), capped (share of solves ending at max_iterations), fallbacks,
// min_clear_m (closest approach to any point), track_rms_m and goal_err_m (tracking quality).
// BM_NmpcFlight_LbfgsMemory varies the L-BFGS memory; BM_NmpcSolve_RecordedFlight
// replays one recorded flight so that every row solves the same problems: the plain evaluation
// (plain:1) against the current one, and memory sizes with their cost and command drift.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "control/nmpc.h"
#include "control/polyline.h"
#include "vehicle/quadrotor.h"

namespace {

using cb::Vec3;

std::vector<Vec3> TunnelPoints() {
  std::vector<Vec3> pts;
  const double step = 0.3;
  // Leg 1 along +x, y in [-1.5, 1.5]; leg 2 along +y from x = 15, x in [13.5, 16.5].
  for (double x = -2.0; x <= 16.5; x += step)
    for (double z = 0.0; z <= 3.0; z += step) {
      pts.emplace_back(x, -1.5, z);
      if (x < 13.5) pts.emplace_back(x, 1.5, z);
    }
  for (double y = -1.5; y <= 15.0; y += step)
    for (double z = 0.0; z <= 3.0; z += step) {
      pts.emplace_back(16.5, y, z);
      if (y > 1.5) pts.emplace_back(13.5, y, z);
    }
  for (double z = 0.0; z <= 3.0; z += 0.1) pts.emplace_back(7.0, 0.1, z);  // the pillar
  return pts;
}

cb::control::Reference TunnelReference() {
  cb::control::Reference ref;
  ref.path = {Vec3(0, 0, 1.5), Vec3(15, 0, 1.5), Vec3(15, 12, 1.5)};
  return ref;
}

/// The tunnel points within 4 m of p, as the mission loop passes nearby occupied voxels.
void NearPoints(const std::vector<Vec3>& tunnel, const Vec3& p, std::vector<Vec3>* near) {
  near->clear();
  for (const auto& q : tunnel)
    if ((q - p).squaredNorm() < 16.0) near->push_back(q);
}

void FlyScripted(benchmark::State& bench, const cb::control::ControllerOptions& co) {
  cb::vehicle::VehicleOptions vo;
  const std::vector<Vec3> tunnel = TunnelPoints();
  const cb::control::Reference ref = TunnelReference();
  const cb::control::Polyline path(ref.path);
  std::vector<double> times;
  long long evals = 0, solves = 0, fallbacks = 0, capped = 0;
  double min_clear = 1e9, track2 = 0.0, goal_err = 0.0;
  long long samples = 0;
  for (auto _ : bench) {
    cb::control::NmpcController c(co, vo);
    cb::vehicle::State s;
    s.p = Vec3(0, 0, 1.5);
    cb::vehicle::Quadrotor q(vo, s);
    std::vector<Vec3> near;
    for (int i = 0; i < 500; ++i) {
      NearPoints(tunnel, q.state().p, &near);
      const auto cmd = c.Compute(q.state(), ref, near, 0.05 * i);
      capped += c.last_stats().evaluations >= co.nmpc.max_iterations;
      q.Step(cmd, 0.05);
      for (const auto& p : near) min_clear = std::min(min_clear, (p - q.state().p).norm());
      const Vec3 p = q.state().p;
      track2 += (p - path.PointAt(path.Project(p))).squaredNorm();
      ++samples;
    }
    goal_err = (q.state().p - ref.path.back()).norm();
    times.insert(times.end(), c.solve_times_ms().begin(), c.solve_times_ms().end());
    evals += c.total_evaluations();
    solves += c.computes();
    fallbacks += c.fallbacks();
  }
  std::sort(times.begin(), times.end());
  bench.counters["median_ms"] = times[times.size() / 2];
  bench.counters["p99_ms"] = times[std::min(times.size() - 1, times.size() * 99 / 100)];
  bench.counters["evals"] = static_cast<double>(evals) / static_cast<double>(std::max(1LL, solves));
  bench.counters["capped"] = static_cast<double>(capped) / static_cast<double>(std::max(1LL, solves));
  bench.counters["fallbacks"] = static_cast<double>(fallbacks);
  bench.counters["min_clear_m"] = min_clear;
  // Cross-track error (RMS distance to the path over the flight) and distance to the path's end
  // after the 25 s: the tracking quality the solve-time figures come with.
  bench.counters["track_rms_m"] = std::sqrt(track2 / static_cast<double>(std::max(1LL, samples)));
  bench.counters["goal_err_m"] = goal_err;
}

cb::control::ControllerOptions Options(const std::string& algorithm, const std::string& gradient,
                                       int lbfgs_memory = 0) {
  cb::control::ControllerOptions co;
  co.nmpc.algorithm = algorithm;
  co.nmpc.gradient = gradient;
  co.nmpc.lbfgs_memory = lbfgs_memory;
  return co;
}

void BM_NmpcFlight_LbfgsExact(benchmark::State& s) { FlyScripted(s, Options("lbfgs", "exact")); }
void BM_NmpcFlight_LbfgsFiniteDiff(benchmark::State& s) { FlyScripted(s, Options("lbfgs", "finite-difference")); }
void BM_NmpcFlight_SlsqpExact(benchmark::State& s) { FlyScripted(s, Options("slsqp", "exact")); }
void BM_NmpcFlight_MmaExact(benchmark::State& s) { FlyScripted(s, Options("mma", "exact")); }
/// L-BFGS memory (arg): 0 = NLopt's choice (max_iterations pairs, the default), then shorter.
void BM_NmpcFlight_LbfgsMemory(benchmark::State& s) {
  FlyScripted(s, Options("lbfgs", "exact", static_cast<int>(s.range(0))));
}
BENCHMARK(BM_NmpcFlight_LbfgsExact)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_NmpcFlight_LbfgsFiniteDiff)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_NmpcFlight_SlsqpExact)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_NmpcFlight_MmaExact)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_NmpcFlight_LbfgsMemory)
    ->ArgName("memory")
    ->Arg(0)
    ->Arg(20)
    ->Arg(10)
    ->Arg(5)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

// Per-solve cost on a recorded flight: the default controller flies the tunnel on a path 0.8 m
// off the axis (0.3 m of hull clearance to the wall and to the pillar, as tight as missions fly
// past cave walls, so the barrier is active in most solves); its states, nearby points and
// commands are recorded once. Each row replays the recorded states through a fresh controller
// (its own warm starts and last inputs), so every row solves the same sequence of problems.
// Args: plain (1: the plain evaluation, NmpcProblem::set_plain_evaluation) and
// memory (lbfgs_memory; 0 = NLopt's choice, max_iterations pairs). Counters: evals and capped
// (share of solves at max_iterations) per solve; cost_mean, the mean final cost; thrust_diff and
// tilt_diff, the RMS difference of the commands to the recorded default ones (0 when bit-
// identical). Time per solve = CPU time / 500.
struct RecordedStep {
  cb::vehicle::State state;
  std::vector<Vec3> near;
  double t_s = 0.0;
  cb::vehicle::Command command;
};

cb::control::Reference TightReference() {
  cb::control::Reference ref;
  ref.path = {Vec3(0, 0.8, 1.5), Vec3(15, 0.8, 1.5), Vec3(15, 12, 1.5)};
  return ref;
}

const std::vector<RecordedStep>& RecordedTightFlight() {
  static const std::vector<RecordedStep> steps = [] {
    cb::vehicle::VehicleOptions vo;
    const std::vector<Vec3> tunnel = TunnelPoints();
    const cb::control::Reference ref = TightReference();
    cb::control::NmpcController c(cb::control::ControllerOptions{}, vo);
    cb::vehicle::State s;
    s.p = ref.path.front();
    cb::vehicle::Quadrotor q(vo, s);
    std::vector<RecordedStep> out;
    for (int i = 0; i < 500; ++i) {
      RecordedStep r;
      r.state = q.state();
      NearPoints(tunnel, r.state.p, &r.near);
      r.t_s = 0.05 * i;
      r.command = c.Compute(r.state, ref, r.near, r.t_s);
      q.Step(r.command, 0.05);
      out.push_back(std::move(r));
    }
    return out;
  }();
  return steps;
}

void BM_NmpcSolve_RecordedFlight(benchmark::State& bench) {
  cb::vehicle::VehicleOptions vo;
  cb::control::ControllerOptions co;
  co.nmpc.lbfgs_memory = static_cast<int>(bench.range(1));
  const std::vector<RecordedStep>& steps = RecordedTightFlight();
  const cb::control::Reference ref = TightReference();
  long long evals = 0, capped = 0, solves = 0;
  double cost = 0.0, dthrust2 = 0.0, dtilt2 = 0.0;
  for (auto _ : bench) {
    cb::control::NmpcController c(co, vo);
    c.set_plain_evaluation(bench.range(0) != 0);
    for (const RecordedStep& r : steps) {
      const cb::vehicle::Command cmd = c.Compute(r.state, ref, r.near, r.t_s);
      evals += c.last_stats().evaluations;
      capped += c.last_stats().evaluations >= co.nmpc.max_iterations;
      cost += c.last_stats().cost;
      ++solves;
      const double dT = cmd.thrust_mps2 - r.command.thrust_mps2;
      const double dr = cmd.roll_ref_rad - r.command.roll_ref_rad, dp = cmd.pitch_ref_rad - r.command.pitch_ref_rad;
      dthrust2 += dT * dT;
      dtilt2 += dr * dr + dp * dp;
    }
  }
  const double n = static_cast<double>(std::max(1LL, solves));
  bench.counters["evals"] = static_cast<double>(evals) / n;
  bench.counters["capped"] = static_cast<double>(capped) / n;
  bench.counters["cost_mean"] = cost / n;
  bench.counters["thrust_diff"] = std::sqrt(dthrust2 / n);
  bench.counters["tilt_diff"] = std::sqrt(dtilt2 / n);
}
BENCHMARK(BM_NmpcSolve_RecordedFlight)
    ->ArgNames({"plain", "memory"})
    ->Args({1, 0})
    ->Args({0, 0})
    ->Args({0, 20})
    ->Args({0, 10})
    ->Args({0, 5})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

/// A setup flying along +x at 1.5 m/s at height z (no obstacles yet).
cb::control::NmpcProblem::Setup StraightSetup(const cb::control::NmpcProblem& problem, double z) {
  cb::control::NmpcProblem::Setup setup;
  setup.x0 = {0, 0, z, 1.0, 0, 0, 0, 0.02};
  for (int k = 0; k < problem.horizon(); ++k) {
    setup.position_ref.emplace_back(0.15 * (k + 1), 0, z);
    setup.velocity_ref.emplace_back(1.5, 0, 0);
    setup.yaw.push_back(0.0);
  }
  return setup;
}

// One cost + gradient evaluation with 256 obstacle points: adjoint against central differences,
// and the adjoint with the plain evaluation against the current one.
void CostEval(benchmark::State& bench, bool exact, bool plain = false) {
  cb::vehicle::VehicleOptions vo;
  cb::control::ControllerOptions co;
  cb::control::NmpcProblem problem(vo, co.nmpc, co.apf);
  problem.set_plain_evaluation(plain);
  cb::control::NmpcProblem::Setup setup = StraightSetup(problem, 1.5);
  for (int i = 0; i < 256; ++i) setup.obstacles.emplace_back(0.1 * (i % 32), (i / 32 % 2 ? 1.2 : -1.2), 0.4 * (i / 64));
  problem.Set(setup);
  std::vector<double> u(problem.num_variables()), g(u.size());
  for (int k = 0; k < problem.horizon(); ++k) u[3 * k] = cb::kGravity;
  for (auto _ : bench) {
    const double J = exact ? problem.Cost(u.data(), g.data()) : problem.CostWithFiniteDifferences(u.data(), g.data());
    benchmark::DoNotOptimize(J);
    benchmark::DoNotOptimize(g.data());
  }
}
void BM_NmpcCostGradient_Exact(benchmark::State& s) { CostEval(s, true); }
void BM_NmpcCostGradient_FiniteDiff(benchmark::State& s) { CostEval(s, false); }
/// The exact gradient with the plain evaluation (NmpcProblem::set_plain_evaluation).
void BM_NmpcCostGradient_ExactPlain(benchmark::State& s) { CostEval(s, true, true); }
BENCHMARK(BM_NmpcCostGradient_Exact)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_NmpcCostGradient_ExactPlain)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_NmpcCostGradient_FiniteDiff)->Unit(benchmark::kMicrosecond);

// One cost + gradient evaluation in a tunnel: the nearest 256 occupied voxel centres (0.5 m) of a
// 2.5 m-radius tunnel wall around a vehicle flying along its axis, as the mission hands them to
// the controller. Bucketed obstacle grid (arg 1) against every point at every position (arg 0).
void BM_NmpcCostGradient_TunnelObstacles(benchmark::State& bench) {
  cb::vehicle::VehicleOptions vo;
  cb::control::ControllerOptions co;
  cb::control::NmpcProblem problem(vo, co.nmpc, co.apf);
  problem.set_bucket_obstacles(bench.range(0) != 0);
  cb::control::NmpcProblem::Setup setup = StraightSetup(problem, 0.0);
  std::vector<std::pair<double, cb::Vec3>> wall;
  for (double x = -3.0; x <= 3.0; x += 0.5)
    for (double y = -3.0; y <= 3.0; y += 0.5)
      for (double z = -3.0; z <= 3.0; z += 0.5) {
        const double r = std::hypot(y, z);
        if (r >= 2.5 && r < 3.0) wall.push_back({x * x + y * y + z * z, cb::Vec3(x, y, z)});
      }
  std::sort(wall.begin(), wall.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (size_t i = 0; i < wall.size() && i < 256; ++i) setup.obstacles.push_back(wall[i].second);
  problem.Set(setup);
  std::vector<double> u(problem.num_variables()), g(u.size());
  for (int k = 0; k < problem.horizon(); ++k) u[3 * k] = cb::kGravity;
  for (auto _ : bench) {
    const double J = problem.Cost(u.data(), g.data());
    benchmark::DoNotOptimize(J);
    benchmark::DoNotOptimize(g.data());
  }
  bench.counters["points"] = static_cast<double>(setup.obstacles.size());
}
BENCHMARK(BM_NmpcCostGradient_TunnelObstacles)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace
