// `cavebench import-sdf`: a Gazebo classic SDF world into a cavebench world file (lib/world/
// sdf_import.h). Prints what it imported and what it skipped; writes nothing on an error.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "apps/cavebench/commands.h"
#include "core/error.h"
#include "world/sdf_import.h"

namespace cb::cli {

namespace {

struct ImportSdfArgs {
  std::string sdf;
  std::vector<std::string> model_paths;
  std::string out;
  bool skip_missing = false;
  bool ground_planes = false;
  std::vector<double> start;
};

void RunImportSdf(const ImportSdfArgs& args) {
  namespace fs = std::filesystem;
  if (!fs::is_regular_file(args.sdf)) throw InputError(args.sdf, "", "no such SDF file");
  for (const auto& p : args.model_paths)
    if (!fs::is_directory(p)) throw InputError("", "--model-path", "no such directory: " + p);
  if (fs::path(args.out).extension() != ".yaml")
    throw InputError("", "--out", "expected a world file name ending in .yaml (got " + args.out + ")");
  if (!args.start.empty() && args.start.size() != 3 && args.start.size() != 4)
    throw InputError("", "--start", "expected X Y Z [YAW]");

  world::SdfImportOptions options;
  options.model_paths = args.model_paths;
  options.skip_missing = args.skip_missing;
  options.ground_planes = args.ground_planes;
  const world::SdfWorld w = world::ParseSdfWorld(args.sdf, options);

  Pose start;
  if (!args.start.empty()) {
    start.x = args.start[0];
    start.y = args.start[1];
    start.z = args.start[2];
    if (args.start.size() == 4) start.yaw = args.start[3];
  }
  const std::string header =
      "Imported from the Gazebo world '" + fs::path(args.sdf).filename().string() + "' by cavebench import-sdf.\n" +
      (args.start.empty() ? "The start is the bounds' centre: set it (cavebench world-info checks it).\n" : "");
  const world::SdfWriteReport report =
      world::WriteImportedWorld(w, args.out, args.start.empty() ? nullptr : &start, header);

  std::printf("%s: world '%s', %zu mesh instances, %zu files under %s/\n", args.out.c_str(), w.name.c_str(),
              report.world.meshes.size(), report.files.size(),
              (fs::path(args.out).parent_path() / fs::path(args.out).stem()).string().c_str());
  const Aabb& b = report.world.bounds;
  std::printf("  bounds [%.2f %.2f %.2f] - [%.2f %.2f %.2f], start (%.2f, %.2f, %.2f)\n", b.min.x(), b.min.y(),
              b.min.z(), b.max.x(), b.max.y(), b.max.z(), report.world.start.x, report.world.start.y,
              report.world.start.z);
  std::printf("  skipped %zu:\n", w.skipped.size());
  for (const auto& s : w.skipped) std::printf("    %s\n", s.c_str());
}

}  // namespace

void RegisterImportSdfCommand(CLI::App& app) {
  auto args = std::make_shared<ImportSdfArgs>();
  auto* cmd = app.add_subcommand("import-sdf", "Convert a Gazebo classic SDF world into a cavebench world file");
  cmd->add_option("world", args->sdf, "the SDF world file")->required();
  cmd->add_option("--model-path", args->model_paths, "a directory holding NAME/model.sdf (repeatable)")
      ->allow_extra_args(false);
  cmd->add_option("--out", args->out, "the world file to write (worlds/NAME.yaml; meshes go to worlds/NAME/)")
      ->required();
  cmd->add_flag("--skip-missing", args->skip_missing, "skip models that cannot be found instead of failing");
  cmd->add_flag("--ground-plane", args->ground_planes,
                "mesh ground planes (a square under the whole world) instead of skipping them: for tiles "
                "without a floor of their own");
  cmd->add_option("--start", args->start, "vehicle start X Y Z [YAW] (m, rad); default the bounds' centre")
      ->expected(3, 4);
  cmd->callback([args] { RunImportSdf(*args); });
}

}  // namespace cb::cli
