// `cavebench bench-lidar`: the LiDAR benchmark as a subcommand. Times whole scans of
// each model (rtcIntersect16 packets in parallel on 1 and 2 threads) against a plain
// one-ray-at-a-time rtcIntersect1 loop over the same rays, on a world file (the paper-scale cave by
// default) or on a synthetic ~200k-triangle tunnel, and prints the table and the ratios.
#include <iostream>
#include <thread>

#include "apps/cavebench/commands.h"
#include "core/options.h"
#include "sensor/scan_benchmark.h"
#include "sensor/sensor.h"
#include "world/world.h"

namespace cb::cli {

void RegisterBenchLidarCommand(CLI::App& app) {
  struct Args {
    std::string world = "worlds/paper_cave.yaml";
    bool synthetic = false;
    int scans = 50;
    std::vector<std::string> models = {"vlp16", "os1-64:1024", "os1-64:2048"};
    double max_range_m = 30.0;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("bench-lidar", "Time LiDAR scans: packets vs one ray at a time, 1 vs 2 threads");
  cmd->add_option("--world", args->world, "world file to scan")->capture_default_str();
  cmd->add_flag("--synthetic", args->synthetic, "scan a synthetic rough tunnel (~200k triangles) instead");
  cmd->add_option("--scans", args->scans, "timed scans per row (the median is reported)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--models", args->models, "sensor models: vlp16, os1-64:<azimuth steps>, depth-camera, ...")
      ->capture_default_str();
  cmd->add_option("--max-range", args->max_range_m, "sensor.max_range_m (m)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->callback([args] {
    std::vector<sensor::SensorOptions> sensors;
    for (const std::string& m : args->models) {
      sensor::SensorOptions o;
      const auto colon = m.find(':');
      o.model = m.substr(0, colon);
      o.max_range_m = args->max_range_m;
      if (colon != std::string::npos) {
        try {
          o.azimuth_steps = std::stoi(m.substr(colon + 1));
        } catch (const std::exception&) {
          throw InputError("", "--models", "expected MODEL or MODEL:AZIMUTH_STEPS (got '" + m + "')");
        }
      }
      o.Validate("", "--models " + m + ": sensor");
      sensors.push_back(o);
    }
    std::unique_ptr<world::EmbreeScene> scene;
    Iso3 start = Iso3::Identity();
    std::string name;
    if (args->synthetic) {
      scene = std::make_unique<world::EmbreeScene>(sensor::SyntheticTunnelMesh());
      start.translation() = sensor::SyntheticTunnelCentre(60.0);
      name = "synthetic rough tunnel";
    } else {
      const world::World w = world::LoadWorld(args->world);
      scene = std::make_unique<world::EmbreeScene>(w.mesh);
      start = w.start.ToIsometry();
      name = w.name + " (" + args->world + ")";
    }
    std::cout << "world: " << name << ", " << scene->mesh().num_triangles() << " triangles\n"
              << "hardware threads: " << std::thread::hardware_concurrency()
              << "; the figures are wall-clock medians over " << args->scans
              << " scans (a shared machine inflates them)\n\n";
    const auto rows = sensor::RunScanBenchmark(*scene, start, sensors, args->scans);
    std::cout << sensor::FormatScanBenchmark(rows);
  });
}

}  // namespace cb::cli
