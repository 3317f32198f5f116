#include "exploration/plugin_planner.h"

#include <dlfcn.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>

#include <cavebench/planner_api.h>

#include "core/error.h"
#include "exploration/planner_registry.h"
#include "mapping/occupancy_map.h"

namespace cb::exploration {

namespace {

namespace api = ::cavebench;

api::Vec3 ToApi(const Vec3& v) { return {v.x(), v.y(), v.z()}; }
Vec3 FromApi(const api::Vec3& v) { return {v.x, v.y, v.z}; }
api::VoxelKey ToApi(const octomap::OcTreeKey& k) { return {{k[0], k[1], k[2]}}; }
octomap::OcTreeKey FromApi(const api::VoxelKey& k) { return octomap::OcTreeKey(k.k[0], k.k[1], k.k[2]); }
api::Voxel ToApi(mapping::VoxelState s) {
  switch (s) {
    case mapping::VoxelState::kFree:
      return api::Voxel::kFree;
    case mapping::VoxelState::kOccupied:
      return api::Voxel::kOccupied;
    default:
      return api::Voxel::kUnknown;
  }
}
api::VehicleState ToApi(const vehicle::State& s) {
  api::VehicleState out;
  out.position = ToApi(s.p);
  out.velocity = ToApi(s.v);
  out.roll_rad = s.roll;
  out.pitch_rad = s.pitch;
  out.yaw_rad = s.yaw;
  return out;
}

std::string Show(const Vec3& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%g, %g, %g)", p.x(), p.y(), p.z());
  return buf;
}

/// The map through the API's query interface.
class MapAdapter final : public api::MapView {
 public:
  explicit MapAdapter(const mapping::OccupancyMap& map) : map_(map) {}
  double resolution_m() const override { return map_.resolution_m(); }
  api::Voxel StateAt(const api::Vec3& p) const override { return ToApi(map_.State(FromApi(p))); }
  api::Voxel StateAt(const api::VoxelKey& key) const override { return ToApi(map_.State(FromApi(key))); }
  bool KeyOf(const api::Vec3& p, api::VoxelKey* key) const override {
    octomap::OcTreeKey k;
    if (!map_.Key(FromApi(p), &k)) return false;
    *key = ToApi(k);
    return true;
  }
  api::Vec3 CenterOf(const api::VoxelKey& key) const override { return ToApi(map_.Center(FromApi(key))); }

 private:
  const mapping::OccupancyMap& map_;
};

/// An open plugin library (dlclose when the last planner of it is gone).
class PluginLibrary {
 public:
  /// Opens `path` and checks its entry point and API version; InputErrors name `file`, `key` and
  /// the library.
  PluginLibrary(const std::string& path, const std::string& file, const std::string& key) : path_(path) {
    if (!std::filesystem::exists(path)) throw InputError(file, key, "planner plugin '" + path + "': no such file");
    if (!std::filesystem::is_regular_file(path))
      throw InputError(file, key, "planner plugin '" + path + "': not a regular file");
    // RTLD_NOW: an unresolved symbol is an error here, not a crash in the middle of a flight.
    // RTLD_LOCAL: the plugin's symbols do not leak into the process (two plugins may define the
    // same names).
    handle_ = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (handle_ == nullptr) {
      const char* err = ::dlerror();
      throw InputError(file, key,
                       "planner plugin '" + path + "' cannot be loaded as a shared library: " +
                           (err != nullptr ? err : "unknown dlopen error"));
    }
    ::dlerror();
    void* entry = ::dlsym(handle_, CAVEBENCH_PLANNER_ENTRY_POINT);
    if (entry == nullptr) {
      ::dlclose(handle_);
      throw InputError(file, key,
                       "planner plugin '" + path +
                           "' has no entry point " CAVEBENCH_PLANNER_ENTRY_POINT
                           "() (define it with CAVEBENCH_PLANNER_PLUGIN(Class, name, description))");
    }
    using Entry = const api::PluginInfo* (*)();
    const api::PluginInfo* info = nullptr;
    try {
      info = reinterpret_cast<Entry>(entry)();
    } catch (...) {
      info = nullptr;
    }
    if (info == nullptr) {
      ::dlclose(handle_);
      throw InputError(file, key, "planner plugin '" + path + "': its entry point returned no PluginInfo");
    }
    if (info->api_version != api::kPlannerApiVersion) {
      const int version = info->api_version;
      ::dlclose(handle_);
      throw InputError(file, key,
                       "planner plugin '" + path + "' was built for planner API version " + std::to_string(version) +
                           ", this cavebench loads version " + std::to_string(api::kPlannerApiVersion) +
                           " only: rebuild the plugin against this cavebench's include/cavebench/planner_api.h");
    }
    if (info->create == nullptr || info->destroy == nullptr || info->name == nullptr || info->name[0] == '\0') {
      ::dlclose(handle_);
      throw InputError(file, key, "planner plugin '" + path + "': its PluginInfo lacks a name, create or destroy");
    }
    info_ = info;
    name_ = info->name;
  }
  ~PluginLibrary() { ::dlclose(handle_); }
  PluginLibrary(const PluginLibrary&) = delete;
  PluginLibrary& operator=(const PluginLibrary&) = delete;

