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

// The bricked grid against the dense array it packs: every voxel reads back, on dims that are
// not multiples of the brick edge, and only the bricks holding more than one value are stored.
TEST(BrickedGrid, ReadsBackEveryVoxelAndStoresOnlyMixedBricks) {
  const Eigen::Vector3i dims(19, 8, 13);  // bricks: 3 x 1 x 2, the last in x and z partial
  std::vector<uint8_t> dense(static_cast<size_t>(dims.prod()), 7);
  const auto at = [&](int i, int j, int k) -> uint8_t& { return dense[(static_cast<size_t>(k) * 8 + j) * 19 + i]; };
  at(3, 2, 1) = 1;              // brick (0, 0, 0) mixed
  at(17, 7, 12) = 2;            // brick (2, 0, 1), partial in x and z: mixed
  for (int k = 8; k < 13; ++k)  // brick (1, 0, 1): every voxel 9, a uniform brick of another value
    for (int j = 0; j < 8; ++j)
      for (int i = 8; i < 16; ++i) at(i, j, k) = 9;
  std::vector<BrickedGrid> grids;
  for (int threads : {1, 2}) {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, threads);
    grids.push_back(BrickedGrid::Build(dims, [&](const Eigen::Vector3i& lo, uint8_t* out) {
      for (int z = 0; z < 8; ++z)
        for (int y = 0; y < 8; ++y)
          for (int x = 0; x < 8; ++x) {
            const Eigen::Vector3i v = lo + Eigen::Vector3i(x, y, z);
            // Outside the grid the value is meant to be ignored: write one that differs.
            out[(z * 8 + y) * 8 + x] = (v.array() < dims.array()).all() ? at(v.x(), v.y(), v.z()) : 200;
          }
    }));
  }
  const BrickedGrid& g = grids[0];
  EXPECT_EQ(g, grids[1]);
  EXPECT_EQ(g.num_voxels(), dense.size());
  EXPECT_EQ(g.num_stored_bricks(), 2u);
  EXPECT_EQ(g.bytes(), 6 * sizeof(uint32_t) + 2 * 512u);
  for (int k = 0; k < dims.z(); ++k)
    for (int j = 0; j < dims.y(); ++j)
      for (int i = 0; i < dims.x(); ++i) ASSERT_EQ(g.Get(i, j, k), at(i, j, k)) << i << " " << j << " " << k;
  const BrickedGrid u = BrickedGrid::Uniform(dims, 5);
  EXPECT_EQ(u.num_stored_bricks(), 0u);
  EXPECT_EQ(u.Get(18, 7, 12), 5);
}

