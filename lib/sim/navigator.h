// The navigator: from the exploration planner's goal to the path the controller flies. It owns the
// goal being flown, the D*+ path to it and the navigation policy of the mission layer, which is the
// project's own (the REF paper hands the D*+ path to the controller as it is):
//  - the known-space cut (mission.known_space_only): the path flown stops where it enters unknown
//    space, and after every scan the next metres of it and (under mission.safety = legacy) the
//    vehicle's own climb are checked again (sim/known_space.h);
//  - blind edges: a goal whose path stays stopped at the same edge of the known space for
//    mission.blind_timeout_s is given up, and a later goal stopping near such a dead edge
//    (mission.blind_repeat_m) is given up at once;
//  - the trail retrace (mission.retrace): when the planner's margin closes the way out of a pocket,
//    or the path stays blind, the vehicle flies back along its own trail (sim/trail.h) to the
//    latest point from which a clear path exists; out of a blind edge once per goal and edge (a path
//    of the same goal that stops there again is waited at and then given up);
//  - the goal shift (path_planner.unseen_surfaces): a goal near rock or an unseen floor or ceiling
//    is flown to the nearest clear known cell within mission.goal_shift_m (0: off);
//  - the start escape: a start that D*+ calls blocked (a wall mapped close by) plans from the
//    nearest passable cell;
//  - the progress timeout (mission.progress_timeout_s): a goal whose planned path has not become
//    kProgressM shorter for that long is given up, however much the vehicle flies meanwhile.
// It reads the map only through the map stage, which it asks to finish a pending update before it
// plans (MapStage::Join). It does not choose goals (the goal stage does) and does not fly (the
// controller and the plant do).
#pragma once

#include <nlohmann/json.hpp>

#include <limits>
#include <vector>

#include "control/controller.h"
#include "core/geometry.h"
#include "core/timer.h"
#include "planning/dstar_plus.h"
#include "sim/profiler.h"
#include "sim/trail.h"
#include "vehicle/quadrotor.h"

namespace cb::mapping {
class OccupancyMap;
}

namespace cb::sim {

class MapStage;

/// What the navigator counted over a mission (summary.json).
struct NavigatorCounters {
  int unreachable_goals = 0;  // goals given up: no path, or blind
  int escapes = 0;            // paths planned from a nearby passable cell (start too close to a wall)
  int goal_shifts = 0;        // paths planned to a nearby clear cell (goal near rock or an unseen surface)
  int retraces = 0;           // paths that first fly back along the trail
  int blind_stops = 0;        // goals given up at the edge of the known space
  int blind_repeats = 0;      // of those, given up at once near a dead edge
  int progress_timeouts = 0;  // goals given up because their path did not become shorter
  int surface_waivers = 0;    // goals flown without the surface probe (Navigator::surfaces_waived_)
  nlohmann::json blind_stop_events = nlohmann::json::array();  // every blind stop: t_s, edge, repeat, homing
  // Every progress timeout: t_s, goal, mark_t_s and mark_path_m (the last mark), path_m (the last path).
  nlohmann::json progress_timeout_events = nlohmann::json::array();
};

class Navigator {
 public:
  struct Options {
    bool known_space_only = true;      // mission.known_space_only
    double blind_timeout_s = 5.0;      // mission.blind_timeout_s
    double blind_repeat_m = 1.0;       // mission.blind_repeat_m
    bool retrace = true;               // mission.retrace: the trail retrace
    double goal_shift_m = 1.5;         // mission.goal_shift_m: the goal shift's radius (m), 0 = off
    double progress_timeout_s = 60.0;  // mission.progress_timeout_s (s), 0 = off
    double goal_tolerance_m = 1.0;     // planner.goal_tolerance_m: a path this short has arrived
    bool unseen_surfaces = true;       // path_planner.unseen_surfaces
    double body_radius_m = 0.4;        // vehicle.radius_m
    double max_speed_mps = 1.5;        // vehicle.max_speed_mps
    // The sensor's vertical half field of view: a path segment steeper than this climbs or
    // descends into its blind cone (the smaller of the two elevation limits).
    double vertical_half_fov_rad = 0.2617993877991494;
    // With known_space_only, after each scan: the vehicle's own climb over kClimbLookaheadS is
    // checked for suspected rock (off under mission.safety = body_clearance, which keeps the body
    // off unknown space above and below at every control step).
    bool own_climb_check = true;
    bool blind_probe_surfaces = false;  // mission.blind_probe_surfaces (CutAtUnknown's probe_surfaces)
  };

