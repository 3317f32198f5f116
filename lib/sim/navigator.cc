#include "sim/navigator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "control/polyline.h"
#include "core/log.h"
#include "core/timer.h"
#include "mapping/occupancy_map.h"
#include "planning/dstar_queries.h"
#include "sim/known_space.h"
#include "sim/map_stage.h"

namespace cb::sim {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const Vec3 kNowhere = Vec3::Constant(kNaN);
}  // namespace

Navigator::Navigator(const Options& options, planning::DStarPlus* path_planner, MapStage* map, Profiler* profiler,
                     const Vec3& start)
    : options_(options),
      path_planner_(path_planner),
      map_(map),
      profiler_(profiler),
      goal_(start),
      path_goal_(kNowhere),
      blind_edge_(kNowhere),
      retrace_end_(kNowhere) {}

void Navigator::SetGoal(const Vec3& goal, bool homing, bool has_yaw, double yaw_rad) {
  if (!have_goal_ || (goal - goal_).norm() > 1e-9) {
    retrace_end_ = kNowhere;
    path_goal_ = kNowhere;  // until the path to the new goal is planned
    RestartProgress();
    surfaces_waived_ = false;
  }
  goal_ = goal;
  going_home_ = homing;
  have_goal_ = true;
  reference_.has_yaw = has_yaw;
  reference_.desired_yaw_rad = yaw_rad;
  reference_.max_speed_mps = options_.max_speed_mps;
  replan_path_ = true;
}

bool Navigator::Reached(const Vec3& p, double tolerance_m) const {
  return have_goal_ && ((p - goal_).norm() < tolerance_m || (p - path_goal_).norm() < tolerance_m);
}

void Navigator::SetBlindEdge(const Vec3& edge) {
  // A new edge (more than kSameEdgeM from the last) restarts the wait there.
  if (!(blind_edge_ - edge).allFinite() || (blind_edge_ - edge).norm() > kSameEdgeM) {
    blind_edge_ = edge;
    blind_arrived_s_ = -1.0;
  }
}

void Navigator::ClearBlindEdge() {
  blind_edge_ = kNowhere;
  blind_arrived_s_ = -1.0;
}

void Navigator::DropGoal(const vehicle::State& s) {
  ++counters_.unreachable_goals;
  have_goal_ = false;
  goal_unreachable_ = true;
  dropped_ = true;
  reference_.path = {s.p};  // hold position until the planner answers
}

void Navigator::OnScanFinished(double t, const vehicle::State& s, const mapping::OccupancyMap& map) {
  // A path that a scan has made impassable is re-planned now, not at the next planning call.
  if (have_goal_ && !std::isfinite(path_planner_->PolylineCost(reference_.path))) replan_path_ = true;
  // known_space_only between plans: a scan can map rock beside an unknown voxel the body's climb
  // is about to enter (CutAtUnknown's suspected rock; its other cases cannot appear later, known
  // voxels stay known). Two checks (a retrace flies the trail, known to be clear, and is not
  // checked):
  //  - the next few metres of the path, from the vehicle's projection on it (the check at
  //    planning time covers the rest): cut there;
  //  - the vehicle's own climb over the next kClimbLookaheadS (Options::own_climb_check): its
  //    tracking error can take the body off the path, cutting a corner of a zig-zag climb into
  //    rock its path's own probes passed clear of. The vehicle stops there. Under
  //    mission.safety = body_clearance the controller keeps the body off unknown space above and
  //    below at every control step (sim/body_clearance.h), which covers this case.
  if (!options_.known_space_only || !have_goal_ || replan_path_ || retrace_end_.allFinite() || reference_.path.empty())
    return;
  const double radius = options_.body_radius_m;
  const double vfov = options_.vertical_half_fov_rad;
  Vec3 edge = kNowhere;
  if (reference_.path.size() >= 2) {
    const control::Polyline line(reference_.path);
    const double at = line.Project(s.p);
    std::vector<Vec3> rest = {line.PointAt(at)};
    for (size_t i = line.NextVertex(at); i < line.points().size(); ++i) rest.push_back(line.points()[i]);
    edge = CutAtUnknown(map, &rest, radius, vfov, kRecheckHorizonM, ProbeSurfaces());
    if (edge.allFinite()) {
      CB_DEBUG("t=" << t << " s: a scan mapped rock beside unknown space ahead of the climb; path cut at ("
                    << edge.transpose() << ")");
      reference_.path = rest;
    }
  }
  if (!edge.allFinite() && options_.own_climb_check &&
      ClimbMeetsSuspectedRock(map, s.p, s.v, radius, vfov, kMinClimbMps, kClimbLookaheadS)) {
    CB_DEBUG("t=" << t << " s: climbing into an unknown voxel beside rock; stopping at (" << s.p.transpose() << ")");
    edge = s.p;
    reference_.path = {s.p};
  }
  if (edge.allFinite()) SetBlindEdge(edge);
}

