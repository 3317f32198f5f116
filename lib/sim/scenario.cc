#include "sim/scenario.h"

#include <algorithm>

#include "core/error.h"
#include "exploration/planner_registry.h"
#include "exploration/waypoint_planner.h"
#include "sim/resource_estimate.h"
#include "world/world.h"

namespace cb::sim {

namespace {

std::filesystem::path ResolveWorldPath(const std::string& world, const std::filesystem::path& base_dir,
                                       const std::string& file) {
  namespace fs = std::filesystem;
  const fs::path p(world);
  std::vector<fs::path> tried;
  if (p.is_absolute()) {
    tried.push_back(p);
  } else {
    tried.push_back(fs::current_path() / p);
    if (!base_dir.empty()) {
      tried.push_back(base_dir / p);
      tried.push_back(base_dir.parent_path() / p);
    }
  }
  for (const auto& t : tried)
    if (fs::is_regular_file(t)) return fs::weakly_canonical(t);
  std::string where;
  for (const auto& t : tried) where += (where.empty() ? "" : ", ") + t.string();
  throw InputError(file, "world", "world file '" + world + "' not found (tried " + where + ")");
}

}  // namespace

void ValidateScenario(const Scenario& s, const std::string& file) {
  s.sensor.Validate(file, "sensor");
  s.map.Validate(file, "map");
  for (double c : s.mission.checkpoints_s)
    if (c > s.mission.duration_s + 1e-9)
      throw InputError(file, "mission.checkpoints_s",
                       "checkpoint " + std::to_string(c) + " s lies beyond mission.duration_s (" +
                           std::to_string(s.mission.duration_s) + " s)");
  if (!std::is_sorted(s.mission.checkpoints_s.begin(), s.mission.checkpoints_s.end()))
    throw InputError(file, "mission.checkpoints_s", "expected checkpoints in increasing order");
  if (s.vehicle.integration_step_s * s.mission.control_rate_hz > 1.0 + 1e-9)
    throw InputError(file, "mission.control_rate_hz",
                     "controller rate must not exceed the dynamics rate 1/vehicle.integration_step_s");
  if (s.vehicle.integration_step_s * s.sensor.rate_hz > 1.0 + 1e-9)
    throw InputError(file, "sensor.rate_hz",
                     "sensor rate must not exceed the dynamics rate 1/vehicle.integration_step_s");
  exploration::ValidatePlannerOptions(s.planner, file);
}

void CheckScenarioInWorld(const Scenario& s, const Aabb& bounds, const std::string& file) {
  if (s.planner.name == "waypoints") {
    const exploration::Waypoints& waypoints = s.planner.block<exploration::Waypoints>("waypoints");
    for (size_t i = 0; i < waypoints.size(); ++i) {
      const Vec3& w = waypoints[i];
      if (!bounds.Contains(w))
        throw InputError(file, "planner.waypoints[" + std::to_string(i) + "]",
                         "waypoint [" + FormatShortest(w.x()) + ", " + FormatShortest(w.y()) + ", " +
                             FormatShortest(w.z()) + "] lies outside the world's bounds [" +
                             FormatShortest(bounds.min.x()) + ", " + FormatShortest(bounds.min.y()) + ", " +
                             FormatShortest(bounds.min.z()) + "] - [" + FormatShortest(bounds.max.x()) + ", " +
                             FormatShortest(bounds.max.y()) + ", " + FormatShortest(bounds.max.z()) + "]");
    }
  }
  // OctoMap addresses voxels with 16-bit keys per axis centred on the origin: beyond
  // +-32768 voxels a point cannot be inserted and would be dropped without a word.
  const double reach = std::max(bounds.min.cwiseAbs().maxCoeff(), bounds.max.cwiseAbs().maxCoeff());
  const double octree_half_m = 32768.0 * s.map.resolution_m;
  if (reach >= octree_half_m)
    throw InputError(file, "map.resolution_m",
                     "the world's bounds reach " + FormatShortest(reach) + " m from the origin, beyond the " +
                         FormatShortest(octree_half_m) + " m the octree covers at " +
                         FormatShortest(s.map.resolution_m) +
                         " m (32768 voxels each way); raise map.resolution_m "
                         "or move the world nearer the origin");
  CheckResources(s, bounds, file);
}

LoadedScenario LoadScenarioFromNode(YAML::Node root, const std::string& origin, const std::filesystem::path& base_dir,
                                    const std::vector<std::string>& overrides) {
  if (!root.IsDefined() || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) throw InputError(origin, "", "expected a scenario: a mapping of blocks");
  CheckYamlTree(root, origin);
  LoadedScenario out;
  out.file = origin;
  out.overrides = overrides;
  for (const auto& o : overrides) ApplyOverride(root, o, origin.empty() ? "--set" : origin + " (--set)");
  // `sweep:` is not an option of one run; keep it raw for `cavebench sweep` and read the rest.
  YAML::Node options(YAML::NodeType::Map);
  for (const auto& kv : root) {
    if (!kv.first.IsScalar())
      throw InputError(origin, "", "expected block names as keys (got a list or mapping as a key)");
    const std::string key = kv.first.Scalar();
    if (key == "sweep")
      out.sweep = YAML::Clone(kv.second);
    else
      options[key] = kv.second;
  }
  YamlReader::ReadInto(options, origin, "", out.scenario);
  ValidateScenario(out.scenario, origin);
  out.world_path = ResolveWorldPath(out.scenario.world, base_dir, origin);
  CheckScenarioInWorld(out.scenario, world::ReadWorldBounds(out.world_path.string()), origin);
  return out;
}

LoadedScenario LoadScenario(const std::string& path, const std::vector<std::string>& overrides) {
  const YAML::Node root = LoadYamlFile(path);
  const std::filesystem::path dir = std::filesystem::absolute(path).parent_path();
  return LoadScenarioFromNode(root, path, dir, overrides);
}

YAML::Node ResolvedConfig(const Scenario& s, bool only_differences) {
  const YAML::Node resolved = YamlWriter::Write(s);
  if (!only_differences) return resolved;
  const YAML::Node d = DiffNodes(resolved, YamlWriter::Write(Scenario{}));
  return d.IsNull() ? YAML::Node(YAML::NodeType::Map) : d;
}

}  // namespace cb::sim
