// `cavebench worldgen`: regenerates the committed procedural worlds (worlds/*.ply + *.yaml).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "apps/cavebench/commands.h"
#include "core/error.h"
#include "world/cave_generator.h"
#include "world/mine_generator.h"
#include "world/mesh_io.h"
#include "world/world.h"

namespace cb::cli {

namespace {

struct WorldgenArgs {
  std::string preset = "all";
  uint64_t seed = 1;
  std::string out = "worlds";
};

void GenerateOne(const std::string& preset, const WorldgenArgs& args) {
  namespace fs = std::filesystem;
  const auto t0 = std::chrono::steady_clock::now();
  // "mine" is the drift-network generator's preset (worlds/large_mine.yaml), the others caves.
  const bool mine = preset == "mine";
  const world::GeneratedCave cave = mine ? world::GenerateMine(world::MinePreset(args.seed))
                                         : world::GenerateCave(world::CavePreset(preset, args.seed));
  const double gen_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // World names: worlds/<preset>_cave, but the mine is large_mine and paper-large is
  // paper_cave_large (beside paper_cave, which it does not replace).
  const std::string name = mine ? "large_mine" : preset == "paper-large" ? "paper_cave_large" : preset + "_cave";
  fs::create_directories(args.out);
  const fs::path ply = fs::path(args.out) / (name + ".ply");
  const fs::path yaml = fs::path(args.out) / (name + ".yaml");
  world::SaveMeshPly(cave.mesh, ply.string());
  world::WorldFile wf;
  wf.name = name;
  world::MeshInstance inst;
  inst.file = name + ".ply";
  wf.meshes.push_back(inst);
  wf.start = cave.start;
  wf.bounds = cave.bounds;
  world::SaveWorldFile(wf, yaml.string());

  const auto& f = cave.features;
  std::printf(
      "%s: seed %llu, %zu triangles, %zu vertices, %.1f MB, bounds [%.0f %.0f %.0f], %.2f s\n"
      "  nodes %d, edges %d, junctions %zu, dead ends %zu, loops %d, narrow openings %zu, voids %zu, shafts %d,\n"
      "  max slope %.1f deg, tunnel length %.0f m, SDF free volume %.0f m^3,\n"
      "  start (%.2f, %.2f, %.2f) yaw %.2f, clearance %.2f m\n",
      name.c_str(), static_cast<unsigned long long>(args.seed), cave.mesh.num_triangles(), cave.mesh.vertices.size(),
      fs::file_size(ply) / 1e6, cave.bounds.max.x(), cave.bounds.max.y(), cave.bounds.max.z(), gen_s, f.nodes, f.edges,
      f.junctions.size(), f.dead_ends.size(), f.loops, f.narrow_openings.size(), f.voids.size(), f.shafts,
      f.max_slope_deg, f.tunnel_length_m, f.sdf_free_volume_m3, cave.start.x, cave.start.y, cave.start.z,
      cave.start.yaw, f.start_clearance_m);
  for (size_t i = 0; i < f.narrow_openings.size(); ++i)
    std::printf("  narrow opening %zu at (%.1f, %.1f, %.1f), width %.2f m\n", i, f.narrow_openings[i].x(),
                f.narrow_openings[i].y(), f.narrow_openings[i].z(), f.narrow_widths_m[i]);
}

}  // namespace

void RegisterWorldgenCommand(CLI::App& app) {
  auto args = std::make_shared<WorldgenArgs>();
  auto* cmd = app.add_subcommand("worldgen", "Regenerate the procedural cave worlds (mesh + world file)");
  cmd->add_option("--preset", args->preset,
                  "small, paper, multilevel, paper-large (paper_cave_large), mine (large_mine) or all")
      ->check(CLI::IsMember({"small", "paper", "multilevel", "paper-large", "mine", "all"}))
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "generator seed")->capture_default_str();
  cmd->add_option("--out", args->out, "output directory")->capture_default_str();
  cmd->callback([args] {
    if (args->preset == "all") {
      for (const auto& p : world::CavePresetNames()) GenerateOne(p, *args);
      GenerateOne("mine", *args);
    } else {
      GenerateOne(args->preset, *args);
    }
  });
}

}  // namespace cb::cli
