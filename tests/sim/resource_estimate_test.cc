// The memory estimate against cell and ray counts computed by hand, and the refusal it leads to.
#include "sim/resource_estimate.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "planning/dstar_plus.h"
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
  ASSERT_EQ(e.items.size(), 4u);
  // Ground truth: 20 x 8 x ceil(4.4) = 5 cells on the axes.
  EXPECT_DOUBLE_EQ(e.items[0].bytes, 20.0 * 8 * 5 * kGroundTruthBytesPerCell);
  // D*+: the box grown by 6.5 m on every side, [-6.5, 16.5] x [-6.5, 10.5] x [-6.5, 8.7]:
  // 46 x 34 x (ceil(17.4) - floor(-13)) = 18 + 13 = 31 cells.
  EXPECT_DOUBLE_EQ(e.items[1].bytes, 46.0 * 34 * 31 * kDStarBytesPerCell);
  // The charge per cell covers what D*+ stores per cell.
  EXPECT_GE(kDStarBytesPerCell, static_cast<double>(planning::DStarPlus::BytesPerCell()));
  EXPECT_DOUBLE_EQ(e.items[2].bytes, 16.0 * 1800 * kBytesPerRay);
  // The octree: the box grown by the 10 m insertion range, [-10, 20] x [-10, 14] x [-10, 12.2]:
  // 60 x 48 x (ceil(24.4) - floor(-20)) = 25 + 20 = 45 leaves, every one counted.
  EXPECT_EQ(e.items[3].what, "octree map");
  EXPECT_DOUBLE_EQ(e.items[3].bytes, 60.0 * 48 * 45 * kOctreeBytesPerLeaf);
  EXPECT_DOUBLE_EQ(e.total_bytes, e.items[0].bytes + e.items[1].bytes + e.items[2].bytes + e.items[3].bytes);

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

TEST(ResourceEstimate, TheOctreeOfAFineMapOnThePaperCaveIsRefusedByName) {
  // The paper cave's bounds at 2 cm: the octree's bound, (150 + 20) x (100 + 20) x (30 + 20) m at
  // 0.02 m, 1.3e11 leaves, is the largest item; a machine of 1 TB could not hold it. (A mission
  // long enough that the bounds, not the path, bound the octree.)
  Scenario s;
  s.map.resolution_m = 0.02;
  s.mission.duration_s = 1e6;
  Aabb b;
  b.min = Vec3(0, 0, 0);
  b.max = Vec3(150, 100, 30);
  const ResourceEstimate e = EstimateResources(s, b);
  const auto big =
      std::max_element(e.items.begin(), e.items.end(), [](const auto& x, const auto& y) { return x.bytes < y.bytes; });
  EXPECT_EQ(big->what, "octree map");
  EXPECT_NEAR(big->bytes, 8500.0 * 6000 * 2500 * kOctreeBytesPerLeaf, 1e-6 * big->bytes);
  try {
    CheckResources(s, b, "paper.yaml", 1e12);
    ADD_FAILURE() << "accepted";
  } catch (const InputError& err) {
    EXPECT_EQ(err.key(), "map.resolution_m");
    EXPECT_NE(err.message().find("octree map"), std::string::npos) << err.what();
    EXPECT_NE(err.message().find("TB"), std::string::npos) << err.what();
  }
}

TEST(ResourceEstimate, TheOctreeOfALargeWorldIsBoundedByTheVehiclesPath) {
  // 500 x 250 x 30 m at 0.3 m: the bounds grown by 10 m allow 2.6e8 leaves. A 1200 s mission at
  // 1.5 m/s flies at most 1.5 x 1.5 x 1200 = 2700 m; the voxels within 10 m of it lie within
  // 10 + 0.3 sqrt(3) m of it: pi R^2 2700 + 4/3 pi R^3 over 0.027 m^3.
  Scenario s;
  s.map.resolution_m = 0.3;
  s.map.insert_range_m = 10.0;
  s.vehicle.max_speed_mps = 1.5;
  s.mission.duration_s = 1200.0;
  Aabb b;
  b.min = Vec3(0, 0, 0);
  b.max = Vec3(500, 250, 30);
  const double R = 10.0 + 0.3 * std::sqrt(3.0);
  const double swept = (M_PI * R * R * 2700.0 + 4.0 / 3.0 * M_PI * R * R * R) / 0.027;
  const ResourceEstimate e = EstimateResources(s, b);
  ASSERT_EQ(e.items[3].what, "octree map");
  EXPECT_NEAR(e.items[3].bytes, swept * kOctreeBytesPerLeaf, 1e-9 * e.items[3].bytes);
  // Below what the bounds would charge: [-10, 510] x [-10, 260] x [-10, 40] at 0.3 m is
  // 1734 x 901 x 168 = 2.6e8 leaves.
  EXPECT_LT(e.items[3].bytes, 2.6e8 * kOctreeBytesPerLeaf);
  EXPECT_NE(e.items[3].detail.find("mission.duration_s"), std::string::npos) << e.items[3].detail;
  // A small world: the bounds are the smaller bound and are charged (60 x 48 x 45 leaves of 0.5 m,
  // as in CountsCellsAndRaysAsComputedByHand).
  s.map.resolution_m = 0.5;
  b.max = Vec3(10, 4, 2.2);
  EXPECT_DOUBLE_EQ(EstimateResources(s, b).items[3].bytes, 60.0 * 48 * 45 * kOctreeBytesPerLeaf);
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
