// Loaders: each format with a box of known geometry, Y-up conversion, scale, PLY round trip, errors.
#include "world/mesh_io.h"

#include <gtest/gtest.h>

#include "core/atomic_file.h"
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
  ExpectBox(LoadMesh(path.string(), o), Vec3(kLo.x(), -kHi.z(), kLo.y()), Vec3(kHi.x(), -kLo.z(), kHi.y()), kVolume);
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
  WriteText(dir / "trunc.ply",
            "ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty float x\n"
            "property float y\nproperty float z\nelement face 10\n"
            "property list uchar int vertex_indices\nend_header\n\x01\x02");
  WriteText(dir / "bad.dae", "<COLLADA><library_geometries><geometry>");
  WriteText(dir / "noise.stl", "this is not a mesh at all");
  WriteText(dir / "empty.obj", "# no faces\nv 0 0 0\nv 1 0 0\n");
  // Faces referencing vertices that do not exist (assimp passes these through for PLY).
  WriteText(dir / "index.ply",
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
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

namespace cb::world {
namespace {

std::string ToStlBinary(const TriangleMesh& m) {
  std::string out(80, ' ');
  const uint32_t n = static_cast<uint32_t>(m.triangles.size());
  out.append(reinterpret_cast<const char*>(&n), 4);
  for (const auto& t : m.triangles) {
    const float normal[3] = {0, 0, 0};
    out.append(reinterpret_cast<const char*>(normal), 12);
    for (int k = 0; k < 3; ++k) {
      const float v[3] = {m.vertices[t[k]].x(), m.vertices[t[k]].y(), m.vertices[t[k]].z()};
      out.append(reinterpret_cast<const char*>(v), 12);
    }
    out.append(2, '\0');
  }
  return out;
}

// A file cut short must not load as the part that is there. The oracle is the cut itself: every
// proper prefix of a valid file is refused, naming the file, except (for OBJ, which has no counts
// and no end marker) a prefix that ends exactly at a line end, which is a complete smaller file.
TEST(LoadMeshErrors, EveryTruncationOfEveryFormatIsRefused) {
  const auto dir = TestDir();
  const TriangleMesh box = BoxMesh(kLo, kHi);
  SaveMeshPly(box, (dir / "full_binary.ply").string());
  struct Case {
    std::string ext, text;
    bool line_ends_are_complete;
  };
  const std::vector<Case> cases = {{"obj", testing::ToObj(box), true},
                                   {"ply", testing::ToPlyAscii(box), false},
                                   {"ply", ReadFile(dir / "full_binary.ply"), false},
                                   {"stl", testing::ToStlAscii(box), false},
                                   {"stl", ToStlBinary(box), false},
                                   {"dae", DaeZ(box), false}};
  for (size_t c = 0; c < cases.size(); ++c) {
    const Case& k = cases[c];
    const auto full = dir / ("full" + std::to_string(c) + "." + k.ext);
    WriteText(full, k.text);
    ExpectBox(LoadMesh(full.string()), kLo, kHi, kVolume);  // the whole file loads
    // The closing tag's trailing newline is whitespace: a cut there loses nothing.
    size_t end = k.text.size();
    while (end > 0 && (k.text[end - 1] == '\n' || k.text[end - 1] == ' ') && k.ext != "ply" && k.ext != "obj") --end;
    if (k.ext == "stl" && k.text.compare(0, 5, "solid") != 0) end = k.text.size();  // binary
    // ASCII STL: the name after the closing endsolid is optional, so a cut inside it is whole.
    if (k.ext == "stl" && k.text.compare(0, 5, "solid") == 0) end = k.text.rfind("endsolid") + 8;
    size_t refused = 0;
    // Every cut near the end (where a cut leaves the most of the file), every fifth before it
    // (each cut is an assimp import).
    for (size_t len = 1; len < end; len += (len + 64 < end ? 5 : 1)) {
      if (k.line_ends_are_complete && k.text[len - 1] == '\n') continue;
      const auto cut = dir / ("cut" + std::to_string(c) + "." + k.ext);
      WriteText(cut, k.text.substr(0, len));
      try {
        LoadMesh(cut.string());
        ADD_FAILURE() << k.ext << " case " << c << ": a cut to " << len << " of " << k.text.size() << " bytes loaded";
        break;
      } catch (const InputError& e) {
        EXPECT_EQ(e.file(), cut.string());
        ++refused;
      }
    }
    EXPECT_GT(refused, 50u) << k.ext;
  }
}

}  // namespace
}  // namespace cb::world