bool Navigator::AtDeadEdge(const Vec3& edge) const {
  return options_.blind_repeat_m > 0.0 && !going_home_ &&
         std::any_of(dead_edges_.begin(), dead_edges_.end(),
                     [&](const Vec3& e) { return (e - edge).norm() <= options_.blind_repeat_m; });
}

void Navigator::GiveUpAtDeadEdge(double t, const vehicle::State& s, const Vec3& edge) {
  CB_DEBUG("t=" << t << " s: the path to (" << goal_.transpose() << ") stops at unknown space near ("
                << edge.transpose() << "), where an earlier goal was given up; goal reported unreachable");
  counters_.blind_stop_events.push_back(
      {{"t_s", t}, {"edge", {edge.x(), edge.y(), edge.z()}}, {"repeat", true}, {"homing", false}});
  ++counters_.blind_stops;
  ++counters_.blind_repeats;
  DropGoal(s);
  retrace_end_ = kNowhere;
  ClearBlindEdge();
}

// A path that keeps stopping at the same edge of the known space, with the vehicle waiting there,
// cannot be flown on from here. The way out: back along the trail to the latest breadcrumb from
// which the planned path stays clear of unknown space all the way.
// One retrace per goal and edge: a path that leads back to the edge a retrace left (the plan from
// where the retrace ended differs from the one from the vehicle's cell near it) is waited at once
// more, as any blind edge, and then given up rather than retraced again; retraced at every visit,
// the vehicle could shuttle between the edge and the trail for the rest of the mission.
bool Navigator::RetracedFrom(const Vec3& edge) const {
  return std::any_of(retraced_from_.begin(), retraced_from_.end(), [&](const RetraceMark& r) {
    return (r.goal - goal_).norm() <= 1e-9 && (r.edge - edge).norm() <= kSameEdgeM;
  });
}

Navigator::Retrace Navigator::BlindRetrace(double t, const vehicle::State& s, const Vec3& edge) {
  if (!options_.retrace || RetracedFrom(edge)) return Retrace::kNotTried;
  map_->Join(t);
  const mapping::OccupancyMap& map = map_->map();
  std::vector<Vec3> back;
  planning::PlanResult out;
  auto clear_plan = [&](const Vec3& b) {
    const Vec3 to = path_goal_.allFinite() ? path_goal_ : goal_;
    planning::PlanResult r = going_home_ ? path_planner_->PlanHome(b) : path_planner_->Plan(b, to);
    std::vector<Vec3> wp = r.waypoints;
    if (r.found() &&
        CutAtUnknown(map, &wp, options_.body_radius_m, options_.vertical_half_fov_rad, kNoHorizon, ProbeSurfaces())
            .allFinite()) {
      r.status = planning::PlanResult::kUnreachable;  // blind from there too: walk on back
      r.start_isolated = true;
    }
    return r;
  };
  if (!trail_.Retrace(map, s.p, clear_plan, kRetraceTries, &out, &back)) return Retrace::kNoWayBack;
  CB_DEBUG("t=" << t << " s: the path to (" << goal_.transpose() << ") stops at unknown space; flying back "
                << back.size() << " breadcrumbs along the trail to a clear path");
  reference_.path = back;
  reference_.path.insert(reference_.path.end(), out.waypoints.begin(), out.waypoints.end());
  retrace_end_ = back.back();
  retraced_from_.push_back({goal_, edge});
  RestartProgress();  // flying back along the trail lengthens the path on purpose
  return Retrace::kRetracing;
}

