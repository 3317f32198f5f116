// Loaders: each format with a box of known geometry, Y-up conversion, scale, PLY round trip, errors.
#include "world/mesh_io.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "test_meshes.h"

namespace cb::world {
namespace {

using testing::BoxMesh;
using testing::TestDir;
using testing::WriteText;

const Vec3 kLo(0.5, 1.0, -1.0), kHi(1.5, 3.0, 2.0);  // 1 x 2 x 3 m: axes distinguishable
constexpr double kVolume = 6.0;

void ExpectBox(const TriangleMesh& m, const Vec3& lo, const Vec3& hi, double volume) {
  EXPECT_EQ(m.num_triangles(), 12u);
  EXPECT_EQ(m.vertices.size(), 8u);  // identical vertices joined (STL repeats them per facet)
  const Aabb b = m.Bounds();
  EXPECT_TRUE(b.min.isApprox(lo, 1e-6)) << b.min.transpose();
  EXPECT_TRUE(b.max.isApprox(hi, 1e-6)) << b.max.transpose();
  EXPECT_NEAR(SignedVolume(m), volume, 1e-5);  // triangles intact and outward-wound
}

struct FormatCase {
  const char* ext;
  std::string (*write)(const TriangleMesh&);
};

std::string DaeZ(const TriangleMesh& m) { return testing::ToDae(m, "Z_UP"); }

class LoaderTest : public ::testing::TestWithParam<FormatCase> {};

TEST_P(LoaderTest, LoadsBoxWithKnownGeometry) {
  const auto dir = TestDir();
  const auto path = dir / (std::string("box.") + GetParam().ext);
  WriteText(path, GetParam().write(BoxMesh(kLo, kHi)));
  ExpectBox(LoadMesh(path.string()), kLo, kHi, kVolume);
}

TEST_P(LoaderTest, ScaleMultipliesCoordinates) {
  const auto dir = TestDir();
  const auto path = dir / (std::string("box.") + GetParam().ext);
  WriteText(path, GetParam().write(BoxMesh(kLo, kHi)));
  MeshLoadOptions o;
  o.scale = 2.5;
  ExpectBox(LoadMesh(path.string(), o), 2.5 * kLo, 2.5 * kHi, kVolume * 2.5 * 2.5 * 2.5);
}

TEST_P(LoaderTest, YUpFileLoadsZUp) {
  // A Y-up point (x, y, z) is (x, -z, y) in the Z-up world: the box's 2 m (y) side becomes its
  // height and its 3 m (z) side runs along -y.
  const auto dir = TestDir();
  const auto path = dir / (std::string("box_yup.") + GetParam().ext);
  WriteText(path, GetParam().write(BoxMesh(kLo, kHi)));
  MeshLoadOptions o;
  o.up_axis = "y";
  ExpectBox(LoadMesh(path.string(), o), Vec3(kLo.x(), -kHi.z(), kLo.y()), Vec3(kHi.x(), -kLo.z(), kHi.y()),
            kVolume);
}

INSTANTIATE_TEST_SUITE_P(Formats, LoaderTest,
                         ::testing::Values(FormatCase{"obj", testing::ToObj}, FormatCase{"ply", testing::ToPlyAscii},
                                           FormatCase{"stl", testing::ToStlAscii}, FormatCase{"dae", DaeZ}),
                         [](const auto& p) { return std::string(p.param.ext); });

TEST(LoaderTest, DaeUpAxisTagIsIgnored) {
  // The file says Y_UP; only MeshLoadOptions::up_axis decides, so with "z" the raw coordinates stay.
  const auto dir = TestDir();
  WriteText(dir / "box.dae", testing::ToDae(BoxMesh(kLo, kHi), "Y_UP"));
  ExpectBox(LoadMesh((dir / "box.dae").string()), kLo, kHi, kVolume);
}

TEST(SaveMeshPly, BinaryRoundTripIsExact) {
  const auto dir = TestDir();
  const TriangleMesh sphere = testing::IcoSphere(Vec3(1, 2, 3), 2.0, 2);
  SaveMeshPly(sphere, (dir / "s.ply").string());
  const TriangleMesh back = LoadMesh((dir / "s.ply").string());
  ASSERT_EQ(back.vertices.size(), sphere.vertices.size());
  ASSERT_EQ(back.triangles.size(), sphere.triangles.size());
  for (size_t i = 0; i < back.vertices.size(); ++i) EXPECT_EQ(back.vertices[i], sphere.vertices[i]);
  for (size_t i = 0; i < back.triangles.size(); ++i) EXPECT_EQ(back.triangles[i], sphere.triangles[i]);
}

TEST(LoadMeshErrors, MissingFileNamesIt) {
  try {
    LoadMesh("/nonexistent/dir/cave.ply");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/dir/cave.ply");
    EXPECT_NE(std::string(e.what()).find("not found"), std::string::npos);
  }
}

TEST(LoadMeshErrors, MalformedFilesNameThemAndWrapAssimp) {
  const auto dir = TestDir();
  // A PLY header promising more data than there is, an STL with a broken facet, a DAE that is not XML.
  WriteText(dir / "trunc.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty float x\n"
                               "property float y\nproperty float z\nelement face 10\n"
                               "property list uchar int vertex_indices\nend_header\n\x01\x02");
  WriteText(dir / "bad.dae", "<COLLADA><library_geometries><geometry>");
  WriteText(dir / "noise.stl", "this is not a mesh at all");
  WriteText(dir / "empty.obj", "# no faces\nv 0 0 0\nv 1 0 0\n");
  // Faces referencing vertices that do not exist (assimp passes these through for PLY).
  WriteText(dir / "index.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                               "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                               "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n");
  WriteText(dir / "index.obj", "v 0 0 0\nv 1 0 0\nf 1 2 9\n");
  for (const char* name : {"trunc.ply", "bad.dae", "noise.stl", "empty.obj", "index.ply", "index.obj"}) {
    const std::string path = (dir / name).string();
    try {
      LoadMesh(path);
      ADD_FAILURE() << name << ": expected InputError";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), path) << e.what();
      EXPECT_FALSE(e.message().empty());
    }
  }
}

