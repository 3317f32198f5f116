#include "sim/goal_stage.h"

#include "core/log.h"
#include "core/timer.h"
#include "sim/map_stage.h"
#include "sim/navigator.h"
#include "sim/recorder.h"

namespace cb::sim {

GoalStage::GoalStage(const Options& options, exploration::ExplorationPlanner* planner, MapStage* map,
                     Navigator* navigator, Recorder* recorder, Profiler* profiler, const Vec3& home, const Aabb& bounds)
    : options_(options),
      planner_(planner),
      map_(map),
      navigator_(navigator),
      recorder_(recorder),
      profiler_(profiler),
      home_(home),
      bounds_(bounds) {}

void GoalStage::Call(double t, const vehicle::State& s) {
  map_->Join(t, JoinSite::kAtPlanning);
  ScopedTimer timer(profiler_->stages.planner);
  Stopwatch w;
  exploration::PlannerInput in;
  in.t_s = t;
  in.state = s;
  in.home = home_;
  in.bounds = bounds_;
  in.map = &map_->map();
  in.time_left_s = options_.duration_s - t;
  in.return_home = options_.return_home;
  in.goal_reached = goal_reached_event_;
  in.goal_unreachable = navigator_->TakeGoalUnreachable();
  in.last_goal = navigator_->goal();
  if (has_rejected_goal_) {
    // The previous answer was a goal outside the bounds: told as a goal that cannot be reached.
    in.goal_unreachable = true;
    in.last_goal = rejected_goal_;
    has_rejected_goal_ = false;
  }
  pending_ = planner_->Plan(in);
  CB_DEBUG("t=" << t << " s: planner " << planner_->name() << ": " << pending_.reason);
  const double call_s = w.ElapsedSeconds();
  profiler_->second.planner += call_s;
  const double latency = options_.measured_latency ? call_s : options_.planner_latency_s;
  decision_ready_s_ = t + latency;
  next_plan_s_ = t + options_.replan_period_s;
  navigator_->RequestReplanAfterPlanning();
  goal_reached_event_ = false;
}

bool GoalStage::InsideBounds(const Vec3& p) const {
  return (bounds_.min.array() >= bounds_.max.array()).any() || bounds_.Contains(p);
}

bool GoalStage::Tick(double t, const vehicle::State& s, MissionEnd* end) {
  if (navigator_->Reached(s.p, options_.goal_tolerance_m) && !goal_reached_event_) {
    goal_reached_event_ = true;
    if (navigator_->going_home()) {
      end->status = EndStatus::kCompleted;
      end->reason = "exploration finished and homed";
      end->homed = true;
      end->completion_time_s = t;
      return true;
    }
  }
  if (decision_ready_s_ < 0 && (t >= next_plan_s_ || goal_reached_event_ || !navigator_->has_goal())) Call(t, s);
  if (decision_ready_s_ < 0 || t + 1e-12 < decision_ready_s_) return false;
  decision_ready_s_ = -1.0;
  const exploration::Decision& d = pending_;
  if (d.frontiers > 0) recorder_->set_frontiers(d.frontiers);
  using Kind = exploration::Decision::Kind;
  if (d.kind == Kind::kGoal && !InsideBounds(d.goal)) {
    // Every planner's goals are confined here, whatever it checks itself: a goal outside the
    // world's bounds is not flown, and the planner is asked again at once.
    CB_DEBUG("t=" << t << " s: goal outside the bounds refused");
    has_rejected_goal_ = true;
    rejected_goal_ = d.goal;
    Call(t, s);
    return false;
  }
  if (d.kind == Kind::kGoal || (d.kind == Kind::kHome && options_.return_home)) {
    const bool homing = d.kind == Kind::kHome;
    navigator_->SetGoal(homing ? home_ : d.goal, homing, d.has_yaw, d.goal_yaw_rad);
  } else if (d.kind == Kind::kHome || d.kind == Kind::kFinished) {
    end->status = EndStatus::kCompleted;
    end->reason = d.reason.empty() ? "planner finished" : d.reason;
    end->completion_time_s = t;
    end->homed = (s.p - home_).norm() < options_.goal_tolerance_m;
    return true;
  }
  return false;
}

}  // namespace cb::sim