bool Navigator::WaiveSurfaces(double t, const vehicle::State& s, Retrace retrace, const planning::PlanResult* plan) {
  if (retrace != Retrace::kNoWayBack || !ProbeSurfaces() || going_home_) return false;
  if (std::any_of(trail_.points.begin(), trail_.points.end(),
                  [&](const Vec3& b) { return (b - s.p).norm() > kSameEdgeM; }))
    return false;  // the vehicle has seen from elsewhere: the goal is given up as at any blind edge
  // Only when the probe is what holds the path: without it the path leads on from here.
  const planning::PlanResult planned = plan ? planning::PlanResult() : PlanFrom(s.p);
  if (!plan) plan = &planned;
  if (!plan->found()) return false;
  std::vector<Vec3> path = plan->waypoints;
  const Vec3 edge = CutAtUnknown(map_->map(), &path, options_.body_radius_m, options_.vertical_half_fov_rad, kNoHorizon,
                                 /*probe_surfaces=*/false);
  if (edge.allFinite() && (edge - s.p).norm() <= kSameEdgeM) return false;
  CB_DEBUG("t=" << t << " s: the surface probe holds the path to (" << goal_.transpose()
                << ") where the vehicle stands, which it has never left; flown without it");
  surfaces_waived_ = true;
  ++counters_.surface_waivers;
  ClearBlindEdge();
  return true;
}

void Navigator::BlindStop(double t, const vehicle::State& s) {
  CB_DEBUG("t=" << t << " s: the path to (" << goal_.transpose() << ") has stopped at unknown space near ("
                << blind_edge_.transpose() << ") for " << options_.blind_timeout_s << " s; goal reported unreachable");
  ++counters_.blind_stops;
  counters_.blind_stop_events.push_back({{"t_s", t},
                                         {"edge", {blind_edge_.x(), blind_edge_.y(), blind_edge_.z()}},
                                         {"repeat", false},
                                         {"homing", going_home_}});
  if (!going_home_) dead_edges_.push_back(blind_edge_);
  DropGoal(s);
  going_home_ = false;
  ClearBlindEdge();
}

void Navigator::SuperviseBlindEdge(double t, const vehicle::State& s) {
  if (!have_goal_ || !blind_edge_.allFinite() || (s.p - blind_edge_).norm() >= 1.0) return;
  if (blind_arrived_s_ < 0.0 && AtDeadEdge(blind_edge_)) {
    GiveUpAtDeadEdge(t, s, blind_edge_);  // an edge a scan cut the path at (OnScanFinished)
  } else if (blind_arrived_s_ < 0.0) {
    blind_arrived_s_ = t;
  } else if (t - blind_arrived_s_ > options_.blind_timeout_s) {
    const Retrace retrace = BlindRetrace(t, s, blind_edge_);
    if (retrace == Retrace::kRetracing) {
      ++counters_.retraces;
      ClearBlindEdge();
    } else if (WaiveSurfaces(t, s, retrace, nullptr)) {
      replan_path_ = true;
    } else {
      BlindStop(t, s);
    }
  }
}

planning::PlanResult Navigator::PlanFrom(const Vec3& from) const {
  return going_home_ ? path_planner_->PlanHome(from) : path_planner_->Plan(from, path_goal_);
}

// path_planner.unseen_surfaces: a goal within the vehicle radius of an unseen floor or ceiling (a
// frontier voxel over unknown space beside rock is one, and the sensor never clears it) or of rock
// is flown to the nearest known free cell clear of both within goal_shift_m instead, failing that
// (a goal within the radius of rock) to the nearest passable one; from there the sensor sees what
// the goal would show it. Homing keeps its goal. Without the option a goal in an impassable cell
// is reported unreachable.
void Navigator::ShiftGoal(double t) {
  path_goal_ = goal_;
  const planning::DStarPlus& dsp = *path_planner_;
  if (!options_.unseen_surfaces || going_home_ || options_.goal_shift_m <= 0.0 ||
      (std::isfinite(dsp.CellCostAt(goal_)) && !dsp.NearUnseenSurface(goal_)))
    return;
  Vec3 shifted;
  if (planning::NearestPassableCell(dsp, goal_, options_.goal_shift_m, &shifted, &map_->map().tree()) ||
      (!std::isfinite(dsp.CellCostAt(goal_)) &&
       planning::NearestPassableCell(dsp, goal_, options_.goal_shift_m, &shifted))) {
    path_goal_ = shifted;
    ++counters_.goal_shifts;
    CB_DEBUG("t=" << t << " s: goal (" << goal_.transpose() << ") lies near rock or an unseen surface; path to ("
                  << shifted.transpose() << ") instead");
  } else {
    CB_DEBUG("t=" << t << " s: goal (" << goal_.transpose()
                  << ") lies near rock or an unseen surface, with no clear cell within " << options_.goal_shift_m
                  << " m");
  }
}

