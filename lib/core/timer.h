// Wall-clock measurement. Simulated time is the clock of a run; the wall
// clock is only measured, for the per-stage times and the real-time factor, and never decides
// anything in lib/ (except in timing.mode measured, where measuring it is the point).
#pragma once

#include <chrono>

namespace cb {

class Stopwatch {
 public:
  Stopwatch() : start_(Clock::now()) {}
  void Restart() { start_ = Clock::now(); }
  double ElapsedSeconds() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }
  double ElapsedMs() const { return ElapsedSeconds() * 1e3; }

 private:
  using Clock = std::chrono::steady_clock;
  Clock::time_point start_;
};

/// Adds the wall time of its scope to an accumulator (seconds).
class ScopedTimer {
 public:
  explicit ScopedTimer(double& accumulator_s) : acc_(accumulator_s) {}
  ~ScopedTimer() { acc_ += watch_.ElapsedSeconds(); }
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;

 private:
  double& acc_;
  Stopwatch watch_;
};

}  // namespace cb