  const api::PluginInfo& info() const { return *info_; }
  const std::string& path() const { return path_; }
  const std::string& name() const { return name_; }
  /// "planner plugin 'NAME' (PATH)", the prefix of every message about it.
  std::string Who() const { return "planner plugin '" + name_ + "' (" + path_ + ")"; }

 private:
  std::string path_;
  std::string name_;
  void* handle_ = nullptr;
  const api::PluginInfo* info_ = nullptr;
};

/// The top-level entries of planner.plugin.options as the API passes them: key -> YAML text.
std::map<std::string, std::string> OptionMap(const RawYaml& raw, const std::string& file) {
  const YAML::Node node = raw.Node();
  std::map<std::string, std::string> out;
  if (!node.IsDefined() || node.IsNull()) return out;
  if (!node.IsMap())
    throw InputError(file, "planner.plugin.options",
                     "expected a mapping of the plugin's option names to values (got " + raw.text + ")");
  for (const auto& kv : node) {
    const std::string key = kv.first.Scalar();
    if (kv.second.IsScalar()) {
      out[key] = kv.second.Scalar();
    } else {
      YAML::Emitter e;
      e << YAML::Flow << kv.second;
      out[key] = e.c_str();
    }
  }
  return out;
}

class PluginPlanner final : public ExplorationPlanner {
 public:
  PluginPlanner(std::shared_ptr<PluginLibrary> library, api::Planner* planner, std::string scenario_file)
      : library_(std::move(library)), planner_(planner), scenario_file_(std::move(scenario_file)) {}
  ~PluginPlanner() override {
    try {
      library_->info().destroy(planner_);
    } catch (...) {
      // A destructor that throws cannot be reported from here; the planner is gone either way.
    }
  }

  Decision Plan(const PlannerInput& in) override {
    if (!fault_.empty()) Fail(in.t_s, fault_ + ", reported at the next planning call");
    api::PlanRequest r;
    r.t_s = in.t_s;
    r.vehicle = ToApi(in.state);
    r.home = ToApi(in.home);
    r.bounds = {ToApi(in.bounds.min), ToApi(in.bounds.max)};
    std::optional<MapAdapter> map;
    if (in.map != nullptr) map.emplace(*in.map);
    r.map = map ? &*map : nullptr;
    r.time_left_s = in.time_left_s;
    r.return_home = in.return_home;
    r.goal_reached = in.goal_reached;
    r.goal_unreachable = in.goal_unreachable;
    r.last_goal = ToApi(in.last_goal);
    api::PlanAnswer a;
    try {
      a = planner_->Plan(r);
    } catch (const std::exception& e) {
      Fail(in.t_s, "Plan() threw: " + std::string(e.what()));
    } catch (...) {
      Fail(in.t_s, "Plan() threw an exception that is not a std::exception");
    }
    Decision d;
    d.reason = a.reason;
    d.frontiers = a.frontiers;
    switch (a.kind) {
      case api::PlanAnswer::Kind::kGoal:
        d.kind = Decision::Kind::kGoal;
        break;
      case api::PlanAnswer::Kind::kHome:
        d.kind = Decision::Kind::kHome;
        return d;
      case api::PlanAnswer::Kind::kFinished:
        d.kind = Decision::Kind::kFinished;
        return d;
      case api::PlanAnswer::Kind::kKeep:
        d.kind = Decision::Kind::kKeep;
        return d;
      default:
        Fail(in.t_s, "Plan() answered an unknown kind " + std::to_string(static_cast<int>(a.kind)));
    }
    d.goal = FromApi(a.goal);
    if (!d.goal.allFinite()) Fail(in.t_s, "Plan() answered the goal " + Show(d.goal) + ", which is not a finite point");
    if (!in.bounds.Contains(d.goal))
      Fail(in.t_s, "Plan() answered the goal " + Show(d.goal) + ", outside the exploration bounds " +
                       Show(in.bounds.min) + " .. " + Show(in.bounds.max));
    d.has_yaw = a.has_yaw;
    d.goal_yaw_rad = a.goal_yaw_rad;
    if (d.has_yaw && !std::isfinite(d.goal_yaw_rad))
      Fail(in.t_s, "Plan() answered a goal yaw that is not a finite number");
    return d;
  }

  std::string name() const override { return library_->name(); }

