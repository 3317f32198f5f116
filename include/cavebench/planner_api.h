// The cavebench planner plugin API: what an exploration planner built outside cavebench implements
// so that `cavebench run` and `cavebench sweep` fly it on the same caves, with the same sensor,
// map, path planner and controller as the bundled planners (scenario: `planner.name: plugin`,
// `planner.plugin: {path: libmine.so, options: {...}}`; docs/own-planner.md).
//
// This header is the whole API: it needs the C++ standard library only, not cavebench's own headers
// or libraries (OctoMap, PCL, Embree stay inside cavebench). The map is seen through MapView, a
// query interface; what a scan changed arrives as a list of voxels. The planner answers with a
// goal, home, finished or keep; cavebench plans the path to the goal and flies it.
//
// A plugin is a shared library that defines one planner class and registers it with
// CAVEBENCH_PLANNER_PLUGIN(Class, "name", "one-line description"). cavebench loads it with dlopen,
// calls the entry point cavebench_planner_plugin(), refuses the plugin unless its api_version is
// CAVEBENCH_PLANNER_API_VERSION, and constructs the class with a PlannerSetup. The constructor
// checks the options and throws cavebench::OptionError naming the key for a bad one. Since the
// interface is C++ (std::string, std::vector, virtual calls), build the plugin with the compiler and
// standard library cavebench was built with (find_package(cavebench) on the same system).
//
// Determinism: a plugin must decide from its inputs only (the map, the request, its options and
// PlannerSetup::seed for any randomness), never from the wall clock, thread timing or addresses.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

/// The version of this interface. cavebench loads a plugin only when its PluginInfo::api_version
/// equals the version cavebench was built with; any change to the types below raises it.
#define CAVEBENCH_PLANNER_API_VERSION 1

