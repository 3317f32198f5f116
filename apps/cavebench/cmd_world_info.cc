// `cavebench world-info`: what to check in a world before flying it. Extent and triangle count,
// open (boundary) edges grouped into holes with where they are, whether the start lies in the
// ground truth's free space and its clearance to the nearest wall, the ground-truth free volume, the
// world's kind (a closed shell, an open shell the bounds close, solids inside the bounds),
// and a warning for each DAE whose <up_axis> tag disagrees with its geometry. --render writes a
// top and a side view; --run DIR checks a flight's trajectory against the bounds and the reachable
// free space.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "apps/cavebench/commands.h"
#include "core/error.h"
#include "render/renderer.h"
#include "render/run_data.h"
#include "world/embree_scene.h"
#include "world/ground_truth.h"
#include "world/world.h"
#include "world/world_info.h"

namespace cb::cli {

namespace {

struct WorldInfoArgs {
  std::string world;
  double resolution_m = 0.5;
  std::string render;
  int groups = 8;
  std::vector<std::string> runs;
};

void RunWorldInfo(const WorldInfoArgs& args) {
  namespace fs = std::filesystem;
  if (!(args.resolution_m > 0.0)) throw InputError("", "--resolution", "expected a number > 0");
  if (!args.render.empty() && fs::path(args.render).extension() != ".png")
    throw InputError("", "--render", "expected a file name ending in .png (got " + args.render + ")");
  const world::World w = world::LoadWorld(args.world);
  const Aabb mb = w.mesh.Bounds();
  // Up-axis tags of the DAE files the world uses.
  const YAML::Node root = LoadYamlFile(args.world);
  world::WorldFile wf;
  YamlReader::ReadInto(root, args.world, "", wf);
  const fs::path dir = fs::path(args.world).parent_path();
  std::printf("%s: world '%s', %zu mesh instance(s)\n", args.world.c_str(), w.name.c_str(), wf.meshes.size());
  std::printf("  triangles %zu, vertices %zu\n", w.mesh.num_triangles(), w.mesh.vertices.size());
  std::printf("  mesh extent  x [%.2f, %.2f] %.2f m, y [%.2f, %.2f] %.2f m, z [%.2f, %.2f] %.2f m\n", mb.min.x(),
              mb.max.x(), mb.Size().x(), mb.min.y(), mb.max.y(), mb.Size().y(), mb.min.z(), mb.max.z(), mb.Size().z());
  std::printf("  bounds       [%.2f %.2f %.2f] - [%.2f %.2f %.2f]\n", w.bounds.min.x(), w.bounds.min.y(),
              w.bounds.min.z(), w.bounds.max.x(), w.bounds.max.y(), w.bounds.max.z());

  int warnings = 0;
  for (size_t i = 0; i < wf.meshes.size(); ++i) {
    const fs::path p =
        fs::path(wf.meshes[i].file).is_absolute() ? fs::path(wf.meshes[i].file) : dir / wf.meshes[i].file;
    const world::UpAxisCheck c = world::CheckDaeUpAxis(p.string());
    if (!c.is_dae || !c.disagrees) continue;
    ++warnings;
    static const char* kAxis = "xyz";
    std::printf(
        "  warning: meshes[%zu] %s: its <up_axis> is %s but its shortest extent is along %c "
        "(extent %.2f x %.2f x %.2f); the world file says up_axis %s\n",
        i, wf.meshes[i].file.c_str(), c.tag.empty() ? "absent (Y_UP by default)" : c.tag.c_str(),
        kAxis[c.shortest_axis], c.extent.x(), c.extent.y(), c.extent.z(), wf.meshes[i].load.up_axis.c_str());
  }

  const world::EdgeReport e = world::AnalyseEdges(w.mesh);
  std::printf(
      "  edges %lld, open (boundary) edges %lld in %zu hole(s), non-manifold edges %lld, "
      "degenerate triangles %lld\n",
      static_cast<long long>(e.edges), static_cast<long long>(e.open_edges), e.groups.size(),
      static_cast<long long>(e.nonmanifold_edges), static_cast<long long>(e.degenerate_triangles));
  for (size_t g = 0; g < e.groups.size() && g < static_cast<size_t>(args.groups); ++g) {
    const auto& h = e.groups[g];
    std::printf(
        "    hole %zu: %lld edges, %.2f m long, box [%.2f %.2f %.2f] - [%.2f %.2f %.2f], at (%.2f, %.2f, %.2f)\n", g,
        static_cast<long long>(h.edges), h.length_m, h.box.min.x(), h.box.min.y(), h.box.min.z(), h.box.max.x(),
        h.box.max.y(), h.box.max.z(), h.sample.x(), h.sample.y(), h.sample.z());
  }
  if (e.groups.size() > static_cast<size_t>(args.groups))
    std::printf("    ... %zu more (--holes N shows more)\n", e.groups.size() - args.groups);

  const world::EmbreeScene scene(w.mesh);
  const Vec3 s = w.start.position();
  const double clearance = scene.ClosestDistance(s, 1e6);
  std::printf("  start (%.2f, %.2f, %.2f): clearance %.2f m to the nearest wall\n", s.x(), s.y(), s.z(), clearance);
  try {
    const world::GroundTruth gt = world::ComputeGroundTruth(w, scene, args.resolution_m);
    const double box = gt.dims.cast<double>().prod() * std::pow(args.resolution_m, 3);
    std::printf("  start inside free space: yes\n");
    std::printf(
        "  ground truth at %.2f m: reachable free volume %.1f m^3 (%lld voxels), free %.1f m^3, "
        "%.1f %% of the grid's %.1f m^3\n",
        args.resolution_m, gt.volume_m3, static_cast<long long>(gt.reachable_voxels),
        gt.free_voxels * std::pow(args.resolution_m, 3), 100.0 * gt.volume_m3 / box, box);
    switch (gt.kind()) {
      case world::GroundTruth::Kind::kClosedShell:
        std::printf("  kind: closed shell: the mesh alone closes the reachable free space\n");
        break;
      case world::GroundTruth::Kind::kOpenShell:
        std::printf("  kind: open shell: the mesh encloses the start and the bounds close its openings\n");
        break;
      case world::GroundTruth::Kind::kSolidsInBounds:
        std::printf(
            "  kind: solids inside bounds: the free space lies outside the mesh's solids, and the bounds close it\n");
        break;
    }
    // Reachable voxels on the grid's faces: free space that runs into the bounds (an opening).
    if (gt.reachable_at_bounds > 0) {
      ++warnings;
      std::printf(
          "  warning: %lld reachable voxels touch the bounds: the free space is open there and only the "
          "bounds close it\n",
          static_cast<long long>(gt.reachable_at_bounds));
    }
    // Flights: every trajectory point inside the bounds and in the reachable free space.
    for (const auto& run_dir : args.runs) {
      const render::RunData run = render::LoadRunData(run_dir);
      int64_t out_bounds = 0, out_free = 0;
      double worst = 0.0;
      Vec3 worst_p = Vec3::Zero();
      for (const Vec3& p : run.trajectory) {
        out_bounds += !w.bounds.Contains(p);
        if (gt.At(p) != world::GroundTruth::kReachable) {
          ++out_free;
          const double c = scene.ClosestDistance(p, 1e6);
          if (c > worst) worst = c, worst_p = p;
        }
      }
      std::printf(
          "  run %s (%s): %zu trajectory points, %lld outside the bounds, %lld outside the reachable free "
          "space",
          run_dir.c_str(), run.planner.c_str(), run.trajectory.size(), static_cast<long long>(out_bounds),
          static_cast<long long>(out_free));
      if (out_free > 0)
        std::printf(" (farthest from a wall: %.2f m at (%.2f, %.2f, %.2f))", worst, worst_p.x(), worst_p.y(),
                    worst_p.z());
      std::printf("\n");
      if (out_bounds > 0 || out_free > 0) ++warnings;
    }
  } catch (const InputError& err) {
    ++warnings;
    std::printf("  start inside free space: NO (%s)\n", err.message().c_str());
  }
  std::printf("  %d warning(s)\n", warnings);

  if (!args.render.empty()) {
    render::RenderOptions options;
    options.view = "both";
    options.azimuth_deg = -90.0;  // looking along +y: x to the right, z up
    options.elevation_deg = 1.0;
    render::Renderer renderer;
    renderer.SetWorld(w);
    render::Scene sc;
    sc.has_start = true;
    sc.start = s;
    render::WritePng(renderer.RenderViews(sc, options), args.render);
    std::printf("  wrote %s (top view cut above the start, side view)\n", args.render.c_str());
  }
}

}  // namespace

void RegisterWorldInfoCommand(CLI::App& app) {
  auto args = std::make_shared<WorldInfoArgs>();
  auto* cmd =
      app.add_subcommand("world-info", "Check a world file before flying it: extent, holes, start, free volume");
  cmd->add_option("world", args->world, "the world file (YAML)")->required();
  cmd->add_option("--resolution", args->resolution_m, "ground-truth voxel size (m)")->capture_default_str();
  cmd->add_option("--holes", args->groups, "how many holes (groups of open edges) to list")->capture_default_str();
  cmd->add_option("--render", args->render, "write a top and a side view to this PNG");
  cmd->add_option("--run", args->runs,
                  "a run directory whose trajectory is checked against the bounds and the "
                  "reachable free space (repeatable)");
  cmd->callback([args] { RunWorldInfo(*args); });
}

}  // namespace cb::cli
