// What a mission is built from: the world and its ray-tracing scene, the ground truth, the sensor,
// the controller, the exploration planner and the D*+ path planner, with the options derived from
// the scenario (the random streams of the run seed, the sensor's field of view). Everything that
// can fail on bad input fails in BuildMission, before any file is written.
#pragma once

#include <memory>

#include "control/controller.h"
#include "exploration/planner.h"
#include "planning/dstar_plus.h"
#include "sensor/sensor.h"
#include "sim/profiler.h"
#include "sim/scenario.h"
#include "vehicle/quadrotor.h"
#include "world/embree_scene.h"
#include "world/ground_truth.h"
#include "world/world.h"

namespace cb::sim {

// Sub-stream ids for DeriveSeed: each consumer of randomness gets its own stream of the run seed.
constexpr uint64_t kSensorStream = 1;
constexpr uint64_t kPlannerStream = 2;

struct MissionComponents {
  world::World world;
  std::unique_ptr<world::EmbreeScene> scene;
  world::GroundTruth truth;
  std::unique_ptr<sensor::Sensor> sensor;
  std::unique_ptr<control::Controller> controller;
  exploration::SensorFov sensor_fov;  // the sensor's, in the vehicle's level frame (SensorFovOf)
  std::unique_ptr<exploration::ExplorationPlanner> planner;
  std::unique_ptr<planning::DStarPlus> path_planner;  // its home set to the start
  vehicle::State initial;                             // at the world's start pose, at rest
};

/// Builds the components of `loaded`'s mission; set-up and ground-truth wall times go to `st`.
/// Throws InputError on bad input.
MissionComponents BuildMission(const LoadedScenario& loaded, StageTimes* st);

}  // namespace cb::sim
