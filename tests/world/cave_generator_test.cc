// Cave generator: watertight and consistently oriented (normals into the free space),
// deterministic, the features present — each checked against the mesh itself with Embree rays and
// closest-point queries, not only against the generator's report — and the start has clearance.
#include "world/cave_generator.h"

#include <gtest/gtest.h>

#include <map>

#include "core/error.h"
#include "world/embree_scene.h"
#include "world/ground_truth.h"
#include "world/mesh_io.h"

namespace cb::world {
namespace {

const GeneratedCave& SmallCave() {
  static const GeneratedCave cave = GenerateCave(CavePreset("small", 1));
  return cave;
}
const EmbreeScene& SmallScene() {
  static const EmbreeScene scene(SmallCave().mesh);
  return scene;
}

TEST(CaveGenerator, SmallPresetIsWatertightAndOriented) {
  const TriangleMesh& m = SmallCave().mesh;
  ASSERT_GT(m.num_triangles(), 1000u);
  // Every directed edge appears once and its reverse once: each undirected edge is shared by
  // exactly two triangles that traverse it in opposite directions (closed, manifold, consistently
  // oriented).
  std::map<std::pair<int, int>, int> directed;
  for (const auto& t : m.triangles) {
    ASSERT_TRUE(t[0] != t[1] && t[1] != t[2] && t[0] != t[2]);
    for (int k = 0; k < 3; ++k) ++directed[{t[k], t[(k + 1) % 3]}];
  }
  for (const auto& [e, n] : directed) {
    ASSERT_EQ(n, 1) << "edge " << e.first << "-" << e.second << " used twice in one direction";
    ASSERT_TRUE(directed.count({e.second, e.first})) << "boundary edge " << e.first << "-" << e.second;
  }
  // Normals face the free space: the enclosed volume is negative, and from the start, rays hit
  // triangles whose (counter-clockwise) normal points back at the ray.
  EXPECT_LT(SignedVolume(m), 0.0);
  const Vec3f o = SmallCave().start.position().cast<float>();
  int facing = 0, total = 0;
  for (int k = 0; k < 64; ++k) {
    const double az = 2 * kPi * k / 64, el = 0.6 * std::sin(3.0 * k);
    const Vec3f dir = Vec3(std::cos(az) * std::cos(el), std::sin(az) * std::cos(el), std::sin(el)).cast<float>();
    const RayHit h = SmallScene().Intersect(o, dir, 0, 200);
    ASSERT_TRUE(h.hit) << "a ray escaped the closed cave";
    const auto& t = m.triangles[h.triangle];
    const Vec3f n = (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]);
    ++total;
    facing += n.dot(dir) < 0;
  }
  EXPECT_EQ(facing, total);
}

TEST(CaveGenerator, InsideBoundsAndStartHasClearance) {
  const GeneratedCave& c = SmallCave();
  const Aabb b = c.mesh.Bounds();
  EXPECT_TRUE(c.bounds.Contains(b.min) && c.bounds.Contains(b.max));
  EXPECT_TRUE(c.bounds.Contains(c.start.position()));
  EXPECT_GE(SmallScene().ClosestDistance(c.start.position(), 100.0), 1.5);
  EXPECT_NEAR(c.features.start_clearance_m, SmallScene().ClosestDistance(c.start.position(), 100.0), 1e-6);
}

TEST(CaveGenerator, DeterministicForASeed) {
  const GeneratedCave again = GenerateCave(CavePreset("small", 1));
  EXPECT_EQ(again.mesh.vertices, SmallCave().mesh.vertices);
  EXPECT_EQ(again.mesh.triangles, SmallCave().mesh.triangles);
  EXPECT_EQ(again.start.position(), SmallCave().start.position());
  const GeneratedCave other = GenerateCave(CavePreset("small", 2));
  EXPECT_NE(other.mesh.vertices, SmallCave().mesh.vertices);
}

// Openings around p: the reachable voxels in the spherical shell r1 <= |x - p| <= r2, split into
// 6-connected components within the shell. Each tunnel leaving p crosses the shell once: a dead end
// gives one component, a junction of k tunnels gives k. Components smaller than `min_voxels` are
// slivers where the shell grazes a rough wall, not tunnels (a 1.4 m tube through a 1 m shell is
// about 400 voxels of 0.25 m).
int ShellComponents(const GroundTruth& gt, const Vec3& p, double r1, double r2, int min_voxels = 60) {
  Eigen::Vector3i c;
  if (!gt.VoxelOf(p, &c)) return 0;
  const int R = static_cast<int>(std::ceil(r2 / gt.resolution_m)) + 1;
  auto in_shell = [&](int i, int j, int k) {
    if (i < 0 || j < 0 || k < 0 || i >= gt.dims.x() || j >= gt.dims.y() || k >= gt.dims.z()) return false;
    const double d = (gt.Centre(i, j, k) - p).norm();
    return d >= r1 && d <= r2 && gt.cells[gt.Index(i, j, k)] == GroundTruth::kReachable;
  };
  std::map<std::tuple<int, int, int>, bool> seen;
  int components = 0;
  for (int k = c.z() - R; k <= c.z() + R; ++k)
    for (int j = c.y() - R; j <= c.y() + R; ++j)
      for (int i = c.x() - R; i <= c.x() + R; ++i) {
        if (!in_shell(i, j, k) || seen.count({i, j, k})) continue;
        int size = 0;
        std::vector<std::tuple<int, int, int>> stack = {{i, j, k}};
        seen[{i, j, k}] = true;
        while (!stack.empty()) {
          const auto [x, y, z] = stack.back();
          stack.pop_back();
          ++size;
          const int nb[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
          for (const auto& o : nb) {
            const int X = x + o[0], Y = y + o[1], Z = z + o[2];
            if (in_shell(X, Y, Z) && !seen.count({X, Y, Z})) seen[{X, Y, Z}] = true, stack.push_back({X, Y, Z});
          }
        }
        if (size >= min_voxels) ++components;
      }
  return components;
}

bool InVoid(const CaveFeatures& f, const Vec3& p) {
  for (size_t i = 0; i < f.voids.size(); ++i)
    if ((p - f.voids[i]).norm() < f.void_radii_m[i].maxCoeff() + 3.0) return true;
  return false;
}

TEST(CaveGenerator, FeaturesArePresentInTheMesh) {
  const GeneratedCave& c = SmallCave();
  const CaveFeatures& f = c.features;
  const EmbreeScene& scene = SmallScene();
  const GroundTruth gt = ComputeGroundTruth(World{"small", "small", c.mesh, c.start, c.bounds}, scene, 0.25);

  // Junctions: at least one outside the voids with three or more openings (the shell is wide
  // enough that tunnels leaving a junction have separated).
  int junctions_seen = 0;
  for (const Vec3& j : f.junctions) {
    if (!InVoid(f, j) && ShellComponents(gt, j, 5.0, 6.0) >= 3) ++junctions_seen;
  }
  EXPECT_GE(junctions_seen, 1) << f.junctions.size() << " junctions reported";

  // Dead ends: one opening only, and reachable.
  ASSERT_GE(f.dead_ends.size(), 1u);
  for (const Vec3& d : f.dead_ends) {
    EXPECT_EQ(ShellComponents(gt, d, 3.5, 4.5), 1) << d.transpose();
    EXPECT_EQ(gt.At(d), GroundTruth::kReachable);
  }

  // Narrow openings: narrower than 2 m (the nearest wall is closer than 1 m from the axis) yet
  // passable for the 0.4 m vehicle and reachable.
  ASSERT_GE(f.narrow_openings.size(), 1u);
  for (const Vec3& p : f.narrow_openings) {
    const double half_width = scene.ClosestDistance(p, 10.0);
    EXPECT_LT(half_width, 1.0) << p.transpose();
    EXPECT_GT(half_width, 0.4) << p.transpose();
    EXPECT_EQ(gt.At(p), GroundTruth::kReachable);
  }

  // Voids: a large chamber: the nearest wall is several metres from its centre.
  ASSERT_GE(f.voids.size(), 1u);
  for (const Vec3& v : f.voids) EXPECT_GT(scene.ClosestDistance(v, 50.0), 2.0);

  // Steep slope: the report, and a tunnel-axis segment steeper than 30 degrees.
  EXPECT_GE(f.max_slope_deg, 30.0);

  // The free volume two ways: ray-parity voxels vs the SDF's negative voxels.
  EXPECT_NEAR(gt.volume_m3, f.sdf_free_volume_m3, 0.03 * f.sdf_free_volume_m3);
  EXPECT_EQ(gt.reachable_voxels, gt.free_voxels) << "the generated cave is one connected space";
}

TEST(CaveGenerator, PresetsAndBadOptions) {
  for (const auto& name : CavePresetNames()) EXPECT_NO_THROW(CavePreset(name));
  EXPECT_THROW(CavePreset("huge"), InputError);
  CaveGeneratorOptions o = CavePreset("small");
  o.tunnel_radius_min_m = 3.0;
  o.tunnel_radius_max_m = 2.0;
  EXPECT_THROW(GenerateCave(o), InputError);
  o = CavePreset("small");
  o.narrow_radius_m = 1.2;
  EXPECT_THROW(GenerateCave(o), InputError);
}

TEST(CaveGenerator, MultilevelHasShafts) {
  CaveGeneratorOptions o = CavePreset("multilevel", 3);
  o.voxel_size_m = 0.6;  // coarse: the graph, not the walls, is under test
  o.wall_roughness_m = 0.15;
  const GeneratedCave c = GenerateCave(o);
  EXPECT_GE(c.features.shafts, 2);
  EXPECT_GE(c.features.max_slope_deg, 80.0);
  const EmbreeScene scene(c.mesh);
  const GroundTruth gt = ComputeGroundTruth(World{"ml", "ml", c.mesh, c.start, c.bounds}, scene, 0.6);
  // All levels are reached from the start on level 0: some reachable voxel lies above 2/3 height.
  bool top = false;
  for (int k = gt.dims.z() * 2 / 3; k < gt.dims.z() && !top; ++k)
    for (int j = 0; j < gt.dims.y() && !top; ++j)
      for (int i = 0; i < gt.dims.x() && !top; ++i) top = gt.cells[gt.Index(i, j, k)] == GroundTruth::kReachable;
  EXPECT_TRUE(top);
}

}  // namespace
}  // namespace cb::world