  // Runs on the map stage's worker thread: a fault is kept and reported by the next Plan(), on the
  // mission's thread (an exception must not leave a worker task), and the plugin is not called again.
  void OnMapUpdate(const mapping::OccupancyMap& map, const mapping::ChangeSet& changes,
                   const vehicle::State& state) override {
    if (!fault_.empty()) return;
    changes_.clear();
    changes_.reserve(changes.size());
    for (const auto* list : {&changes.newly_known, &changes.state_changed})
      for (const octomap::OcTreeKey& k : *list)
        changes_.push_back({ToApi(k), ToApi(map.Center(k)), ToApi(map.State(k))});
    const MapAdapter view(map);
    api::ScanUpdate u;
    u.map = &view;
    u.changes = &changes_;
    u.vehicle = ToApi(state);
    try {
      planner_->OnScan(u);
      frontiers_ = planner_->NumFrontiers();
    } catch (const std::exception& e) {
      fault_ = "OnScan() threw: " + std::string(e.what());
    } catch (...) {
      fault_ = "OnScan() threw an exception that is not a std::exception";
    }
  }

  size_t num_frontiers() const override { return frontiers_; }

  std::vector<Vec3> FrontierPositions() const override {
    std::vector<Vec3> out;
    if (!fault_.empty()) return out;
    try {
      for (const api::Vec3& p : planner_->FrontierPositions()) out.push_back(FromApi(p));
    } catch (...) {
      out.clear();  // snapshots only: the flight does not depend on it
    }
    return out;
  }

 private:
  // The run ends here, without a summary: the scenario file is named, no key (none is wrong).
  [[noreturn]] void Fail(double t_s, const std::string& what) const {
    char at[48];
    std::snprintf(at, sizeof at, " (planning call at t = %.2f s)", t_s);
    throw InputError(scenario_file_, "", library_->Who() + ": " + what + at);
  }

  std::shared_ptr<PluginLibrary> library_;
  api::Planner* planner_;
  std::string scenario_file_;
  std::vector<api::VoxelChange> changes_;
  size_t frontiers_ = 0;
  std::string fault_;
};

void ValidatePlugin(const PlannerOptions& options, const std::string& file) {
  PlannerContext context;
  context.scenario_file = file;
  // Loading the library and constructing its planner is the plugin's check of its options.
  MakePluginPlanner(options.block<PluginOptions>("plugin"), context);
}

const RegisterOptionBlock<PluginOptions> kPluginBlock("plugin", "planner plugin: its shared library and options");
const RegisterPlanner kPlugin(
    {.name = "plugin",
     .description = "a planner loaded from a shared library (planner.plugin.path; docs/own-planner.md)",
     .options_key = "plugin",
     .make = [](const PlannerOptions& o,
                const PlannerContext& c) { return MakePluginPlanner(o.block<PluginOptions>("plugin"), c); },
     .validate = ValidatePlugin});

}  // namespace

std::string ResolvePluginPath(const std::string& path, const std::string& scenario_file) {
  namespace fs = std::filesystem;
  const fs::path p(path);
  if (p.is_absolute()) return p.lexically_normal().string();
  const fs::path base = scenario_file.empty() ? fs::current_path() : fs::absolute(scenario_file).parent_path();
  return (base / p).lexically_normal().string();
}

std::unique_ptr<ExplorationPlanner> MakePluginPlanner(const PluginOptions& options, const PlannerContext& context) {
  const std::string& file = context.scenario_file;
  if (options.path.empty())
    throw InputError(file, "planner.plugin.path", "planner.name is plugin: expected the plugin's shared library here");
  auto library = std::make_shared<PluginLibrary>(ResolvePluginPath(options.path, file), file, "planner.plugin.path");
  api::PlannerSetup setup;
  setup.options = OptionMap(options.options, file);
  setup.seed = context.seed;
  setup.sensor.min_elevation_rad = context.sensor_fov.min_elevation_rad;
  setup.sensor.max_elevation_rad = context.sensor_fov.max_elevation_rad;
  setup.sensor.half_azimuth_rad = context.sensor_fov.half_azimuth_rad;
  setup.sensor.max_range_m = context.sensor_max_range_m;
  api::Planner* planner = nullptr;
  try {
    planner = library->info().create(setup);
  } catch (const api::OptionError& e) {
    throw InputError(file, "planner.plugin.options." + e.key(), library->Who() + ": " + e.what());
  } catch (const std::exception& e) {
    throw InputError(file, "planner.plugin", library->Who() + " threw while being created: " + e.what());
  } catch (...) {
    throw InputError(file, "planner.plugin",
                     library->Who() + " threw an exception that is not a std::exception while being created");
  }
  if (planner == nullptr) throw InputError(file, "planner.plugin", library->Who() + ": create() returned no planner");
  return std::make_unique<PluginPlanner>(std::move(library), planner, file);
}

}  // namespace cb::exploration