  // Distinct trail cells tried when leaving a pocket.
  static constexpr int kRetraceTries = 200;
  // A retrace is done this close to its last breadcrumb (m).
  static constexpr double kRetraceDoneM = 0.75;
  // Edges of the known space closer than this (m) are the same edge: a new one restarts the blind
  // wait, the same one does not; a retrace is tried once per goal and edge.
  static constexpr double kSameEdgeM = 1.0;
  // How far ahead along its path the vehicle re-checks, after each scan, that its climb does not
  // enter an unknown voxel beside mapped rock (m): more than the stopping distance at 1.5 m/s.
  static constexpr double kRecheckHorizonM = 4.0;
  // CutAtUnknown over the whole path.
  static constexpr double kNoHorizon = std::numeric_limits<double>::infinity();
  // The vehicle's own climb is checked this far ahead in time (s), when it climbs or descends
  // faster than kMinClimbMps (m/s) and steeper than the sensor's vertical field of view.
  static constexpr double kClimbLookaheadS = 0.5;
  static constexpr double kMinClimbMps = 0.2;
  // A goal in a cell the path planner keeps clear is moved to the nearest passable cell within
  // Options::goal_shift_m (mission.goal_shift_m; 1.5 m by default: two cells at 0.5 m, enough to
  // step off an unseen floor's cell and its clearance).
  // A start D*+ calls blocked plans from the nearest passable cell within this distance (m).
  static constexpr double kEscapeM = 2.0;
  // The progress timeout: the planned path to the goal must become this much shorter (m) than at
  // the last mark within Options::progress_timeout_s, or the goal is given up (ProgressTimedOut). A path can
  // be found at every plan while the vehicle comes no nearer: every way to the goal runs through
  // unknown space and the cheapest one changes from scan to scan (a surface that flickers between
  // occupied and free as the viewpoint moves), so the vehicle turns between two edges of the known
  // space and arrives at neither; the blind-edge wait starts only at an edge.
  static constexpr double kProgressM = 1.0;

  /// `map` finishes pending map updates before the navigator reads the map or plans on the grid;
  /// path planning's wall time goes to `profiler`. The vehicle starts at `start`.
  Navigator(const Options& options, planning::DStarPlus* path_planner, MapStage* map, Profiler* profiler,
            const Vec3& start);

  // ---- Goals, from the goal stage.
  /// Flies to `goal` from now on (home when `homing`): the path is planned at the next PlanIfNeeded.
  void SetGoal(const Vec3& goal, bool homing, bool has_yaw, double yaw_rad);
  /// At a planning call: the current goal's path is re-planned (a repair, cheap) after it.
  void RequestReplanAfterPlanning() { replan_path_ = have_goal_; }
  /// Whether the vehicle at p is within `tolerance_m` of the goal or of where its path leads.
  bool Reached(const Vec3& p, double tolerance_m) const;
  bool has_goal() const { return have_goal_; }
  bool going_home() const { return going_home_; }
  const Vec3& goal() const { return goal_; }
  /// The last goal was given up since the last planning call (told to the planner, then cleared).
  bool TakeGoalUnreachable() {
    const bool u = goal_unreachable_;
    goal_unreachable_ = false;
    return u;
  }
  /// A goal was given up during the last call: the goal stage brings its next call forward.
  bool TakeGoalDropped() {
    const bool d = dropped_;
    dropped_ = false;
    return d;
  }

  // ---- The steps of the mission loop, in its order.
  /// After each finished map update (from MapStage::Join): a path a scan made impassable is
  /// re-planned, and the known-space checks of the path ahead and the vehicle's own climb run.
  void OnScanFinished(double t, const vehicle::State& s, const mapping::OccupancyMap& map);
  /// The blind-edge rules: the vehicle has come to the edge its path stops at; wait, retrace or
  /// give the goal up.
  void SuperviseBlindEdge(double t, const vehicle::State& s);
  /// Plans the path to the goal when it is new, blocked, or due after a planning call.
  void PlanIfNeeded(double t, const vehicle::State& s);
  /// The flown trajectory, one breadcrumb per kSpacingM.
  void AddToTrail(const Vec3& p) { trail_.Add(p); }

  const control::Reference& reference() const { return reference_; }
  const NavigatorCounters& counters() const { return counters_; }
  /// The edge of the known space the current path stops at (NaN: none).
  const Vec3& blind_edge() const { return blind_edge_; }
  const std::vector<Vec3>& dead_edges() const { return dead_edges_; }

