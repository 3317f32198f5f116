// The mine generator: determinism, and the drifts' size and the levels' connectivity measured on
// the mesh (rays cast with Embree, the ground truth's flood fill).
#include "world/mine_generator.h"

#include <gtest/gtest.h>

#include <cmath>

#include "world/embree_scene.h"
#include "world/ground_truth.h"

namespace cb::world {
namespace {

// A small mine: the preset's drifts and ramps in a smaller box, quick to mesh.
MineGeneratorOptions Small(uint64_t seed) {
  MineGeneratorOptions o = MinePreset(seed);
  o.size_m = Vec3(200, 110, 30);
  o.main_drifts = 3;
  o.cross_cut_spacing_m = 30.0;
  o.ramps_per_level_pair = 2;
  o.ramp_grade = 0.2;
  o.voxel_size_m = 0.5;
  return o;
}

double Hit(const EmbreeScene& scene, const Vec3& p, const Vec3& d) {
  const RayHit h = scene.Intersect(p.cast<float>(), d.cast<float>(), 0.0f, 100.0f);
  return h.hit ? h.distance_m : std::numeric_limits<double>::infinity();
}

TEST(MineGeneratorTest, DeterministicForASeed) {
  const GeneratedCave a = GenerateMine(Small(3)), b = GenerateMine(Small(3)), c = GenerateMine(Small(4));
  EXPECT_EQ(a.mesh.vertices, b.mesh.vertices);
  EXPECT_EQ(a.mesh.triangles, b.mesh.triangles);
  EXPECT_NE(a.mesh.vertices.size() * 7 + a.mesh.triangles.size(), c.mesh.vertices.size() * 7 + c.mesh.triangles.size());
}

TEST(MineGeneratorTest, DriftsRampsAndConnectivityOnTheMesh) {
  const MineGeneratorOptions o = Small(1);
  const GeneratedCave mine = GenerateMine(o);
  const EmbreeScene scene(mine.mesh);
  // The start's drift runs along x: its width (across, y) and height (z) from rays, within the
  // options' ranges up to a voxel of meshing.
  const Vec3 s = mine.start.position();
  const double width = Hit(scene, s, Vec3::UnitY()) + Hit(scene, s, -Vec3::UnitY());
  const double height = Hit(scene, s, Vec3::UnitZ()) + Hit(scene, s, -Vec3::UnitZ());
  EXPECT_GE(width, o.width_min_m - o.voxel_size_m);
  EXPECT_LE(width, o.width_max_m + o.voxel_size_m);
  EXPECT_GE(height, o.height_min_m - o.voxel_size_m);
  EXPECT_LE(height, o.height_max_m + o.voxel_size_m);
  // Floors: the lowest free voxel centres of the reachable space lie on both levels, and the
  // reachable space (a flood fill from the start) holds the free volume of both, joined by the
  // ramps: nearly all of the free volume the mesh encloses is reachable.
  World w;
  w.mesh = mine.mesh;
  w.start = mine.start;
  w.bounds = mine.bounds;
  const GroundTruth gt = ComputeGroundTruth(w, scene, 0.5);
  int64_t upper = 0;
  const int upper_k = static_cast<int>((o.first_floor_m + o.level_spacing_m + 1.0) / 0.5);
  for (int k = upper_k; k < gt.dims.z(); ++k)
    for (int j = 0; j < gt.dims.y(); ++j)
      for (int i = 0; i < gt.dims.x(); ++i) upper += gt.Get(i, j, k) == GroundTruth::kReachable;
  EXPECT_GT(upper, gt.reachable_voxels / 4);  // the upper level is reached from the lower
  EXPECT_GT(gt.reachable_voxels, 0.95 * gt.free_voxels);
  // The ramps as the generator records them (that they join the levels is checked above).
  EXPECT_EQ(mine.features.shafts, o.ramps_per_level_pair);
  EXPECT_NEAR(std::tan(mine.features.max_slope_deg * kPi / 180.0), o.ramp_grade, 0.1 * o.ramp_grade + 0.05);
}

}  // namespace
}  // namespace cb::world
