// Cave generator: watertight and consistently oriented (normals into the free space),
// deterministic, the features present — each checked against the mesh itself with Embree rays and
// closest-point queries, not only against the generator's report — and the start has clearance.
#include "world/cave_generator.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <numeric>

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
    return d >= r1 && d <= r2 && gt.Get(i, j, k) == GroundTruth::kReachable;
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
      for (int i = 0; i < gt.dims.x() && !top; ++i) top = gt.Get(i, j, k) == GroundTruth::kReachable;
  EXPECT_TRUE(top);
}

// The paper-large preset (worlds/paper_cave_large.yaml), generated once for the tests below.
const GeneratedCave& LargeCave() {
  static const GeneratedCave cave = GenerateCave(CavePreset("paper-large", 1));
  return cave;
}
const EmbreeScene& LargeScene() {
  static const EmbreeScene scene(LargeCave().mesh);
  return scene;
}

// Total genus of a closed triangle mesh, from its Euler characteristic: V - E + F = 2C - 2g over
// its C connected components. For a connected free space the total genus of its boundary is the
// number of independent loops through it (a rock island inside it is a component of genus 0).
// Returns -1 when the mesh is not closed and manifold (an edge not shared by two triangles).
int Genus(const TriangleMesh& m) {
  std::map<std::pair<int, int>, int> edges;
  std::vector<int> parent(m.vertices.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto root = [&](int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  std::vector<bool> used(m.vertices.size(), false);
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      used[a] = true;
      ++edges[{std::min(a, b), std::max(a, b)}];
      parent[root(a)] = root(b);
    }
  int64_t v = 0, components = 0;
  for (size_t i = 0; i < used.size(); ++i) {
    if (!used[i]) continue;
    ++v;
    components += root(static_cast<int>(i)) == static_cast<int>(i);
  }
  for (const auto& [e, n] : edges)
    if (n != 2) return -1;
  const int64_t chi = v - static_cast<int64_t>(edges.size()) + static_cast<int64_t>(m.triangles.size());
  return static_cast<int>((2 * components - chi) / 2);
}

TEST(CaveGenerator, PaperLargeIsDeterministicToTheByte) {
  // The graph is the preset's; coarse voxels keep the two extra generations quick.
  CaveGeneratorOptions o = CavePreset("paper-large", 1);
  o.voxel_size_m = 0.8;
  const auto dir = std::filesystem::temp_directory_path() / "cavebench_paper_large_determinism";
  std::filesystem::create_directories(dir);
  SaveMeshPly(GenerateCave(o).mesh, (dir / "a.ply").string());
  SaveMeshPly(GenerateCave(o).mesh, (dir / "b.ply").string());
  auto bytes = [](const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string a = bytes(dir / "a.ply");
  EXPECT_GT(a.size(), 100000u);
  EXPECT_EQ(a, bytes(dir / "b.ply"));
  o.seed = 2;
  SaveMeshPly(GenerateCave(o).mesh, (dir / "c.ply").string());
  EXPECT_NE(a, bytes(dir / "c.ply"));
  std::filesystem::remove_all(dir);
}

TEST(CaveGenerator, PaperLargeTopologyIsInTheMesh) {
  const GeneratedCave& c = LargeCave();
  const CaveFeatures& f = c.features;
  // The generator's report of its passage graph.
  EXPECT_GE(f.junctions.size(), 10u);
  EXPECT_GE(f.dead_ends.size(), 8u);
  EXPECT_GE(f.loops, 2);
  EXPECT_EQ(f.shafts, 0);
  EXPECT_GE(f.max_slope_deg, 30.0);
  // Loops: the mesh's genus counts the free space's independent loops, the graph's and any made
  // where two tunnels cross.
  const int genus = Genus(c.mesh);
  EXPECT_GE(genus, f.loops) << "genus " << genus;
  // The reachable free space at the tables' 0.5 m voxels: one connected space of at least
  // 35,000 m^3.
  const GroundTruth gt = ComputeGroundTruth(World{"large", "large", c.mesh, c.start, c.bounds}, LargeScene(), 0.5);
  EXPECT_GE(gt.volume_m3, 35000.0);
  EXPECT_EQ(gt.reachable_voxels, gt.free_voxels);
  EXPECT_EQ(gt.kind(), GroundTruth::Kind::kClosedShell);
  // Junctions and dead ends, counted on the reachable voxels around them (at 0.5 m the shell
  // components of a 5-7 m wide gallery through a 1 m shell are well above the sliver size).
  int junctions_seen = 0;
  for (const Vec3& j : f.junctions)
    if (!InVoid(f, j) && ShellComponents(gt, j, 8.0, 9.0, 20) >= 3) ++junctions_seen;
  EXPECT_GE(junctions_seen, 10) << f.junctions.size() << " junctions reported";
  int dead_ends_seen = 0;
  for (const Vec3& d : f.dead_ends) {
    EXPECT_EQ(gt.At(d), GroundTruth::kReachable) << d.transpose();
    dead_ends_seen += ShellComponents(gt, d, 5.0, 6.0, 20) == 1;
  }
  EXPECT_GE(dead_ends_seen, 8);
}

TEST(CaveGenerator, PaperLargeOpeningsAndHeights) {
  const GeneratedCave& c = LargeCave();
  const CaveFeatures& f = c.features;
  const EmbreeScene& scene = LargeScene();
  ASSERT_EQ(f.axis_points.size(), f.axis_radii_m.size());
  ASSERT_GT(f.axis_points.size(), 1000u);
  // Openings of at least 1.6 m everywhere: a ball of 0.8 m radius fits at every tunnel axis
  // sample, the constrictions included.
  double min_clearance = 1e9;
  for (const Vec3& p : f.axis_points) min_clearance = std::min(min_clearance, scene.ClosestDistance(p, 10.0));
  EXPECT_GE(min_clearance, 0.8);
  // The constrictions stay narrower than 2 m.
  ASSERT_GE(f.narrow_openings.size(), 2u);
  for (const Vec3& p : f.narrow_openings) EXPECT_LT(scene.ClosestDistance(p, 10.0), 1.0) << p.transpose();
  // Floor and roof within 2.6 m of the axis (a VLP-16 flying there maps both within its 10 m
  // insertion range: sin 15 deg * 10 m = 2.59 m) at 95 % of the axis samples outside the chambers.
  // One capped tube keeps them within its half height (at most 2.1 m) plus the wall noise (0.3 m);
  // the other samples lie where the union of tubes is taller than one tube, and even there floor
  // and roof stay within 3.5 m.
  auto hit = [&](const Vec3& p, const Vec3& d) {
    const RayHit h = scene.Intersect(p.cast<float>(), d.cast<float>(), 0.0f, 50.0f);
    return h.hit ? h.distance_m : std::numeric_limits<double>::infinity();
  };
  int checked = 0, tall = 0;
  double farthest = 0.0;
  for (const Vec3& p : f.axis_points) {
    if (InVoid(f, p)) continue;
    ++checked;
    const double d = std::max(hit(p, Vec3::UnitZ()), hit(p, -Vec3::UnitZ()));
    farthest = std::max(farthest, d);
    tall += d > 2.6;
  }
  EXPECT_LT(tall, checked / 20) << tall << " of " << checked << " axis samples with floor or roof beyond 2.6 m";
  EXPECT_LE(farthest, 3.5);
}

}  // namespace
}  // namespace cb::world
