// The goal stage: when the exploration planner is called and when its answer takes effect. Calls
// are event-driven (the goal reached, no goal, a goal given up) and at least every
// planner.replan_period_s; an answer takes effect after the planning latency (timing.mode: a fixed
// planner_latency_s of simulated time, or the call's measured wall time), while the vehicle flies
// its last reference. A goal goes to the navigator; home, finished and homed end the mission. A
// goal outside the world's bounds is not flown, whichever planner chose it: the planner is called
// again at once and told that goal was unreachable.
#pragma once

#include <limits>
#include <string>

#include "core/geometry.h"
#include "exploration/planner.h"
#include "sim/mission.h"
#include "sim/profiler.h"

namespace cb::sim {

class MapStage;
class Navigator;
class Recorder;

/// How a mission ended, and when.
struct MissionEnd {
  EndStatus status = EndStatus::kTimeLimit;
  std::string reason = "mission.duration_s reached";
  bool homed = false;
  double completion_time_s = std::numeric_limits<double>::quiet_NaN();
};

class GoalStage {
 public:
  struct Options {
    double goal_tolerance_m = 1.0;   // planner.goal_tolerance_m
    double replan_period_s = 1.0;    // planner.replan_period_s
    bool measured_latency = false;   // timing.mode = measured
    double planner_latency_s = 0.1;  // timing.planner_latency_s
    double duration_s = 1200.0;      // mission.duration_s
    bool return_home = true;         // mission.return_home
  };

  /// Everything pointed to must outlive the stage.
  GoalStage(const Options& options, exploration::ExplorationPlanner* planner, MapStage* map, Navigator* navigator,
            Recorder* recorder, Profiler* profiler, const Vec3& home, const Aabb& bounds);

  /// The stage's step at t: arrival, a planning call if one is due, a decision whose latency has
  /// passed. True when the mission ends now (homed, or the planner finished), with *end set.
  bool Tick(double t, const vehicle::State& s, MissionEnd* end);
  /// Brings the next planning call forward to t (a goal was given up).
  void PlanNow(double t) { next_plan_s_ = t; }

 private:
  void Call(double t, const vehicle::State& s);
  bool InsideBounds(const Vec3& p) const;  // true when the bounds are empty (no limit)

  Options options_;
  exploration::ExplorationPlanner* planner_;
  MapStage* map_;
  Navigator* navigator_;
  Recorder* recorder_;
  Profiler* profiler_;
  Vec3 home_;
  Aabb bounds_;
  exploration::Decision pending_;
  double decision_ready_s_ = -1.0;  // when the pending decision takes effect (-1: none pending)
  double next_plan_s_ = 0.0;
  bool goal_reached_event_ = false;  // the goal was reached since the last call
  bool has_rejected_goal_ = false;   // the last answer was a goal outside the bounds
  Vec3 rejected_goal_ = Vec3::Zero();
};

}  // namespace cb::sim
