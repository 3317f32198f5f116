// The mission loop: the one place the stages are called, in a fixed order, on the simulated clock
// of sim/schedule.h. A dynamics step k (t = k * dt) runs:
//  1. the stop flag (a signal): the mission ends now, at t;
//  2. when the sensor is due: the scan, and its map update (MapStage::Submit);
//  3. the goal stage: arrival, a planning call if due, a decision whose latency has passed; homed
//     or finished ends the mission now, at t;
//  4. the navigator: the blind-edge rules, then the path plan if one is needed;
//  5. the controller, when due;
//  6. the plant: one dynamics step; a collision (mission.stop_on_collision) or being stuck ends
//     the mission after this step, at t + dt;
//  7. at t + dt: the trajectory row, due snapshots and the log row, when due.
// Each stage owns its state; the map stage's finished updates reach the recorder and the
// navigator through its listener, at the join. "Ends now" leaves the step at t; "ends after this
// step" completes it (trajectory, snapshots, row) and the mission lasts t + dt.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <memory>
#include <vector>

#include "core/timer.h"
#include "sim/body_clearance.h"
#include "sim/goal_stage.h"
#include "sim/map_stage.h"
#include "sim/mission.h"
#include "sim/mission_setup.h"
#include "sim/navigator.h"
#include "sim/plant.h"
#include "sim/profiler.h"
#include "sim/recorder.h"
#include "sim/schedule.h"

namespace cb::sim {

class MissionLoop {
 public:
  /// The components and the wall clock must outlive the loop.
  MissionLoop(const LoadedScenario& loaded, MissionComponents& components, const RunOptions& run_options,
              Profiler* profiler, const Stopwatch& wall);

  /// Flies the mission to its end; returns the simulated time at the end.
  double Run();

  const MissionEnd& end() const { return end_; }
  const MapStage& map_stage() const { return map_; }
  const Navigator& navigator() const { return navigator_; }
  Plant& plant() { return plant_; }
  const Recorder& recorder() const { return recorder_; }
  uint64_t scans() const { return scan_index_; }
  /// Every contact with the rock and what the mission knew around it (summary.json "contacts").
  const nlohmann::json& contact_records() const { return contact_records_; }
  /// Every scan's pose and time (with RunOptions::profile), to cast them again.
  const std::vector<ScanPose>& scan_poses() const { return scan_poses_; }

 private:
  enum class StepEnd { kContinue, kEndNow, kEndAfterStep };
  StepEnd Step(int64_t k);
  void Sense(double t, const vehicle::State& s);
  StepEnd Fly(double t);
  void TraceContact(double t_after, double clearance_m) const;
  void RecordContact(double t_after);
  /// The points the controller was last given: the body-clearance set, or the map stage's.
  const std::vector<Vec3>& ControllerPoints() const;

  const Scenario& scenario_;
  MissionComponents& c_;
  const RunOptions& run_options_;
  Profiler* profiler_;
  Schedule schedule_;
  MapStage map_;
  Navigator navigator_;
  Plant plant_;
  Recorder recorder_;
  GoalStage goals_;
  MissionEnd end_;
  vehicle::Command command_ = vehicle::Command::Hover();
  uint64_t scan_index_ = 0;
  std::vector<ScanPose> scan_poses_;
  nlohmann::json contact_records_ = nlohmann::json::array();
  bool body_on_;  // mission.safety = body_clearance
  BodyClearance body_;
  std::vector<Vec3> body_points_;
};

}  // namespace cb::sim