// mission.progress_timeout_s, the project's own rule: the planned path (from the vehicle, or from
// the breadcrumb a retrace flies back to, to where the path leads) must become kProgressM shorter
// than it was at the last mark within the timeout; each time it does, that plan is the new mark.
// Measured at every plan of the goal (at least every planning call); the first plan after the goal
// was set or a retrace began is a mark. A path no longer than the goal tolerance has arrived and is
// a mark: waiting at a reached goal is not a failure. Homing is exempt, as from the dead-edge rule:
// the way home is never given up for this.
bool Navigator::ProgressTimedOut(double t, const vehicle::State& s, double length_m) {
  if (!(options_.progress_timeout_s > 0.0) || going_home_) return false;
  if (progress_since_s_ < 0.0 || length_m <= progress_mark_m_ - kProgressM || length_m <= options_.goal_tolerance_m) {
    progress_mark_m_ = length_m;
    progress_since_s_ = t;
    return false;
  }
  if (t - progress_since_s_ <= options_.progress_timeout_s) return false;
  CB_DEBUG("t=" << t << " s: the path to (" << goal_.transpose() << ") is " << length_m << " m, not " << kProgressM
                << " m shorter than the " << progress_mark_m_ << " m at t=" << progress_since_s_
                << " s; goal reported unreachable");
  ++counters_.progress_timeouts;
  counters_.progress_timeout_events.push_back({{"t_s", t},
                                               {"goal", {goal_.x(), goal_.y(), goal_.z()}},
                                               {"mark_t_s", progress_since_s_},
                                               {"mark_path_m", progress_mark_m_},
                                               {"path_m", length_m}});
  DropGoal(s);
  retrace_end_ = kNowhere;
  ClearBlindEdge();
  return true;
}

void Navigator::PlanIfNeeded(double t, const vehicle::State& s) {
  if (replan_path_ && retrace_end_.allFinite()) {
    if ((s.p - retrace_end_).norm() > kRetraceDoneM)
      replan_path_ = false;
    else
      retrace_end_ = kNowhere;
  }
  if (!have_goal_ || !replan_path_) return;
  map_->Join(t, JoinSite::kAtPathPlan);  // the map and grid the path is planned on
  if (!have_goal_ || !replan_path_) return;
  // One clock for the plan: its wall time goes to the stage total and to this second's planner_ms.
  const Stopwatch w;
  Plan(t, s, w);
  const double plan_s = w.ElapsedSeconds();
  profiler_->stages.path_planning += plan_s;
  profiler_->second.planner += plan_s;
}