TEST(LoadMeshErrors, DaeIndexListWithANonIntegerIsRefusedNotParsedForever) {
  // Assimp 5.2 loops without end on a <p> holding anything but integers and whitespace (fuzz
  // finding); the loader refuses it first, naming the file, the element and the character.
  const auto dir = TestDir();
  std::string dae = testing::ToDae(BoxMesh(kLo, kHi), "Z_UP");
  const size_t p = dae.find("<p>");
  ASSERT_NE(p, std::string::npos);
  dae[dae.find(' ', p)] = 'R';  // "0 1 2" -> "0R1 2"
  const std::string path = (dir / "stray_letter.dae").string();
  WriteText(path, dae);
  try {
    LoadMesh(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_NE(e.message().find("<p>"), std::string::npos) << e.message();
    EXPECT_NE(e.message().find("'R'"), std::string::npos) << e.message();
  }
}

TEST(LoaderTest, DaeIndexListMayUseAnyXmlWhitespaceAndParamsAreNotIndexLists) {
  // The check above looks at <p> only (not <param>, <polylist>...), and newlines, tabs and CRs
  // between indices are valid COLLADA: the box still loads whole.
  const auto dir = TestDir();
  std::string dae = testing::ToDae(BoxMesh(kLo, kHi), "Z_UP");
  const size_t p = dae.find("<p>"), end = dae.find("</p>");
  ASSERT_NE(p, std::string::npos);
  const char ws[] = {'\n', '\t', '\r'};
  int k = 0;
  for (size_t i = p; i < end; ++i)
    if (dae[i] == ' ') dae[i] = ws[k++ % 3];
  WriteText(dir / "ws.dae", dae);
  ExpectBox(LoadMesh((dir / "ws.dae").string()), kLo, kHi, kVolume);
}

TEST(LoadMeshErrors, BadOptionsAreRejected) {
  const auto dir = TestDir();
  WriteText(dir / "box.obj", testing::ToObj(BoxMesh(kLo, kHi)));
  MeshLoadOptions o;
  o.up_axis = "x";
  EXPECT_THROW(LoadMesh((dir / "box.obj").string(), o), InputError);
  o = {};
  o.scale = 0;
  EXPECT_THROW(LoadMesh((dir / "box.obj").string(), o), InputError);
}

}  // namespace
}  // namespace cb::world
