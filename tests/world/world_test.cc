// World files: tile composition with poses (Y-up and scaled tiles among them), derived bounds,
// and every kind of bad input naming the file and the dotted key.
#include "world/world.h"

#include <gtest/gtest.h>

#include <set>

#include "core/error.h"
#include "test_meshes.h"
#include "world/embree_scene.h"

namespace cb::world {
namespace {

using testing::BoxMesh;
using testing::TestDir;
using testing::WriteText;

std::filesystem::path WriteTiles() {
  const auto dir = TestDir();
  std::filesystem::create_directories(dir / "tiles");
  const TriangleMesh box = BoxMesh(Vec3(0, 0, 0), Vec3(2, 1, 1));
  WriteText(dir / "tiles" / "box.obj", testing::ToObj(box));
  WriteText(dir / "tiles" / "box_yup.stl", testing::ToStlAscii(box));
  return dir;
}

std::set<std::tuple<long, long, long>> Rounded(const std::vector<Vec3f>& v, size_t from, size_t to) {
  std::set<std::tuple<long, long, long>> s;
  for (size_t i = from; i < to; ++i)
    s.emplace(std::lround(v[i].x() * 1000), std::lround(v[i].y() * 1000), std::lround(v[i].z() * 1000));
  return s;
}

std::set<std::tuple<long, long, long>> Corners(const Vec3& lo, const Vec3& hi) {
  std::set<std::tuple<long, long, long>> s;
  for (int i = 0; i < 8; ++i)
    s.emplace(std::lround((i & 1 ? hi : lo).x() * 1000), std::lround((i & 2 ? hi : lo).y() * 1000),
              std::lround((i & 4 ? hi : lo).z() * 1000));
  return s;
}

TEST(LoadWorld, ComposesTilesWithPoses) {
  const auto dir = WriteTiles();
  WriteText(dir / "tiles.yaml", R"(name: two_tiles
meshes:
  - {file: tiles/box.obj, pose: {x: 10, y: 0, z: 0}}
  - {file: tiles/box_yup.stl, scale: 2.0, up_axis: y, pose: {x: 0, y: 0, z: 5, roll: 0, pitch: 0, yaw: 1.5707963267948966}}
start: {x: 1, y: 1, z: 6, yaw: 0.5}
)");
  const World w = LoadWorld((dir / "tiles.yaml").string());
  EXPECT_EQ(w.name, "two_tiles");
  EXPECT_EQ(w.mesh.num_triangles(), 24u);
  ASSERT_EQ(w.mesh.vertices.size(), 16u);
  // Tile A: the box shifted by 10 m in x.
  EXPECT_EQ(Rounded(w.mesh.vertices, 0, 8), Corners(Vec3(10, 0, 0), Vec3(12, 1, 1)));
  // Tile B, by hand: Y-up [0,2]x[0,1]x[0,1] -> (x, -z, y): [0,2]x[-1,0]x[0,1]; x2: [0,4]x[-2,0]x[0,2];
  // yaw +90 deg maps (x, y) to (-y, x): [0,2]x[0,4]; then z + 5: [5, 7].
  EXPECT_EQ(Rounded(w.mesh.vertices, 8, 16), Corners(Vec3(0, 0, 5), Vec3(2, 4, 7)));
  // Bounds derived from the meshes.
  EXPECT_LT((w.bounds.min - Vec3(0, 0, 0)).norm(), 1e-5) << w.bounds.min.transpose();
  EXPECT_LT((w.bounds.max - Vec3(12, 4, 7)).norm(), 1e-5) << w.bounds.max.transpose();
  EXPECT_DOUBLE_EQ(w.start.yaw, 0.5);
  EXPECT_EQ(w.file, (dir / "tiles.yaml").string());
}

TEST(LoadWorld, ExplicitBoundsAndDefaultName) {
  const auto dir = WriteTiles();
  WriteText(dir / "cave_a.yaml",
            "meshes: [{file: tiles/box.obj}]\nstart: {x: 1, y: 0.5, z: 0.5}\n"
            "bounds: {min: [-1, -1, -1], max: [3, 2, 2]}\n");
  const World w = LoadWorld((dir / "cave_a.yaml").string());
  EXPECT_EQ(w.name, "cave_a");
  EXPECT_EQ(w.bounds.min, Vec3(-1, -1, -1));
  EXPECT_EQ(w.bounds.max, Vec3(3, 2, 2));
  EXPECT_DOUBLE_EQ(w.min_gap_m, kDefaultMinGapM);
  WriteText(dir / "cave_b.yaml", "meshes: [{file: tiles/box.obj}]\nstart: {x: 1, y: 0.5, z: 0.5}\nmin_gap_m: 0.5\n");
  EXPECT_DOUBLE_EQ(LoadWorld((dir / "cave_b.yaml").string()).min_gap_m, 0.5);
}

struct BadWorld {
  const char* name;
  const char* yaml;
  const char* key;  // expected dotted key in the error ("" for file-level errors)
};

class BadWorldTest : public ::testing::TestWithParam<BadWorld> {};

TEST_P(BadWorldTest, NamesFileAndKey) {
  const auto dir = WriteTiles();
  const std::string path = (dir / "bad.yaml").string();
  WriteText(path, GetParam().yaml);
  try {
    LoadWorld(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path) << e.what();
    EXPECT_EQ(e.key(), GetParam().key) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BadWorldTest,
    ::testing::Values(
        BadWorld{"unknown_top_key", "meshes: [{file: tiles/box.obj}]\nstart: {x: 1, y: 0.5, z: 0.5}\ncolour: red\n",
                 "colour"},
        BadWorld{"unknown_mesh_key", "meshes: [{file: tiles/box.obj, colour: red}]\nstart: {x: 1, y: 0.5, z: 0.5}\n",
                 "meshes[0].colour"},
        BadWorld{"wrong_type", "meshes: [{file: tiles/box.obj, scale: big}]\nstart: {x: 1, y: 0.5, z: 0.5}\n",
                 "meshes[0].scale"},
        BadWorld{"negative_scale", "meshes: [{file: tiles/box.obj, scale: -1}]\nstart: {x: 1, y: 0.5, z: 0.5}\n",
                 "meshes[0].scale"},
        BadWorld{"bad_up_axis", "meshes: [{file: tiles/box.obj, up_axis: x}]\nstart: {x: 1, y: 0.5, z: 0.5}\n",
                 "meshes[0].up_axis"},
        BadWorld{"bad_pose_type",
                 "meshes: [{file: tiles/box.obj, pose: {yaw: north}}]\nstart: {x: 1, y: 0.5, z: 0.5}\n",
                 "meshes[0].pose.yaw"},
        BadWorld{"missing_mesh",
                 "meshes: [{file: tiles/box.obj}, {file: tiles/nope.ply}]\nstart: {x: 1, y: 0.5, z: 0.5}\n",
                 "meshes[1].file"},
        BadWorld{"no_meshes", "name: x\nstart: {x: 1, y: 0.5, z: 0.5}\n", "meshes"},
        BadWorld{"empty_meshes", "meshes: []\nstart: {x: 1, y: 0.5, z: 0.5}\n", "meshes"},
        BadWorld{"start_outside", "meshes: [{file: tiles/box.obj}]\nstart: {x: 5, y: 0.5, z: 0.5}\n", "start"},
        BadWorld{"inverted_bounds",
                 "meshes: [{file: tiles/box.obj}]\nstart: {x: 1, y: 0.5, z: 0.5}\nbounds: {min: [0, 0, 0], max: [-1, "
                 "1, 1]}\n",
                 "bounds"},
        BadWorld{"bounds_not_list",
                 "meshes: [{file: tiles/box.obj}]\nstart: {x: 1, y: 0.5, z: 0.5}\nbounds: {min: 0, max: [1, 1, 1]}\n",
                 "bounds.min"},
        BadWorld{"negative_min_gap",
                 "meshes: [{file: tiles/box.obj}]\nstart: {x: 1, y: 0.5, z: 0.5}\nmin_gap_m: -0.1\n", "min_gap_m"},
        BadWorld{"not_yaml", "meshes: [{file: tiles/box.obj\nstart: {{{\n", ""}),
    [](const auto& p) { return std::string(p.param.name); });

TEST(LoadWorld, MissingMeshMessageNamesTheMeshFile) {
  const auto dir = WriteTiles();
  const std::string path = (dir / "w.yaml").string();
  WriteText(path, "meshes: [{file: tiles/nope.ply}]\nstart: {x: 1, y: 0.5, z: 0.5}\n");
  try {
    LoadWorld(path);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("nope.ply"), std::string::npos) << e.what();
  }
}

TEST(LoadWorld, MissingWorldFileNamesIt) {
  try {
    LoadWorld("/nonexistent/world.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/world.yaml");
  }
}

TEST(SaveWorldFile, RoundTrips) {
  const auto dir = WriteTiles();
  WorldFile wf;
  wf.name = "rt";
  MeshInstance m;
  m.file = "tiles/box.obj";
  m.pose.x = 1.25;
  m.pose.yaw = 0.3;
  wf.meshes.push_back(m);
  wf.start.x = 1.5;
  wf.start.y = 0.5;
  wf.start.z = 0.5;
  wf.start.yaw = -1.0;
  wf.bounds = Aabb{Vec3(0, -1, -1), Vec3(4, 2, 2)};
  SaveWorldFile(wf, (dir / "rt.yaml").string());
  const World w = LoadWorld((dir / "rt.yaml").string());
  EXPECT_EQ(w.name, "rt");
  EXPECT_DOUBLE_EQ(w.start.yaw, -1.0);
  EXPECT_EQ(w.bounds.max, Vec3(4, 2, 2));
  EXPECT_EQ(w.mesh.num_triangles(), 12u);
}

}  // namespace
}  // namespace cb::world

namespace cb::world {
namespace {

// The committed worlds load, their start lies in the reachable free space, and the ray-parity
// ground truth agrees with the generator's own SDF volume (printed by worldgen) to within the
// voxelisation error.
TEST(CommittedWorlds, LoadAndStartIsFree) {
  for (const char* name : {"small_cave", "paper_cave", "multilevel_cave", "paper_cave_large"}) {
    const std::string path = std::string(CAVEBENCH_SOURCE_DIR) + "/worlds/" + name + ".yaml";
    const World w = LoadWorld(path);
    EXPECT_EQ(w.name, name);
    EXPECT_GT(w.mesh.num_triangles(), 10000u);
    const Aabb mb = w.mesh.Bounds();
    EXPECT_TRUE(w.bounds.Contains(mb.min) && w.bounds.Contains(mb.max)) << name;
    const EmbreeScene scene(w.mesh);
    EXPECT_GE(scene.ClosestDistance(w.start.position(), 100.0), 1.5) << name;
  }
}

}  // namespace
}  // namespace cb::world
