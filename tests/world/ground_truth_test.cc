// Ground truth: voxel counts against analytic volumes, unreachable chambers excluded, determinism
// across thread counts, and bad input.
#include "world/ground_truth.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>

#include "core/error.h"
#include "test_meshes.h"
#include "world/mesh_io.h"

namespace cb::world {
namespace {

World MakeWorld(const TriangleMesh& mesh, const Vec3& start) {
  World w;
  w.name = "test";
  w.file = "test.yaml";
  w.mesh = mesh;
  w.bounds = mesh.Bounds();
  w.start.x = start.x();
  w.start.y = start.y();
  w.start.z = start.z();
  return w;
}

// Voxel centres (i + 0.5) r inside [a, b]: their number along one axis lies in
// [floor(L / r) - 1 + 1, ceil(L / r)] = [floor(L/r), ceil(L/r)] for L = b - a (an interval of length L
// holds at least floor(L/r) and at most ceil(L/r) points of a lattice of spacing r).
void ExpectBoxCount(int64_t count, const Vec3& size, double r) {
  int64_t lo = 1, hi = 1;
  for (int a = 0; a < 3; ++a) {
    lo *= static_cast<int64_t>(std::floor(size[a] / r));
    hi *= static_cast<int64_t>(std::ceil(size[a] / r));
  }
  EXPECT_GE(count, lo);
  EXPECT_LE(count, hi);
}

TEST(GroundTruth, BoxRoomCountIsExact) {
  const Vec3 lo(0.05, 0.1, 0.2), hi(4.05, 3.17, 2.73);
  const World w = MakeWorld(testing::BoxMesh(lo, hi), Vec3(2, 1.5, 1.2));
  const EmbreeScene scene(w.mesh);
  for (double r : {0.1, 0.25, 0.3, 0.5}) {
    const GroundTruth gt = ComputeGroundTruth(w, scene, r);
    ExpectBoxCount(gt.reachable_voxels, hi - lo, r);
    EXPECT_EQ(gt.free_voxels, gt.reachable_voxels);
    EXPECT_DOUBLE_EQ(gt.volume_m3, gt.reachable_voxels * r * r * r);
    // Grid aligned to multiples of the resolution.
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(std::remainder(gt.origin[a], r), 0.0, 1e-9);
  }
}

TEST(GroundTruth, SphereVolumeWithinVoxelisationError) {
  // Only voxels the surface passes through can be misclassified; they lie within half a voxel
  // diagonal (sqrt(3)/2 r) of the surface, a shell of volume at most sqrt(3) r A. With A the area,
  // that is the bound; the error also shrinks with r, which is checked too.
  const double R = 3.0;
  const TriangleMesh sphere = testing::IcoSphere(Vec3(0.13, -0.07, 0.21), R, 4);
  const double volume = SignedVolume(sphere);  // the polyhedron's exact volume
  double area = 0;
  for (const auto& t : sphere.triangles)
    area += 0.5 * (sphere.vertices[t[1]] - sphere.vertices[t[0]]).cross(sphere.vertices[t[2]] - sphere.vertices[t[0]]).norm();
  World w = MakeWorld(sphere, Vec3(0.1, 0.1, 0.1));
  const EmbreeScene scene(w.mesh);
  double last_err = 1e9;
  for (double r : {0.5, 0.25, 0.1}) {
    const GroundTruth gt = ComputeGroundTruth(w, scene, r);
    const double err = std::abs(gt.volume_m3 - volume);
    EXPECT_LE(err, std::sqrt(3.0) * r * area) << r;
    EXPECT_LE(err / volume, 0.02) << "r " << r << ": " << gt.volume_m3 << " vs " << volume;
    EXPECT_LE(err, last_err + 0.1);
    last_err = err;
  }
}

TEST(GroundTruth, ClosedChamberIsExcluded) {
  // Two disjoint rooms: the start is in A; B is free space but not reachable.
  const Vec3 a_lo(0, 0, 0), a_hi(3, 2, 2), b_lo(5, 0.3, 0.1), b_hi(7.2, 2.9, 1.8);
  TriangleMesh mesh = testing::BoxMesh(a_lo, a_hi);
  mesh.Append(testing::BoxMesh(b_lo, b_hi));
  const World w = MakeWorld(mesh, Vec3(1, 1, 1));
  const EmbreeScene scene(w.mesh);
  const double r = 0.2;
  const GroundTruth gt = ComputeGroundTruth(w, scene, r);
  ExpectBoxCount(gt.reachable_voxels, a_hi - a_lo, r);
  ExpectBoxCount(gt.free_voxels - gt.reachable_voxels, b_hi - b_lo, r);
  EXPECT_EQ(gt.At(Vec3(6, 1.5, 1)), GroundTruth::kFree);
  EXPECT_EQ(gt.At(Vec3(1, 1, 1)), GroundTruth::kReachable);
  EXPECT_EQ(gt.At(Vec3(4, 1, 1)), GroundTruth::kSolid);
}

TEST(GroundTruth, SameResultOnOneAndTwoThreads) {
  TriangleMesh mesh = testing::IcoSphere(Vec3(0, 0, 0), 2.0, 3);
  mesh.Append(testing::BoxMesh(Vec3(2.5, -0.5, -0.5), Vec3(4, 0.5, 0.5)));  // a second, closed room
  const World w = MakeWorld(mesh, Vec3(0, 0, 0));
  const EmbreeScene scene(w.mesh);
  GroundTruth one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = ComputeGroundTruth(w, scene, 0.15);
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = ComputeGroundTruth(w, scene, 0.15);
  }
  EXPECT_EQ(one.cells, two.cells);
  EXPECT_EQ(one.reachable_voxels, two.reachable_voxels);
}

TEST(GroundTruth, BadInput) {
  const World w = MakeWorld(testing::BoxMesh(Vec3(0, 0, 0), Vec3(2, 2, 2)), Vec3(1, 1, 1));
  const EmbreeScene scene(w.mesh);
  EXPECT_THROW(ComputeGroundTruth(w, scene, 0.0), InputError);
  EXPECT_THROW(ComputeGroundTruth(w, scene, -0.3), InputError);
  World rock = w;
  rock.bounds = Aabb{Vec3(-1, -1, -1), Vec3(3, 3, 3)};
  rock.start.x = -0.5;  // inside the bounds, outside the room
  try {
    ComputeGroundTruth(rock, scene, 0.25);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "test.yaml");
    EXPECT_EQ(e.key(), "start");
  }
}

}  // namespace
}  // namespace cb::world

namespace cb::world {
namespace {

TEST(GroundTruth, SmallCommittedWorldIsOneConnectedSpace) {
  const World w = LoadWorld(std::string(CAVEBENCH_SOURCE_DIR) + "/worlds/small_cave.yaml");
  const EmbreeScene scene(w.mesh);
  const GroundTruth coarse = ComputeGroundTruth(w, scene, 0.5);
  const GroundTruth fine = ComputeGroundTruth(w, scene, 0.25);
  EXPECT_EQ(fine.reachable_voxels, fine.free_voxels);
  EXPECT_EQ(fine.At(w.start.position()), GroundTruth::kReachable);
  // The free volume converges with resolution: two resolutions agree within a few percent.
  EXPECT_NEAR(coarse.volume_m3, fine.volume_m3, 0.05 * fine.volume_m3);
  // Closed mesh: |signed volume| of the cave mesh is the free volume the voxels estimate.
  EXPECT_NEAR(-SignedVolume(w.mesh), fine.volume_m3, 0.03 * fine.volume_m3);
}

}  // namespace
}  // namespace cb::world
