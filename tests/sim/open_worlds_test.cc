// Worlds the bounds close: a roofless drift built of closed slabs (a floor and wall slabs, each a
// closed box thinner than a voxel, open on top and at its portal), an open-topped room of single
// surfaces, and a tube of single surfaces with one open end inside larger bounds. Each loads; its
// ground-truth free volume is checked against a brute-force count of voxel centres (point in box,
// no ray casting) and against the volume known by construction; and a short mission flown in it
// never leaves the bounds.
//
// Geometry: every face lies on a multiple of 0.5 m or 0.05 m off one, so no voxel centre at 0.25 or
// 0.5 m ((i + 0.5) r) lies within a tenth of a voxel of a face, where the ground truth's clearance
// rule would drop it. Then the reachable voxels are exactly the centres inside the bounds' grid and
// outside every solid, and the free volume differs from the true one only by the voxelisation of
// the solids: along each axis a box of length L holds between floor(L / r) and ceil(L / r) centres.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "sim/mission.h"
#include "sim/scenario.h"
#include "sim_test_util.h"
#include "world/embree_scene.h"
#include "world/ground_truth.h"
#include "world/world.h"
#include "world/world_info.h"

namespace cb::sim {
namespace {

using world::TriangleMesh;

/// One rectangle of a single surface: the corner c and the edges u and v.
TriangleMesh Quad(const Vec3& c, const Vec3& u, const Vec3& v) {
  TriangleMesh m;
  for (const Vec3& p : {c, Vec3(c + u), Vec3(c + u + v), Vec3(c + v)}) m.vertices.push_back(p.cast<float>());
  m.triangles.emplace_back(0, 1, 2);
  m.triangles.emplace_back(0, 2, 3);
  return m;
}

struct OpenWorld {
  std::string name;
  TriangleMesh mesh;
  std::vector<Aabb> solids;  // the closed solids (empty: single surfaces, which hold no volume)
  Aabb bounds;
  Vec3 start;
  world::GroundTruth::Kind kind;
};

// The drift: 16 m long, 4.1 m wide between its walls, walls 3.05 m high and 0.4 m thick on a floor
// slab 0.4 m thick; the portal (x = 0) and the top are open. The side walls run into the end wall
// (as a mine model's slabs overlap), so no two slabs share an edge and the mesh is closed.
OpenWorld Drift() {
  OpenWorld w;
  w.name = "drift";
  w.solids = {
      {Vec3(0, -0.95, -0.45), Vec3(16.45, 4.95, -0.05)},    // floor
      {Vec3(0, -0.45, -0.05), Vec3(16.05, -0.05, 3.0)},     // left wall
      {Vec3(0, 4.05, -0.05), Vec3(16.05, 4.45, 3.0)},       // right wall
      {Vec3(15.95, -0.45, -0.05), Vec3(16.45, 4.45, 3.0)},  // end wall
  };
  for (const Aabb& s : w.solids) w.mesh.Append(testing::Room(s.min, s.max));  // a closed box, wound outwards
  w.bounds = {Vec3(-2, -1, -1), Vec3(17, 5, 4)};
  w.start = Vec3(2, 2, 1.5);
  w.kind = world::GroundTruth::Kind::kSolidsInBounds;
  return w;
}

// A room of single surfaces, 5.9 x 5.9 m and 3 m high, without a ceiling, inside bounds 1 m wider
// on every side and 1.45 m above its walls.
OpenWorld OpenRoom() {
  OpenWorld w;
  w.name = "open_room";
  const double a = 0.05, b = 5.95, h = 3.05;
  w.mesh.Append(Quad(Vec3(a, a, a), Vec3(b - a, 0, 0), Vec3(0, b - a, 0)));  // floor
  w.mesh.Append(Quad(Vec3(a, a, a), Vec3(b - a, 0, 0), Vec3(0, 0, h - a)));  // y = a
  w.mesh.Append(Quad(Vec3(a, b, a), Vec3(b - a, 0, 0), Vec3(0, 0, h - a)));  // y = b
  w.mesh.Append(Quad(Vec3(a, a, a), Vec3(0, b - a, 0), Vec3(0, 0, h - a)));  // x = a
  w.mesh.Append(Quad(Vec3(b, a, a), Vec3(0, b - a, 0), Vec3(0, 0, h - a)));  // x = b
  w.bounds = {Vec3(-1, -1, -1), Vec3(7, 7, 4.5)};
  w.start = Vec3(3, 3, 1.5);
  w.kind = world::GroundTruth::Kind::kOpenShell;
  return w;
}

// A square tube of single surfaces, 12 m long and 3 m across, closed at x = 0.05 by a cap and
// open at x = 12.05, inside bounds that reach 3.95 m beyond its open end, 1 m beside it and half a
// metre above and below it (too low for the vehicle: the space outside the tube that it can reach
// is the box beyond the open end).
OpenWorld OpenTube() {
  OpenWorld w;
  w.name = "open_tube";
  const double x0 = 0.05, x1 = 12.05, a = 0.05, b = 3.05;
  w.mesh.Append(Quad(Vec3(x0, a, a), Vec3(x1 - x0, 0, 0), Vec3(0, b - a, 0)));  // z = a
  w.mesh.Append(Quad(Vec3(x0, a, b), Vec3(x1 - x0, 0, 0), Vec3(0, b - a, 0)));  // z = b
  w.mesh.Append(Quad(Vec3(x0, a, a), Vec3(x1 - x0, 0, 0), Vec3(0, 0, b - a)));  // y = a
  w.mesh.Append(Quad(Vec3(x0, b, a), Vec3(x1 - x0, 0, 0), Vec3(0, 0, b - a)));  // y = b
  w.mesh.Append(Quad(Vec3(x0, a, a), Vec3(0, b - a, 0), Vec3(0, 0, b - a)));    // the cap
  w.bounds = {Vec3(-1, -1, -0.5), Vec3(16, 4, 3.5)};
  w.start = Vec3(2, 1.55, 1.55);
  w.kind = world::GroundTruth::Kind::kOpenShell;
  return w;
}

OpenWorld ByName(const std::string& name) {
  if (name == "drift") return Drift();
  if (name == "open_room") return OpenRoom();
  return OpenTube();
}

/// Writes NAME.ply and NAME.yaml into dir; returns the world file.
std::string WriteWorld(const OpenWorld& w, const std::filesystem::path& dir) {
  world::SaveMeshPly(w.mesh, (dir / (w.name + ".ply")).string());
  std::ofstream f(dir / (w.name + ".yaml"));
  f << "name: " << w.name << "\nmeshes:\n  - {file: " << w.name << ".ply}\n"
    << "start: {x: " << w.start.x() << ", y: " << w.start.y() << ", z: " << w.start.z() << ", yaw: 0}\n"
    << "bounds: {min: [" << w.bounds.min.x() << ", " << w.bounds.min.y() << ", " << w.bounds.min.z() << "], max: ["
    << w.bounds.max.x() << ", " << w.bounds.max.y() << ", " << w.bounds.max.z() << "]}\n";
  return (dir / (w.name + ".yaml")).string();
}

double IntersectionVolume(const Aabb& a, const Aabb& b) {
  return Aabb{a.min.cwiseMax(b.min), a.max.cwiseMin(b.max)}.Volume();
}

class OpenWorldTest : public ::testing::TestWithParam<std::string> {};

TEST_P(OpenWorldTest, LoadsAndItsFreeVolumeIsTheVolumeByConstruction) {
  const OpenWorld ow = ByName(GetParam());
  const auto dir = testing::FreshDir("open_world_gt_" + ow.name);
  const world::World w = world::LoadWorld(WriteWorld(ow, dir));
  const world::EmbreeScene scene(w.mesh);
  if (!ow.solids.empty()) {
    // Closed solids: every edge used by two triangles (the mesh a start check took for a shell).
    const world::EdgeReport e = world::AnalyseEdges(w.mesh);
    EXPECT_EQ(e.open_edges, 0);
    EXPECT_EQ(e.nonmanifold_edges, 0);
  }
  // The volume by construction: the bounds less the solids (their overlaps counted once: only
  // pairs overlap here).
  double solid_volume = 0.0;
  for (size_t i = 0; i < ow.solids.size(); ++i) {
    solid_volume += ow.solids[i].Volume();
    for (size_t j = i + 1; j < ow.solids.size(); ++j) solid_volume -= IntersectionVolume(ow.solids[i], ow.solids[j]);
  }
  const double truth = ow.bounds.Volume() - solid_volume;
  for (double r : {0.25, 0.5}) {
    const world::GroundTruth gt = world::ComputeGroundTruth(w, scene, r);
    EXPECT_EQ(gt.kind(), ow.kind) << r;
    EXPECT_GT(gt.reachable_at_bounds, 0) << r;
    // The bounds lie on multiples of r: the grid is the bounds.
    EXPECT_NEAR(gt.dims.cast<double>().prod() * r * r * r, ow.bounds.Volume(), 1e-9);
    // Brute force: voxel centres outside every solid (and no centre near a face, see the header).
    int64_t outside = 0;
    for (int k = 0; k < gt.dims.z(); ++k)
      for (int j = 0; j < gt.dims.y(); ++j)
        for (int i = 0; i < gt.dims.x(); ++i) {
          const Vec3 c = gt.Centre(i, j, k);
          bool in_solid = false;
          for (const Aabb& s : ow.solids) {
            in_solid = in_solid || s.Contains(c);
            for (int a = 0; a < 3; ++a)
              ASSERT_TRUE(std::abs(c[a] - s.min[a]) > 0.1 * r && std::abs(c[a] - s.max[a]) > 0.1 * r);
          }
          outside += !in_solid;
        }
    EXPECT_EQ(gt.reachable_voxels, outside) << r;
    // Against the true volume: each solid holds between prod floor(L / r) and prod ceil(L / r)
    // centres (an overlap the same way, with the signs swapped).
    double lo = 0.0, hi = 0.0;
    auto centres = [r](const Aabb& b, bool up) {
      double n = 1.0;
      for (int a = 0; a < 3; ++a) {
        const double l = std::max(0.0, b.Size()[a]);  // an empty intersection holds none
        n *= up ? std::ceil(l / r) : std::floor(l / r);
      }
      return n * r * r * r;
    };
    for (size_t i = 0; i < ow.solids.size(); ++i) {
      lo += centres(ow.solids[i], true);
      hi += centres(ow.solids[i], false);
      for (size_t j = i + 1; j < ow.solids.size(); ++j) {
        const Aabb x{ow.solids[i].min.cwiseMax(ow.solids[j].min), ow.solids[i].max.cwiseMin(ow.solids[j].max)};
        lo -= centres(x, false);
        hi -= centres(x, true);
      }
    }
    EXPECT_GE(gt.volume_m3, ow.bounds.Volume() - lo - 1e-9) << r;
    EXPECT_LE(gt.volume_m3, ow.bounds.Volume() - hi + 1e-9) << r;
    EXPECT_NEAR(gt.volume_m3, truth, std::max(lo - solid_volume, solid_volume - hi) + 1e-9) << r;
  }
}

/// Rows of trajectory.csv as (x, y, z).
std::vector<Vec3> ReadTrajectory(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::string line;
  std::getline(in, line);
  std::vector<Vec3> out;
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    std::string f;
    double v[4];
    for (int i = 0; i < 4 && std::getline(ls, f, ','); ++i) v[i] = std::stod(f);
    out.emplace_back(v[1], v[2], v[3]);
  }
  return out;
}

TEST_P(OpenWorldTest, AMissionNeverLeavesTheBounds) {
  const OpenWorld ow = ByName(GetParam());
  for (const char* planner : {"nearest-frontier", "ref-code"}) {
    const auto dir = testing::FreshDir("open_world_fly_" + ow.name + "_" + planner);
    const std::string world_file = WriteWorld(ow, dir);
    std::ofstream(dir / "s.yaml") << "world: " << world_file << "\nseed: 1\n"
                                  << "mission: {duration_s: 90, checkpoints_s: [90], return_home: false}\n"
                                  << "map: {resolution_m: 0.5, insert_range_m: 10}\n"
                                  << "planner: {name: "
                                  << planner
                                  // ref-code with the project's view-limited cleaning and whole-map
                                  // frontier set: with the code's rules (the preset) it finds no
                                  // frontier farther than r = 8 m here and ends at the start, which
                                  // would leave the bounds untested.
                                  << ", ref: {seen_in_fov: true, new_frontiers_beyond_r: false}}\n";
    const LoadedScenario s = LoadScenario((dir / "s.yaml").string());
    RunOptions ro;
    ro.out_dir = dir / "run";
    ro.quiet = true;
    const RunSummary r = RunMission(s, ro);
    EXPECT_EQ(r.collisions, 0) << planner << ": " << r.status_reason;
    const std::vector<Vec3> traj = ReadTrajectory(dir / "run" / "trajectory.csv");
    ASSERT_GT(traj.size(), 100u);
    double travelled = 0.0;
    for (size_t i = 0; i < traj.size(); ++i) {
      EXPECT_TRUE(ow.bounds.Contains(traj[i])) << planner << " row " << i << ": " << traj[i].transpose();
      if (i > 0) travelled += (traj[i] - traj[i - 1]).norm();
    }
    EXPECT_GT(travelled, 5.0) << planner;
    EXPECT_GT(r.explored_volume_m3, 0.2 * ow.bounds.Volume()) << planner;
  }
}

INSTANTIATE_TEST_SUITE_P(BoundsClose, OpenWorldTest, ::testing::Values("drift", "open_room", "open_tube"));

}  // namespace
}  // namespace cb::sim