 private:
  planning::PlanResult PlanFrom(const Vec3& from) const;
  // The trail retrace out of a path stopped at `edge` (a blind wait that timed out, or a dead edge
  // where the vehicle is): kRetracing, kNotTried when off or already tried for this goal and edge,
  // kNoWayBack when no breadcrumb of the trail has a clear path.
  enum class Retrace { kRetracing, kNotTried, kNoWayBack };
  Retrace BlindRetrace(double t, const vehicle::State& s, const Vec3& edge);
  // Whether the surface probe is waived for the current goal instead of giving it up (see
  // surfaces_waived_); true when it now is. The path is then re-cut without it by the caller.
  // `plan`: the plan from the vehicle just made, if any (else one is made here).
  bool WaiveSurfaces(double t, const vehicle::State& s, Retrace retrace, const planning::PlanResult* plan);
  // Whether CutAtUnknown probes unseen surfaces for the current goal's path.
  bool ProbeSurfaces() const { return options_.blind_probe_surfaces && !surfaces_waived_; }
  bool RetracedFrom(const Vec3& edge) const;
  // After the blind wait: the goal is given up at blind_edge_, which becomes a dead edge (not
  // when homing).
  void BlindStop(double t, const vehicle::State& s);
  bool AtDeadEdge(const Vec3& edge) const;
  void GiveUpAtDeadEdge(double t, const vehicle::State& s, const Vec3& edge);
  void SetBlindEdge(const Vec3& edge);
  void ClearBlindEdge();
  void DropGoal(const vehicle::State& s);
  void ShiftGoal(double t);
  // The progress timeout at a found plan of `length_m`: true when the goal was given up.
  bool ProgressTimedOut(double t, const vehicle::State& s, double length_m);
  void RestartProgress() {
    progress_mark_m_ = std::numeric_limits<double>::infinity();
    progress_since_s_ = -1.0;
  }
  // `w` was started by PlanIfNeeded: the trace's plan time is the one the profile counts.
  void Plan(double t, const vehicle::State& s, const Stopwatch& w);

  Options options_;
  planning::DStarPlus* path_planner_;
  MapStage* map_;
  Profiler* profiler_;

  control::Reference reference_;
  bool have_goal_ = false, going_home_ = false;
  Vec3 goal_;
  // Where the path leads: the goal, or the passable cell nearest to it when D*+ keeps the goal's
  // own cell clear (ShiftGoal); arrival is judged at either.
  Vec3 path_goal_;
  bool replan_path_ = false;       // re-plan the path to the current goal (blocked, or periodic)
  bool goal_unreachable_ = false;  // the last goal had no path (told to the planner)
  bool dropped_ = false;           // a goal was dropped since TakeGoalDropped

  Vec3 blind_edge_;              // where the current path stops at unknown space (NaN: nowhere)
  double blind_arrived_s_ = -1;  // when the vehicle came within 1 m of blind_edge_ (-1: not yet)
  // Where a goal was given up after the vehicle had waited blind_timeout_s at the edge of the
  // known space and no retrace helped: from there the vehicle has seen what it will see. A later
  // goal whose path stops within blind_repeat_m of such an edge is given up at once, not flown to
  // and waited at again. Homing is exempt: the way home is never given up for this.
  std::vector<Vec3> dead_edges_;
  // While the vehicle flies back along its trail, the path is not re-planned until it is within
  // kRetraceDoneM of the retrace's last breadcrumb, or the goal changes: the trail is flown space,
  // which the planner's margin may call impassable (that is why it is flown).
  Vec3 retrace_end_;
  // mission.blind_probe_surfaces: the current goal's path is cut without the surface probe. Set
  // after the blind wait when the probe holds the path at an edge where the vehicle stands (without
  // it the path leads more than kSameEdgeM on), the trail offers no way back and the vehicle has
  // never been more than kSameEdgeM from there: a climb or descent out of the take-off hover. No
  // scan from a hover sees the voxels beyond the body in the blind cone above or below it, and the
  // vehicle has no other viewpoint to go back to, so the probe would end the mission there (every
  // later goal cut at that edge). The goal is flown under the rules without the probe instead; a
  // new goal probes again. Anywhere else the goal is given up as at any blind edge.
  bool surfaces_waived_ = false;
  // Every blind retrace: the goal it was for and the edge it left (RetracedFrom).
  struct RetraceMark {
    Vec3 goal, edge;
  };
  std::vector<RetraceMark> retraced_from_;
  // The progress timeout's mark: the path length to beat by kProgressM and when it was planned
  // (-1: the next plan is the mark; after a new goal or a retrace).
  double progress_mark_m_ = std::numeric_limits<double>::infinity();
  double progress_since_s_ = -1.0;
  Trail trail_;
  NavigatorCounters counters_;
};

}  // namespace cb::sim
