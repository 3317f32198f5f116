// The memory estimate against cell and ray counts computed by hand, and the refusal it leads to.
#include "sim/resource_estimate.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "sim/results.h"

namespace cb::sim {
namespace {

TEST(ResourceEstimate, CountsCellsAndRaysAsComputedByHand) {
  Scenario s;
  s.map.resolution_m = 0.5;
  s.path_planner.window_margin_m = 6.0;
  s.sensor.model = "vlp16";  // 16 x 1800 rays
  Aabb b;
  b.min = Vec3(0, 0, 0);
  b.max = Vec3(10, 4, 2.2);
  const ResourceEstimate e = EstimateResources(s, b);
  ASSERT_EQ(e.items.size(), 3u);
  // Ground truth: 20 x 8 x ceil(4.4) = 5 cells on the axes.
  EXPECT_DOUBLE_EQ(e.items[0].bytes, 20.0 * 8 * 5 * kGroundTruthBytesPerCell);
  // D*+: the box grown by 6.5 m on every side, [-6.5, 16.5] x [-6.5, 10.5] x [-6.5, 8.7]:
  // 46 x 34 x (ceil(17.4) - floor(-13)) = 18 + 13 = 31 cells.
  EXPECT_DOUBLE_EQ(e.items[1].bytes, 46.0 * 34 * 31 * kDStarBytesPerCell);
  EXPECT_DOUBLE_EQ(e.items[2].bytes, 16.0 * 1800 * kBytesPerRay);
  EXPECT_DOUBLE_EQ(e.total_bytes, e.items[0].bytes + e.items[1].bytes + e.items[2].bytes);

  s.sensor.model = "depth-camera";
  s.sensor.width_px = 1000;
  s.sensor.height_px = 10;
  EXPECT_DOUBLE_EQ(EstimateResources(s, b).items[2].bytes, 1e4 * kBytesPerRay);
  EXPECT_EQ(EstimateResources(s, b).items[2].key, "sensor.width_px");
}

TEST(ResourceEstimate, RefusesWhatDoesNotFitNamingTheKeyAndTheSize) {
  Scenario s;
  s.map.resolution_m = 0.02;
  Aabb b;
  b.min = Vec3(0, 0, 0);
  b.max = Vec3(40, 30, 12);
  try {
    CheckResources(s, b, "s.yaml", 1e9);
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "s.yaml");
    EXPECT_EQ(e.key(), "map.resolution_m");
    EXPECT_NE(e.message().find("GB"), std::string::npos) << e.what();
    EXPECT_NE(e.message().find("raise map.resolution_m"), std::string::npos) << e.what();
  }
  s.map.resolution_m = 0.5;
  CheckResources(s, b, "s.yaml", 1e9);  // the smoke world at 0.5 m fits in 1 GB
  s.sensor.channels = 100000;
  try {
    CheckResources(s, b, "s.yaml", 1e9);
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "sensor.channels");
    EXPECT_NE(e.message().find("lower sensor.channels"), std::string::npos) << e.what();
  }
  // No product overflows: an absurd sensor is an estimate, not a wrapped integer.
  s.sensor.channels = 2000000000;
  s.sensor.azimuth_steps = 2000000000;
  EXPECT_GT(EstimateResources(s, b).items[2].bytes, 1e20);
}

TEST(SummaryWorldFile, RelativeToTheRunDirectoryWhenTheyShareAFolder) {
  // Oracle: the relative path joined to the run directory names the same file.
  EXPECT_EQ(SummaryWorldFile("/data/cave/worlds/w.yaml", "/data/cave/results/runs/a"), "../../../worlds/w.yaml");
  EXPECT_EQ(SummaryWorldFile("/data/w.yaml", "/data/runs/a"), "../../w.yaml");
  // Nothing shared below the root: absolute.
  EXPECT_EQ(SummaryWorldFile("/data/w.yaml", "/tmp/runs/a"), "/data/w.yaml");
}

}  // namespace
}  // namespace cb::sim
