// The plugin planner: an exploration planner built outside cavebench as a shared library against
// the public API (include/cavebench/planner_api.h), flown through the same seam as the bundled
// planners. A scenario selects it with `planner.name: plugin` and names the library and its options
// in `planner.plugin: {path: ..., options: {...}}`; this module loads the library (dlopen), checks
// its API version, constructs its planner and adapts it to ExplorationPlanner: the map is seen
// through the API's MapView, a scan's ChangeSet becomes a list of VoxelChange, the answer becomes a
// Decision. It does not isolate the plugin: a plugin runs in cavebench's process, so a crash in it
// ends the run (a sweep's cells are separate processes: the cell fails, the sweep goes on).
//
// Faults are InputErrors naming the plugin: a library that cannot be loaded, has no entry point or
// another API version, or rejects its options, at scenario load; a planner that throws or answers a
// goal that is not a finite point inside the exploration bounds, when it does (the run ends without
// a summary, exit code 2).
#pragma once

#include <memory>
#include <string>

#include "core/options.h"
#include "exploration/planner.h"

namespace cb::exploration {

/// The `planner.plugin:` block.
struct PluginOptions {
  /// The plugin's shared library. A relative path is taken from the scenario file's directory.
  std::string path;
  /// The plugin's own options, passed on unread: the plugin checks them (PlannerSetup::options).
  RawYaml options;

  template <class V>
  void Visit(V& v) {
    v("path", path, "the plugin's shared library (relative: to the scenario file's directory)");
    v("options", options, "the plugin's own options, passed to it as they are (it checks them)");
  }
};

/// The library path of `options` as the mission loads it: absolute as written, else from the
/// directory of `scenario_file` (the working directory when that is empty).
std::string ResolvePluginPath(const std::string& path, const std::string& scenario_file);

/// Loads the plugin (its path resolved against context.scenario_file) and constructs its planner.
/// Throws InputError naming the scenario file, the key and the plugin for every fault at load (see
/// the header comment).
std::unique_ptr<ExplorationPlanner> MakePluginPlanner(const PluginOptions& options, const PlannerContext& context);

}  // namespace cb::exploration