namespace cavebench {

inline constexpr int kPlannerApiVersion = CAVEBENCH_PLANNER_API_VERSION;

/// A point or direction in the world frame (m; z up).
struct Vec3 {
  double x = 0.0, y = 0.0, z = 0.0;
};
inline Vec3 operator+(const Vec3& a, const Vec3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vec3 operator-(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3 operator*(double s, const Vec3& a) { return {s * a.x, s * a.y, s * a.z}; }
inline double Dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline double Norm(const Vec3& a) { return std::sqrt(Dot(a, a)); }
inline double Distance(const Vec3& a, const Vec3& b) { return Norm(a - b); }

/// An axis-aligned box (m).
struct Box {
  Vec3 min, max;
  bool Contains(const Vec3& p) const {
    return p.x >= min.x && p.x <= max.x && p.y >= min.y && p.y <= max.y && p.z >= min.z && p.z <= max.z;
  }
};

/// What the map knows about a voxel.
enum class Voxel : int { kUnknown = 0, kFree = 1, kOccupied = 2 };

/// A voxel's index in the map's grid (the map's own key: equal keys are the same voxel; the key of
/// the neighbour one voxel along +x is k[0] + 1, and so on).
struct VoxelKey {
  uint16_t k[3] = {0, 0, 0};
  bool operator==(const VoxelKey& o) const { return k[0] == o.k[0] && k[1] == o.k[1] && k[2] == o.k[2]; }
  bool operator!=(const VoxelKey& o) const { return !(*this == o); }
};

/// One voxel a scan made known or changed: its key, its centre and its state after the scan.
struct VoxelChange {
  VoxelKey key;
  Vec3 center;
  Voxel state = Voxel::kUnknown;
};

/// The vehicle's state (world frame).
struct VehicleState {
  Vec3 position;  // m
  Vec3 velocity;  // m/s
  double roll_rad = 0.0, pitch_rad = 0.0, yaw_rad = 0.0;
};

/// Where the sensor looks, in the vehicle's level, heading-aligned frame: elevations in
/// [min_elevation_rad, max_elevation_rad] above the horizontal and azimuths within
/// half_azimuth_rad of the heading (pi: all round).
struct SensorView {
  double min_elevation_rad = -1.5707963267948966;
  double max_elevation_rad = 1.5707963267948966;
  double half_azimuth_rad = 3.141592653589793;
  double max_range_m = 0.0;  // the sensor's range (m)
};

/// The occupancy map, read-only. Valid during the call it is passed to only.
class MapView {
 public:
  /// Edge length of a voxel (m).
  virtual double resolution_m() const = 0;
  /// The state of the voxel holding p (kUnknown outside the map's range).
  virtual Voxel StateAt(const Vec3& p) const = 0;
  virtual Voxel StateAt(const VoxelKey& key) const = 0;
  /// The key of the voxel holding p; false when p lies outside the map's range.
  virtual bool KeyOf(const Vec3& p, VoxelKey* key) const = 0;
  /// The centre of a voxel (m).
  virtual Vec3 CenterOf(const VoxelKey& key) const = 0;

 protected:
  ~MapView() = default;
};

/// After every scan is integrated into the map.
struct ScanUpdate {
  const MapView* map = nullptr;
  /// The voxels this scan made known (unknown before) or whose state it changed, each once.
  const std::vector<VoxelChange>* changes = nullptr;
  VehicleState vehicle;  // at the scan
};

/// At a planning call.
struct PlanRequest {
  double t_s = 0.0;  // simulated time (s)
  VehicleState vehicle;
  Vec3 home;                     // the mission's start (m)
  Box bounds;                    // exploration bounds: every goal must lie inside (m)
  const MapView* map = nullptr;  // null when the mission maps nothing
  double time_left_s = 0.0;      // mission budget left (s)
  bool return_home = true;       // the mission flies home at the end (answer kHome when done)
  bool goal_reached = false;     // the previous goal was reached since the last call
  /// The path planner found no way to the previous goal (last_goal), or the vehicle could not see
  /// its way there: choose another one.
  bool goal_unreachable = false;
  Vec3 last_goal;
};

/// A planner's answer to a PlanRequest.
struct PlanAnswer {
  enum class Kind {
    kGoal,      // fly to `goal` (a finite point inside the bounds)
    kHome,      // exploration is over: fly home and end the mission there
    kFinished,  // nothing left to do: end the mission
    kKeep,      // keep the current goal
  };
  Kind kind = Kind::kKeep;
  Vec3 goal;
  bool has_yaw = false;  // fly to goal_yaw_rad as well
  double goal_yaw_rad = 0.0;
  std::string reason;    // why (logged with --verbose, in the decision trace)
  size_t frontiers = 0;  // size of the set the decision was taken over (timeseries.csv `frontiers`)

  static PlanAnswer Goal(const Vec3& goal, std::string reason) {
    PlanAnswer a;
    a.kind = Kind::kGoal;
    a.goal = goal;
    a.reason = std::move(reason);
    return a;
  }
  static PlanAnswer Home(std::string reason) {
    PlanAnswer a;
    a.kind = Kind::kHome;
    a.reason = std::move(reason);
    return a;
  }
  static PlanAnswer Finished(std::string reason) {
    PlanAnswer a;
    a.kind = Kind::kFinished;
    a.reason = std::move(reason);
    return a;
  }
  static PlanAnswer Keep() { return {}; }
};

/// What a plugin planner is constructed with.
struct PlannerSetup {
  /// planner.plugin.options, top level: key -> value as YAML text (a scalar as written, a list or
  /// mapping in flow style, e.g. "[1, 2]").
  std::map<std::string, std::string> options;
  /// The planner's own random stream of the run's seed: the only source of randomness allowed.
  uint64_t seed = 1;
  SensorView sensor;
};

/// A bad plugin option: cavebench reports it as "SCENARIO: key 'planner.plugin.options.KEY': MESSAGE"
/// and exits with code 2.
class OptionError : public std::runtime_error {
 public:
  OptionError(std::string key, const std::string& message) : std::runtime_error(message), key_(std::move(key)) {}
  const std::string& key() const { return key_; }

 private:
  std::string key_;
};

/// The interface a plugin planner implements.
class Planner {
 public:
  virtual ~Planner() = default;
  /// Decides the next goal: called when the goal is reached, given up or no longer useful, and at
  /// least every planner.replan_period_s.
  virtual PlanAnswer Plan(const PlanRequest& request) = 0;
  /// After every scan, with the voxels it changed: incremental structures update here.
  virtual void OnScan(const ScanUpdate& /*update*/) {}
  /// The current frontier set (timeseries.csv, snapshots); empty if the planner keeps none.
  virtual size_t NumFrontiers() const { return 0; }
  virtual std::vector<Vec3> FrontierPositions() const { return {}; }
};

/// What the entry point returns. api_version comes first and stays first in every version, so that
/// cavebench can read it from a plugin of any version.
struct PluginInfo {
  int api_version;
  const char* name;                               // the planner's name in summary.json and tables
  const char* description;                        // one line
  Planner* (*create)(const PlannerSetup& setup);  // may throw OptionError
  void (*destroy)(Planner* planner);
};

}  // namespace cavebench

/// The name of the entry point cavebench looks up in a plugin.
#define CAVEBENCH_PLANNER_ENTRY_POINT "cavebench_planner_plugin"

/// Defines the entry point for planner class `Class` (constructed from a const PlannerSetup&).
#define CAVEBENCH_PLANNER_PLUGIN(Class, name, description)                                                      \
  extern "C" __attribute__((visibility("default"))) const ::cavebench::PluginInfo* cavebench_planner_plugin() { \
    static const ::cavebench::PluginInfo info{                                                                  \
        CAVEBENCH_PLANNER_API_VERSION, name, description,                                                       \
        [](const ::cavebench::PlannerSetup& setup) -> ::cavebench::Planner* { return new Class(setup); },       \
        [](::cavebench::Planner* planner) { delete planner; }};                                                 \
    return &info;                                                                                               \
  }
