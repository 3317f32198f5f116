// `cavebench render`: snapshots of finished runs (lib/render). One run, or two side by side at the
// same time (REF against a baseline, as the paper's figures show); the top view, the perspective
// view, or both. Reads the run directory only: summary.json (world_file), trajectory.csv up to
// --time, map.bt when the run saved one (the final map: voxels show the end of the run).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "apps/cavebench/commands.h"
#include "core/error.h"
#include "core/options.h"
#include "render/renderer.h"
#include "render/run_data.h"
#include "world/world.h"

namespace cb::cli {

namespace {

struct RenderArgs {
  std::string run_dir;
  std::string other_dir;
  double time_s = std::numeric_limits<double>::infinity();
  std::string view = "top";
  std::string size;
  std::string out;
  bool no_map = false;
  std::vector<std::string> sets;
};

void ParseSize(const std::string& s, YAML::Node* node) {
  int w = 0, h = 0;
  char x = 0, rest = 0;
  if (std::sscanf(s.c_str(), "%d%c%d%c", &w, &x, &h, &rest) != 3 || (x != 'x' && x != 'X'))
    throw InputError("", "--size", "expected WIDTHxHEIGHT, e.g. 800x600 (got " + s + ")");
  (*node)["width_px"] = w;
  (*node)["height_px"] = h;
}

void RunRender(const RenderArgs& args) {
  namespace fs = std::filesystem;
  // Options: defaults, then --set render keys, then the dedicated flags; validated once here.
  YAML::Node node(YAML::NodeType::Map);
  node["view"] = args.view;
  for (const auto& s : args.sets) ApplyOverride(node, s, "--set");
  if (!args.size.empty()) ParseSize(args.size, &node);
  render::RenderOptions options;
  YamlReader::ReadInto(node, "command line", "render", options);

  std::vector<render::RunData> runs;
  runs.push_back(render::LoadRunData(args.run_dir, args.time_s));
  if (!args.other_dir.empty()) runs.push_back(render::LoadRunData(args.other_dir, args.time_s));

  // Shared across the panels: the cut height and the end of the time colour ramp.
  double colour_end = 0.0, top = -std::numeric_limits<double>::infinity();
  for (const auto& r : runs) {
    if (!r.times_s.empty()) colour_end = std::max(colour_end, r.times_s.back());
    for (const Vec3& p : r.trajectory) top = std::max(top, p.z());
  }

  const auto t0 = std::chrono::steady_clock::now();
  render::Renderer renderer;
  std::string loaded_world;
  world::World world;
  std::vector<render::Image> panels;
  double draw_s = 0.0;
  for (const auto& r : runs) {
    if (r.world_file.string() != loaded_world) {
      world = world::LoadWorld(r.world_file.string());
      renderer.SetWorld(world);
      loaded_world = r.world_file.string();
    }
    render::Scene scene;
    scene.trajectory = r.trajectory;
    scene.times_s = r.times_s;
    scene.has_start = true;
    scene.start = world.start.position();
    scene.colour_end_s = colour_end;
    if (std::isfinite(top)) scene.cut_z_m = top + options.ceiling_margin_m;
    if (r.map && !args.no_map) {
      scene.occupied = render::OccupiedVoxels(*r.map);
      if (std::isfinite(args.time_s) && args.time_s < r.end_s)
        std::cerr << "cavebench render: note: " << r.map_file.string() << " is the map at the end of the run ("
                  << r.end_s << " s), not at --time; pass --no-map to hide it\n";
    }
    if (r.trajectory.empty())
      std::cerr << "cavebench render: note: " << r.dir.string() << ": no trajectory rows up to " << args.time_s
                << " s\n";
    const auto d0 = std::chrono::steady_clock::now();
    panels.push_back(renderer.RenderViews(scene, options));
    draw_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - d0).count();
  }
  // Runs side by side; with "both" (a run's two views already side by side), one row per run.
  const render::Image image = render::Tile(panels, options.view == "both" ? 1 : static_cast<int>(panels.size()));

  std::string out = args.out;
  if (out.empty()) {
    out = (fs::path(args.run_dir) / ("render_" + options.view + ".png")).string();
  }
  render::WritePng(image, out);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%s: %dx%d, %zu run(s), %s view, %.2f s (drawing %.3f s, the rest loading)\n", out.c_str(), image.width,
              image.height, runs.size(), options.view.c_str(), s, draw_s);
}

}  // namespace

void RegisterRenderCommand(CLI::App& app) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* cmd =
      app.add_subcommand("render", "render a run directory (and optionally a second one beside it) to PNG, off-screen");
  cmd->add_option("run_dir", args->run_dir, "run directory (summary.json, trajectory.csv, map.bt)")->required();
  cmd->add_option("--other", args->other_dir,
                  "a second run directory, drawn beside the first (below it with --view both)");
  cmd->add_option("--time", args->time_s, "draw the trajectory up to this time (s; default: all)");
  cmd->add_option("--view", args->view, "top, perspective or both")
      ->check(CLI::IsMember({"top", "perspective", "both"}));
  cmd->add_option("--size", args->size, "size of one view, WIDTHxHEIGHT (default 800x600)");
  cmd->add_option("--out", args->out, "PNG file (default: RUN_DIR/render_<view>.png)");
  cmd->add_flag("--no-map", args->no_map, "do not draw map.bt's occupied voxels");
  cmd->add_option("--set", args->sets, "a render option, KEY=VALUE (repeatable; see the list below)")
      ->type_name("KEY=VALUE");
  cmd->footer("render options (--set KEY=VALUE):\n" + FormatOptionDocs(OptionLister::List(render::RenderOptions{})));
  cmd->callback([args] { RunRender(*args); });
}

}  // namespace cb::cli
