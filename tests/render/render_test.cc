// Off-screen rendering: images are not blank, the trajectory lands where the camera matrices put
// it (projected here by hand, not through Camera::Project), the ceiling cut removes what is above
// it, and the same input renders the same pixels.
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include "core/error.h"
#include "render/image.h"
#include "render/renderer.h"
#include "render/run_data.h"
#include "world/world.h"

namespace cb::render {
namespace {

namespace fs = std::filesystem;

const world::World& SmallCave() {
  static const world::World w = world::LoadWorld(CAVEBENCH_SOURCE_DIR "/worlds/small_cave.yaml");
  return w;
}

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::path(CAVEBENCH_BINARY_DIR) / "test_tmp" / "render" / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

RenderOptions Small() {
  RenderOptions o;
  o.width_px = 320;
  o.height_px = 240;
  return o;
}

// A path from the start along the tunnel's rough direction, with times.
Scene PathScene() {
  const Vec3 s = SmallCave().start.position();
  Scene scene;
  for (int i = 0; i <= 40; ++i) {
    const double a = i / 40.0;
    scene.trajectory.push_back(s + Vec3(8.0 * a, -6.0 * a, 0.5 * std::sin(6.0 * a)));
    scene.times_s.push_back(0.5 * i);
  }
  scene.has_start = true;
  scene.start = s;
  return scene;
}

// The projection written out by hand from the camera's matrices: clip = P V p, ndc = clip / w,
// column = (x + 1) / 2 W, row from the top = (1 - y) / 2 H.
Eigen::Vector2d ProjectByHand(const Camera& cam, const Vec3& p) {
  Eigen::Vector4d ph(p.x(), p.y(), p.z(), 1.0);
  Eigen::Vector4d clip = cam.projection * (cam.view * ph);
  const double x = clip.x() / clip.w(), y = clip.y() / clip.w();
  return {(x + 1.0) / 2.0 * cam.width_px, (1.0 - y) / 2.0 * cam.height_px};
}

bool Differs(const Image& a, const Image& b, int x, int y) {
  const uint8_t* pa = a.at(x, y);
  const uint8_t* pb = b.at(x, y);
  return pa[0] != pb[0] || pa[1] != pb[1] || pa[2] != pb[2];
}

// Is any pixel within `r` of (x, y) different between a and b?
bool DiffersNear(const Image& a, const Image& b, const Eigen::Vector2d& px, int r) {
  const int cx = static_cast<int>(std::floor(px.x())), cy = static_cast<int>(std::floor(px.y()));
  for (int y = cy - r; y <= cy + r; ++y)
    for (int x = cx - r; x <= cx + r; ++x)
      if (x >= 0 && y >= 0 && x < a.width && y < a.height && Differs(a, b, x, y)) return true;
  return false;
}

double DistanceToPolyline(const Eigen::Vector2d& q, const std::vector<Eigen::Vector2d>& line) {
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i + 1 < line.size(); ++i) {
    const Eigen::Vector2d d = line[i + 1] - line[i];
    const double t = d.squaredNorm() > 0 ? std::clamp((q - line[i]).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
    best = std::min(best, (line[i] + t * d - q).norm());
  }
  return best;
}

TEST(Image, PngRoundTripAndTile) {
  Image im(7, 5, 0x102030ffu);
  im.at(3, 2)[0] = 250;
  const fs::path d = TempDir("png");
  WritePng(im, (d / "a.png").string());
  EXPECT_EQ(ReadPng((d / "a.png").string()), im);
  const Image t = Tile({im, im, im}, 2, 3);
  EXPECT_EQ(t.width, 7 * 2 + 3);
  EXPECT_EQ(t.height, 5 * 2 + 3);
  EXPECT_EQ(t.at(10 + 3, 2)[0], 250);  // second image's marked pixel
  EXPECT_THROW(ReadPng((d / "missing.png").string()), InputError);
}

class RenderTest : public ::testing::TestWithParam<View> {};

TEST_P(RenderTest, NotBlankAndTrajectoryWhereTheProjectionPutsIt) {
  Renderer r;
  r.SetWorld(SmallCave());
  const Scene scene = PathScene();
  RenderOptions o = Small();
  o.show_markers = false;
  RenderOptions no_path = o;
  no_path.show_trajectory = false;
  const Image with = r.Render(scene, GetParam(), o);
  const Camera cam = r.last_camera();
  const Image without = r.Render(scene, GetParam(), no_path);
  ASSERT_EQ(with.width, 320);
  ASSERT_EQ(with.height, 240);

  // Not blank: the cave covers a fair part of the image with several shades.
  std::set<uint32_t> colours;
  int non_background = 0;
  for (int y = 0; y < without.height; ++y)
    for (int x = 0; x < without.width; ++x) {
      const uint8_t* p = without.at(x, y);
      colours.insert(p[0] << 16 | p[1] << 8 | p[2]);
      if (p[0] != 255 || p[1] != 255 || p[2] != 255) ++non_background;
    }
  EXPECT_GT(non_background, without.width * without.height / 20);
  EXPECT_GT(colours.size(), 10u);

  // Every trajectory point changes a pixel within 1 px of where the matrices project it ...
  std::vector<Eigen::Vector2d> projected;
  for (const Vec3& p : scene.trajectory) {
    projected.push_back(ProjectByHand(cam, p));
    ASSERT_GT(projected.back().x(), 0);
    ASSERT_LT(projected.back().x(), cam.width_px);
    EXPECT_TRUE(DiffersNear(with, without, projected.back(), 1))
        << "no trajectory pixel near " << projected.back().transpose();
  }
  // ... and nothing changes farther from the projected polyline than the outlined line's reach.
  const double reach = (o.line_width_px + 2.0) / 2.0 + 1.5;
  int changed = 0;
  for (int y = 0; y < with.height; ++y)
    for (int x = 0; x < with.width; ++x) {
      if (!Differs(with, without, x, y)) continue;
      ++changed;
      EXPECT_LE(DistanceToPolyline({x + 0.5, y + 0.5}, projected), reach) << x << "," << y;
    }
  EXPECT_GT(changed, 40);
  // The line's colour at the start is the ramp's blue end: some pixel near the first point is
  // mostly blue.
  const Eigen::Vector2d p0 = projected.front();
  bool blue = false;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      const uint8_t* c = with.at(static_cast<int>(p0.x()) + dx, static_cast<int>(p0.y()) + dy);
      blue |= c[2] > 200 && c[0] < 120;
    }
  EXPECT_TRUE(blue);
}

TEST_P(RenderTest, IdenticalInputRendersIdenticalImage) {
  const Scene scene = PathScene();
  Renderer a;
  a.SetWorld(SmallCave());
  const Image first = a.Render(scene, GetParam(), Small());
  const Image again = a.Render(scene, GetParam(), Small());
  Renderer b;  // a fresh context, the mesh uploaded again
  b.SetWorld(SmallCave());
  const Image fresh = b.Render(scene, GetParam(), Small());
  EXPECT_TRUE(first == again);
  EXPECT_TRUE(first == fresh);
}

std::string ViewTestName(const ::testing::TestParamInfo<View>& p) { return ViewName(p.param); }
INSTANTIATE_TEST_SUITE_P(Views, RenderTest, ::testing::Values(View::kTop, View::kPerspective), ViewTestName);

TEST(Render, VoxelsBelowTheCutAreDrawnAndAboveItAreNot) {
  Renderer r;
  r.SetWorld(SmallCave());
  Scene scene = PathScene();
  scene.cut_z_m = 8.0;
  RenderOptions o = Small();
  o.show_trajectory = false;
  o.show_markers = false;
  o.show_mesh = false;  // the cave's floor could hide a voxel placed inside the rock
  const Image empty = r.Render(scene, View::kTop, o);
  const Camera cam = r.last_camera();
  octomap::OcTree tree(0.5);
  tree.updateNode(octomap::point3d(20.1f, 10.1f, 6.1f), true);  // below the cut
  tree.updateNode(octomap::point3d(30.1f, 20.1f, 9.1f), true);  // above it
  scene.occupied = OccupiedVoxels(tree);
  ASSERT_EQ(scene.occupied.size(), 2u);
  if (scene.occupied[0].centre.z() > scene.occupied[1].centre.z()) std::swap(scene.occupied[0], scene.occupied[1]);
  const Vec3 lo = scene.occupied[0].centre, hi = scene.occupied[1].centre;
  ASSERT_LT(lo.z(), 8.0);
  ASSERT_GT(hi.z() - 0.25, 8.0);
  const Image with = r.Render(scene, View::kTop, o);
  EXPECT_TRUE(DiffersNear(with, empty, ProjectByHand(cam, lo), 0));
  EXPECT_FALSE(DiffersNear(with, empty, ProjectByHand(cam, hi), 2));
  // Without the cut, the high voxel is drawn too.
  o.cut_ceiling = false;
  const Image uncut_empty = r.Render(Scene{}, View::kTop, o);
  const Image uncut = r.Render(scene, View::kTop, o);
  EXPECT_TRUE(DiffersNear(uncut, uncut_empty, ProjectByHand(cam, hi), 0));
}

TEST(Render, SnapshotWritesTheSameImageAsRender) {
  const fs::path d = TempDir("snapshot");
  const Scene scene = PathScene();
  RenderOptions o = Small();
  o.view = "both";
  RenderSnapshot(SmallCave(), nullptr, scene.trajectory, scene.times_s, {}, o, (d / "s.png").string());
  const Image png = ReadPng((d / "s.png").string());
  EXPECT_EQ(png.width, 2 * 320 + 4);
  EXPECT_EQ(png.height, 240);
  Renderer r;
  r.SetWorld(SmallCave());
  EXPECT_TRUE(png == r.RenderViews(scene, o));
}

TEST(RunData, BadInputIsAnInputErrorNamingTheFile) {
  EXPECT_THROW(LoadRunData("/nonexistent/run"), InputError);
  const fs::path d = TempDir("rundata");
  {
    std::ofstream(d / "summary.json") << "{\"planner\": \"x\", \"world_file\": \"" << CAVEBENCH_SOURCE_DIR
                                      << "/worlds/small_cave.yaml\"}";
    std::ofstream(d / "trajectory.csv") << "t_s,x,y,z\n0,1,2,3\n0.1,1,2,oops\n";
  }
  try {
    LoadRunData(d);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("trajectory.csv"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("line 3"), std::string::npos) << e.what();
  }
  std::ofstream(d / "trajectory.csv") << "t_s,x,y,z\n0,1,2,3\n1,1,2,4\n2,1,2,5\n";
  const RunData run = LoadRunData(d, 1.0);
  EXPECT_EQ(run.trajectory.size(), 2u);
  EXPECT_EQ(run.end_s, 2.0);
  EXPECT_EQ(run.map, nullptr);
  std::ofstream(d / "summary.json") << "{not json";
  EXPECT_THROW(LoadRunData(d), InputError);
}

}  // namespace
}  // namespace cb::render