// Path planning (D*+): on a new goal, when a scan blocked the path, and at every planning call (a
// repair of the same search, cheap). An unreachable goal is dropped and reported to the
// exploration planner at its next call, which is brought forward to now.
void Navigator::Plan(double t, const vehicle::State& s, const Stopwatch& w) {
  const mapping::OccupancyMap& map = map_->map();
  planning::DStarPlus& dsp = *path_planner_;
  replan_path_ = false;
  ShiftGoal(t);
  planning::PlanResult plan = PlanFrom(s.p);
  // No fresh-plan check after a repair: the repair agrees with a fresh plan (D*+'s g and rhs are
  // doubles; tests/planning: RepairedSearchAgreesWithFreshPlanOverRandomMissions).
  Vec3 escape;
  if (plan.status == planning::PlanResult::kStartBlocked &&
      planning::NearestPassableCell(dsp, s.p, kEscapeM, &escape)) {
    plan = PlanFrom(escape);
    if (plan.found()) plan.waypoints.insert(plan.waypoints.begin(), s.p);
    ++counters_.escapes;
  }
  std::vector<Vec3> retrace;
  if (options_.retrace && (plan.start_isolated || plan.status == planning::PlanResult::kStartBlocked) &&
      trail_.Retrace(
          map, s.p, [&](const Vec3& b) { return PlanFrom(b); }, kRetraceTries, &plan, &retrace)) {
    CB_DEBUG("t=" << t << " s: the way to (" << goal_.transpose() << ") is cut off here; flying back " << retrace.size()
                  << " breadcrumbs along the trail first");
    ++counters_.retraces;
    RestartProgress();  // flying back along the trail lengthens the path on purpose
  } else {
    retrace.clear();
  }
  CB_DEBUG("t=" << t << " s: path plan " << (going_home_ ? "home" : "to goal") << ": "
                << planning::ToString(plan.status) << ", " << plan.expansions << " expansions, "
                << (plan.repaired         ? "repaired"
                    : plan.policy_restart ? "restarted by policy"
                                          : "new search")
                << ", " << w.ElapsedSeconds() * 1e3 << " ms");
  bool dead_edge = false;  // the path stops at an edge already waited at (dead_edges_)
  Vec3 dead_edge_at;
  // The reference: the retrace, then the plan, cut at the edge of the known space. The cut applies
  // to the planned part only: the retrace is the flown trail, safe as flown.
  auto set_reference = [&]() {
    reference_.path = plan.waypoints;
    dead_edge = false;
    if (options_.known_space_only) {
      const Vec3 edge = CutAtUnknown(map, &reference_.path, options_.body_radius_m, options_.vertical_half_fov_rad,
                                     kNoHorizon, ProbeSurfaces());
      if (edge.allFinite()) {
        dead_edge = AtDeadEdge(edge);
        if (dead_edge)
          dead_edge_at = edge;
        else
          SetBlindEdge(edge);
      } else {
        ClearBlindEdge();
      }
    }
    reference_.path.insert(reference_.path.begin(), retrace.begin(), retrace.end());
  };
  if (plan.found()) {
    set_reference();
    if (!retrace.empty()) retrace_end_ = retrace.back();
    if (GlobalLogLevel() == LogLevel::kDebug) {
      std::ostringstream corners;
      for (const Vec3& c : plan.path) corners << " (" << c.transpose() << ")";
      CB_DEBUG("t=" << t << " s: path cost " << plan.cost << ", " << control::Polyline(plan.waypoints).length_m()
                    << " m, corners" << corners.str() << "; flown " << control::Polyline(reference_.path).length_m()
                    << " m to (" << reference_.path.back().transpose() << ")"
                    << (blind_edge_.allFinite() ? ", cut at the known space's edge" : ""));
    }
  }
  // A dead edge where the vehicle already is (a blind stop that no retrace helped, or a climb
  // stopped there) cuts every path that leaves it upwards or downwards: the paths to the next goals
  // are first tried back along the trail, as at a blind stop, rather than given up one after
  // another at once; at take-off, where there is no trail, the surface probe may be waived
  // (WaiveSurfaces).
  if (dead_edge && (s.p - dead_edge_at).norm() < 1.0) {
    const Retrace way_back = BlindRetrace(t, s, dead_edge_at);
    if (way_back == Retrace::kRetracing) {
      ++counters_.retraces;
      dead_edge = false;
      ClearBlindEdge();
    } else if (WaiveSurfaces(t, s, way_back, retrace.empty() ? &plan : nullptr)) {  // a plan from the vehicle
      set_reference();  // without the probe: a dead edge it meets now is given up below
    }
  }
  if (dead_edge) {
    GiveUpAtDeadEdge(t, s, dead_edge_at);
  } else if (plan.found() && ProgressTimedOut(t, s, control::Polyline(plan.path).length_m())) {
    // Given up: told to the planner as a goal that cannot be reached.
  } else if (!plan.found()) {
    DropGoal(s);
    CB_DEBUG("t=" << t << " s: no path from (" << s.p.transpose() << ") to (" << goal_.transpose()
                  << "): " << planning::ToString(plan.status) << " " << plan.message);
    going_home_ = false;
  }
}

}  // namespace cb::sim