TEST(GroundTruth, BoxRoomCountIsExact) {
  const Vec3 lo(0.05, 0.1, 0.2), hi(4.05, 3.17, 2.73);
  const World w = MakeWorld(testing::BoxMesh(lo, hi), Vec3(2, 1.5, 1.2));
  const EmbreeScene scene(w.mesh);
  for (double r : {0.1, 0.25, 0.3, 0.5}) {
    const GroundTruth gt = ComputeGroundTruth(w, scene, r);
    ExpectBoxCount(gt.reachable_voxels, hi - lo, r);
    // Free but unreachable: only voxels whose centre lies on a wall (at 0.1 m the walls at 0.05 m
    // pass through centres), which parity may call inside and every segment from them touches.
    for (int k = 0; k < gt.dims.z(); ++k)
      for (int j = 0; j < gt.dims.y(); ++j)
        for (int i = 0; i < gt.dims.x(); ++i)
          if (gt.Get(i, j, k) == GroundTruth::kFree) {
            EXPECT_LT(scene.ClosestDistance(gt.Centre(i, j, k), 1.0), 1e-5) << r;
          }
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
    area += 0.5 *
            (sphere.vertices[t[1]] - sphere.vertices[t[0]]).cross(sphere.vertices[t[2]] - sphere.vertices[t[0]]).norm();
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

// A square tube along x without its end faces: the four side walls of [x0, x1] x [y0, y1] x [z0, z1],
// each a quad split in two.
TriangleMesh OpenTube(double x0, double x1, const Vec3& lo_yz, const Vec3& hi_yz) {
  TriangleMesh box = testing::BoxMesh(Vec3(x0, lo_yz.y(), lo_yz.z()), Vec3(x1, hi_yz.y(), hi_yz.z()));
  // BoxMesh's faces, two triangles each: z=lo, z=hi, y=lo, y=hi, x=lo, x=hi. Keep the first four.
  box.triangles.resize(8);
  return box;
}

// One quad (two triangles) at x = x0 spanning [y0, y1] x [z0, z1].
TriangleMesh QuadX(double x0, const Vec3& lo_yz, const Vec3& hi_yz) {
  TriangleMesh q;
  q.vertices = {Vec3f(x0, lo_yz.y(), lo_yz.z()), Vec3f(x0, hi_yz.y(), lo_yz.z()), Vec3f(x0, hi_yz.y(), hi_yz.z()),
                Vec3f(x0, lo_yz.y(), hi_yz.z())};
  q.triangles = {Eigen::Vector3i(0, 1, 2), Eigen::Vector3i(0, 2, 3)};
  return q;
}

TEST(GroundTruth, OverlappingTilesCountTheOverlapAndTheFloodCrossesTheSeam) {
  // Two tube tiles of one cross-section overlapping by 0.4 m along x (their walls coincide there:
  // duplicate faces), each closed at its far end: the cave is [0.05, 10.05] x [0.1, 2.1] x [0.2, 2.2].
  const Vec3 lo(0, 0.1, 0.2), hi(0, 2.1, 2.2);
  TriangleMesh mesh = OpenTube(0.05, 5.45, lo, hi);
  mesh.Append(OpenTube(5.05, 10.05, lo, hi));
  mesh.Append(QuadX(0.05, lo, hi));
  mesh.Append(QuadX(10.05, lo, hi));
  World w = MakeWorld(mesh, Vec3(1, 1, 1));
  w.bounds = Aabb{Vec3(-1, -1, -1), Vec3(11, 3, 3)};  // room around the cave: the flood must stay inside
  const EmbreeScene scene(w.mesh);
  for (double r : {0.25, 0.5}) {
    const GroundTruth gt = ComputeGroundTruth(w, scene, r);
    ExpectBoxCount(gt.reachable_voxels, Vec3(10, 2, 2), r);
    EXPECT_EQ(gt.At(Vec3(5.25, 1.1, 1.2)), GroundTruth::kReachable) << "the overlap";
    EXPECT_EQ(gt.At(Vec3(9, 1.1, 1.2)), GroundTruth::kReachable) << "the second tile";
    EXPECT_NE(gt.At(Vec3(5.25, 2.6, 1.2)), GroundTruth::kReachable) << "outside the seam";
  }
}

TEST(GroundTruth, SeamGapNarrowerThanAVoxelIsNotThreaded) {
  // Tile A's tube ends 0.2 m inside tile B's slightly wider tube: between their walls a 2 cm gap
  // opens from B's inside to the rock around A. The free space is the two tubes' insides.
  TriangleMesh mesh = OpenTube(0.05, 5.2, Vec3(0, 0.1, 0.1), Vec3(0, 2.1, 2.1));
  mesh.Append(OpenTube(5.0, 10.05, Vec3(0, 0.08, 0.08), Vec3(0, 2.12, 2.12)));
  mesh.Append(QuadX(0.05, Vec3(0, 0.1, 0.1), Vec3(0, 2.1, 2.1)));
  mesh.Append(QuadX(10.05, Vec3(0, 0.08, 0.08), Vec3(0, 2.12, 2.12)));
  World w = MakeWorld(mesh, Vec3(1, 1, 1));
  w.bounds = Aabb{Vec3(-1, -1, -1), Vec3(11, 3, 3)};
  const EmbreeScene scene(w.mesh);
  const double inside = 5.0 * 2.0 * 2.0 + 5.05 * 2.04 * 2.04;  // A up to B's start, then B
  for (double r : {0.2, 0.25, 0.3, 0.5}) {
    const GroundTruth gt = ComputeGroundTruth(w, scene, r);
    EXPECT_EQ(gt.At(Vec3(9, 1.1, 1.1)), GroundTruth::kReachable) << r;
    for (const Vec3& p : {Vec3(2, 2.6, 1.1), Vec3(2, -0.5, 1.1), Vec3(4.5, 1.1, 2.6), Vec3(-0.5, 1, 1)})
      EXPECT_NE(gt.At(p), GroundTruth::kReachable) << r << " " << p.transpose();
    // Not the shell around A (its volume alone is 12 x 4 x 4 - 5.2 x 2 x 2 m^3).
    EXPECT_LT(gt.volume_m3, inside + 0.5 * 4 * 10 * 2.1 * r) << r;
  }
}

TEST(GroundTruth, GapNarrowerThanMinGapIsNotThreaded) {
  // Tile A's tube ends 0.2 m inside tile B's wider tube; between A's wall at y = -0.05 and B's at
  // y = -0.25 a 0.2 m slot runs from B's inside back past B's open start (x = 5.0) to the rock
  // around A. At 0.3 m a voxel centre (y = -0.15) lies in the slot, 0.1 m from both walls: the
  // flood threads it unless the world's min_gap_m exceeds 0.2 m.
  TriangleMesh mesh = OpenTube(0.05, 5.2, Vec3(0, -0.05, -0.05), Vec3(0, 2.05, 2.05));
  mesh.Append(OpenTube(5.0, 10.05, Vec3(0, -0.25, -0.25), Vec3(0, 2.25, 2.25)));
  mesh.Append(QuadX(0.05, Vec3(0, -0.05, -0.05), Vec3(0, 2.05, 2.05)));
  mesh.Append(QuadX(10.05, Vec3(0, -0.25, -0.25), Vec3(0, 2.25, 2.25)));
  World w = MakeWorld(mesh, Vec3(1, 1, 1));
  w.bounds = Aabb{Vec3(-1, -1, -1), Vec3(11, 3, 3)};
  const EmbreeScene scene(w.mesh);
  const double r = 0.3;
  const Vec3 around_a(2, -0.6, 1.0), in_b(9, 1.0, 1.0);
  w.min_gap_m = 0.0;  // a tenth of a voxel only: the slot is threaded
  const GroundTruth open = ComputeGroundTruth(w, scene, r);
  EXPECT_EQ(open.At(in_b), GroundTruth::kReachable);
  EXPECT_EQ(open.At(around_a), GroundTruth::kReachable) << "the slot leads out";
  for (double gap : {0.3, kDefaultMinGapM}) {
    w.min_gap_m = gap;
    const GroundTruth gt = ComputeGroundTruth(w, scene, r);
    EXPECT_EQ(gt.At(in_b), GroundTruth::kReachable) << gap;
    EXPECT_NE(gt.At(around_a), GroundTruth::kReachable) << gap;
    // The two tubes' insides (A up to B's start, then B), within a voxel layer of their walls.
    const double inside = 5.0 * 2.1 * 2.1 + 5.05 * 2.5 * 2.5;
    EXPECT_LT(gt.volume_m3, inside) << gap;
    EXPECT_GT(gt.volume_m3, 0.6 * inside) << gap;
  }
}

TEST(GroundTruth, WallThinnerThanAVoxelSeparatesItsSides) {
  // A closed room [0.05, 6.05] x [0.1, 3.1] x [0.2, 3.2] split at x = 3 by a partition: once a slab
  // 0.1 m thick (a closed box touching the room's walls), once a single surface. At 0.5 m no voxel
  // centre lies in the slab: a centre-sample inside test joins the two halves.
  const Vec3 lo(0.05, 0.1, 0.2), hi(6.05, 3.1, 3.2);
  for (int kind = 0; kind < 2; ++kind) {
    TriangleMesh mesh = testing::BoxMesh(lo, hi);
    if (kind == 0)
      mesh.Append(testing::BoxMesh(Vec3(2.95, lo.y(), lo.z()), Vec3(3.05, hi.y(), hi.z())));
    else
      mesh.Append(QuadX(3.0, lo, hi));
    World w = MakeWorld(mesh, Vec3(1, 1, 1));
    const EmbreeScene scene(w.mesh);
    for (double r : {0.5, 0.3}) {
      const GroundTruth gt = ComputeGroundTruth(w, scene, r);
      ExpectBoxCount(gt.reachable_voxels, Vec3((kind == 0 ? 2.95 : 3.0) - lo.x(), hi.y() - lo.y(), hi.z() - lo.z()), r);
      EXPECT_NE(gt.At(Vec3(4.5, 1.5, 1.5)), GroundTruth::kReachable) << kind << " " << r;
    }
  }
}

TEST(GroundTruth, OpenMeshIsClosedByTheBounds) {
  // A room open on top, a single surface, with the bounds 1 m above its rim: the free space is the
  // whole bounds box [0, 5] x [0, 5] x [0, 4] (the walls lie on voxel faces at 0.25 m).
  TriangleMesh room = testing::BoxMesh(Vec3(0, 0, 0), Vec3(5, 5, 3));
  room.triangles.erase(room.triangles.begin() + 2, room.triangles.begin() + 4);  // the z = 3 face
  World w = MakeWorld(room, Vec3(2.5, 2.5, 1.5));
  w.bounds = Aabb{Vec3(0, 0, 0), Vec3(5, 5, 4)};
  const EmbreeScene scene(w.mesh);
  const GroundTruth gt = ComputeGroundTruth(w, scene, 0.25);
  EXPECT_EQ(gt.reachable_voxels, 20 * 20 * 16);
  EXPECT_DOUBLE_EQ(gt.volume_m3, 100.0);
  // A tube open at one end inside larger bounds: the free space runs out of the open end, around
  // the tube and fills the bounds outside it too (no voxel centre lies on a wall).
  TriangleMesh tube = OpenTube(1.05, 8.05, Vec3(0, 1.1, 1.2), Vec3(0, 3.1, 3.2));
  tube.Append(QuadX(1.05, Vec3(0, 1.1, 1.2), Vec3(0, 3.1, 3.2)));
  World t = MakeWorld(tube, Vec3(4, 2, 2));
  t.bounds = Aabb{Vec3(0, 0, 0), Vec3(10, 4.5, 4.5)};
  const EmbreeScene tscene(t.mesh);
  const GroundTruth tg = ComputeGroundTruth(t, tscene, 0.25);
  EXPECT_EQ(tg.reachable_voxels, tg.dims.prod());  // every centre connects (none lies on a wall)
}

TEST(GroundTruth, DuplicateFacesChangeNothing) {
  // Every triangle twice: parity counts each crossing twice (everything would be rock); the
  // surface is the same surface.
  const Vec3 lo(0.05, 0.1, 0.2), hi(4.05, 3.17, 2.73);
  TriangleMesh once = testing::BoxMesh(lo, hi);
  TriangleMesh twice = once;
  twice.Append(once);
  const World w1 = MakeWorld(once, Vec3(2, 1.5, 1.2)), w2 = MakeWorld(twice, Vec3(2, 1.5, 1.2));
  const EmbreeScene s1(w1.mesh), s2(w2.mesh);
  for (double r : {0.25, 0.5}) {
    const GroundTruth a = ComputeGroundTruth(w1, s1, r), b = ComputeGroundTruth(w2, s2, r);
    ExpectBoxCount(b.reachable_voxels, hi - lo, r);
    EXPECT_EQ(a.reachable_voxels, b.reachable_voxels);
  }
}

TEST(GroundTruth, BadInput) {
  const World w = MakeWorld(testing::BoxMesh(Vec3(0, 0, 0), Vec3(2, 2, 2)), Vec3(1, 1, 1));
  const EmbreeScene scene(w.mesh);
  EXPECT_THROW(ComputeGroundTruth(w, scene, 0.0), InputError);
  EXPECT_THROW(ComputeGroundTruth(w, scene, -0.3), InputError);
  // A closed shell wound as a cave's (triangles facing the space they enclose, as the cave
  // generator writes them) with the start outside it: the start lies in the rock around the cave.
  World rock = w;
  for (auto& t : rock.mesh.triangles) std::swap(t[1], t[2]);
  ASSERT_LT(SignedVolume(rock.mesh), 0.0);
  rock.bounds = Aabb{Vec3(-1, -1, -1), Vec3(3, 3, 3)};
  rock.start.x = -0.5;  // inside the bounds, outside the room
  const EmbreeScene rock_scene(rock.mesh);
  try {
    ComputeGroundTruth(rock, rock_scene, 0.25);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "test.yaml");
    EXPECT_EQ(e.key(), "start");
    EXPECT_NE(e.message().find("rock"), std::string::npos) << e.what();
  }
  // The same box wound outwards is a solid inside the bounds: the start beside it is in free
  // space, which is the bounds less the box (4^3 - 2^3 = 56 m^3; faces on voxel faces: exact),
  // and the world is of the solids-in-bounds kind.
  World solid = w;
  solid.bounds = rock.bounds;
  solid.start.x = -0.5;
  const GroundTruth gt = ComputeGroundTruth(solid, scene, 0.25);
  EXPECT_DOUBLE_EQ(gt.volume_m3, 56.0);
  EXPECT_FALSE(gt.start_enclosed);
  EXPECT_EQ(gt.kind(), GroundTruth::Kind::kSolidsInBounds);
  // With the start inside it, the outward box is a room (the start chooses the side): 8 m^3.
  solid.start.x = 1.0;
  const GroundTruth room = ComputeGroundTruth(solid, scene, 0.25);
  EXPECT_DOUBLE_EQ(room.volume_m3, 8.0);
  EXPECT_EQ(room.kind(), GroundTruth::Kind::kClosedShell);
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
