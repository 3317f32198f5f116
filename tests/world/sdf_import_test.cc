// SDF import: poses composed through nested models, links and collisions against transforms worked
// out by hand, <state> replacing <model><pose>, <include> name and pose, mesh scale, primitives,
// what is skipped, a missing model and malformed input (the error names the file and the line).
#include "world/sdf_import.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "core/error.h"
#include "test_meshes.h"
#include "world/mesh_io.h"
#include "world/world.h"

namespace cb::world {
namespace {

namespace fs = std::filesystem;
using testing::BoxMesh;
using testing::TestDir;
using testing::ToObj;
using testing::WriteText;

const std::string kHalfPiText = "1.5707963267948966";

std::string Sdf(const std::string& world_body) {
  return "<?xml version='1.0'?>\n<sdf version='1.6'>\n<world name='w'>\n" + world_body + "</world>\n</sdf>\n";
}

std::string MeshLink(const std::string& uri, const std::string& link_pose = "", const std::string& coll_pose = "",
                     const std::string& scale = "") {
  return "<link name='link'>" + (link_pose.empty() ? "" : "<pose>" + link_pose + "</pose>") + "<collision name='c'>" +
         (coll_pose.empty() ? "" : "<pose>" + coll_pose + "</pose>") + "<geometry><mesh><uri>" + uri + "</uri>" +
         (scale.empty() ? "" : "<scale>" + scale + "</scale>") + "</mesh></geometry></collision></link>";
}

// Every vertex of `got` is one of `want` (within tol) and every one of `want` is among `got`'s.
void ExpectSameVertexSet(const TriangleMesh& got, const std::vector<Vec3>& want, double tol = 1e-5) {
  for (const auto& v : got.vertices) {
    bool found = false;
    for (const auto& w : want) found = found || (v.cast<double>() - w).norm() < tol;
    EXPECT_TRUE(found) << v.transpose();
  }
  for (const auto& w : want) {
    bool found = false;
    for (const auto& v : got.vertices) found = found || (v.cast<double>() - w).norm() < tol;
    EXPECT_TRUE(found) << w.transpose();
  }
}

std::vector<Vec3> Corners(const Vec3& lo, const Vec3& hi) {
  std::vector<Vec3> c;
  for (int i = 0; i < 8; ++i) c.emplace_back((i & 1 ? hi : lo).x(), (i & 2 ? hi : lo).y(), (i & 4 ? hi : lo).z());
  return c;
}

TEST(SdfImport, NestedPosesComposeWorldModelLinkCollision) {
  const fs::path dir = TestDir();
  const Vec3 lo(0, 0, 0), hi(1, 2, 3);  // asymmetric: its placed corners identify the transform
  WriteText(dir / "box.obj", ToObj(BoxMesh(lo, hi)));
  // A at (1 2 3) yawed 90 deg; B inside A at (1 0 0); link at (0 0 1) rolled 90 deg; collision at (0 1 0).
  WriteText(dir / "w.sdf",
            Sdf("<model name='A'><pose>1 2 3 0 0 " + kHalfPiText + "</pose><model name='B'><pose>1 0 0 0 0 0</pose>" +
                MeshLink("box.obj", "0 0 1 " + kHalfPiText + " 0 0", "0 1 0 0 0 0") + "</model></model>"));
  const SdfWorld w = ParseSdfWorld((dir / "w.sdf").string(), {});
  ASSERT_EQ(w.geometries.size(), 1u);
  EXPECT_EQ(w.geometries[0].model, "A::B");
  // By hand: the collision origin is L*(0,1,0) = (0,0,1) + Rx(90)(0,1,0) = (0,0,2); B adds (1,0,0):
  // (1,0,2); A: Rz(90)(1,0,2) + (1,2,3) = (1,3,5). Axes: x -> Rz Rx x = (0,1,0), y -> (0,0,1),
  // z -> Rz(0,-1,0) = (1,0,0).
  const Iso3& T = w.geometries[0].T_world_geometry;
  EXPECT_LT((T.translation() - Vec3(1, 3, 5)).norm(), 1e-6);
  EXPECT_LT((T.linear().col(0) - Vec3(0, 1, 0)).norm(), 1e-6);
  EXPECT_LT((T.linear().col(1) - Vec3(0, 0, 1)).norm(), 1e-6);
  EXPECT_LT((T.linear().col(2) - Vec3(1, 0, 0)).norm(), 1e-6);

  // The written world file places the copied mesh the same way: corner (x, y, z) lands at
  // (1,3,5) + x (0,1,0) + y (0,0,1) + z (1,0,0).
  WriteImportedWorld(w, (dir / "out" / "cave.yaml").string(), nullptr, "test");
  const World loaded = LoadWorld((dir / "out" / "cave.yaml").string());
  std::vector<Vec3> want;
  for (const Vec3& c : Corners(lo, hi)) want.push_back(Vec3(1 + c.z(), 3 + c.x(), 5 + c.y()));
  ExpectSameVertexSet(loaded.mesh, want);
  EXPECT_TRUE(fs::is_regular_file(dir / "out" / "cave" / "A" / "box.obj"));
  // The start defaults to the bounds' centre, inside them.
  EXPECT_TRUE(loaded.bounds.Contains(loaded.start.position()));
}

TEST(SdfImport, StatePoseReplacesModelPose) {
  const fs::path dir = TestDir();
  WriteText(dir / "box.obj", ToObj(BoxMesh(Vec3(0, 0, 0), Vec3(1, 1, 1))));
  // The model's own pose says (10 0 0); the state (written after the model, as Gazebo saves it)
  // says (-3 4 2.5) yawed 90 deg; the link keeps its own offset (0 0 1) relative to the model.
  WriteText(dir / "w.sdf", Sdf("<model name='m'><pose>10 0 0 0 0 0</pose>" + MeshLink("box.obj", "0 0 1 0 0 0") +
                               "</model>" + "<model name='n'><pose>0 0 7 0 0 0</pose>" + MeshLink("box.obj") +
                               "</model>" + "<state world_name='w'><model name='m'><pose>-3 4 2.5 0 0 " + kHalfPiText +
                               "</pose><link name='link'><pose>99 99 99 0 0 0</pose></link></model></state>"));
  const SdfWorld w = ParseSdfWorld((dir / "w.sdf").string(), {});
  ASSERT_EQ(w.geometries.size(), 2u);
  EXPECT_LT((w.geometries[0].T_world_geometry.translation() - Vec3(-3, 4, 3.5)).norm(), 1e-9);
  EXPECT_LT((w.geometries[0].T_world_geometry.linear().col(0) - Vec3(0, 1, 0)).norm(), 1e-9);
  // A model without a state entry keeps its own pose.
  EXPECT_LT((w.geometries[1].T_world_geometry.translation() - Vec3(0, 0, 7)).norm(), 1e-12);
}

TEST(SdfImport, IncludeResolvesModelPathNameAndPoseAndPrefersCollision) {
  const fs::path dir = TestDir();
  fs::create_directories(dir / "models" / "tile" / "meshes");
  fs::create_directories(dir / "other");
  WriteText(dir / "models" / "tile" / "meshes" / "t.obj", ToObj(BoxMesh(Vec3(0, 0, 0), Vec3(2, 1, 1))));
  WriteText(dir / "models" / "tile" / "model.sdf",
            "<sdf version='1.6'><model name='tile'><pose>5 5 5 0 0 0</pose><link name='link'>"
            "<visual name='v'><geometry><mesh><uri>model://tile/meshes/visual_only.obj</uri></mesh></geometry></visual>"
            "<collision name='c'><geometry><mesh><uri>model://tile/meshes/t.obj</uri></mesh></geometry></collision>"
            "</link></model></sdf>");
  WriteText(dir / "w.sdf", Sdf("<include><uri>model://tile</uri><name>tile_a</name><pose>0 0 1 0 0 0</pose></include>"
                               "<include><uri>model://tile</uri></include>"));
  SdfImportOptions opt;
  opt.model_paths = {(dir / "other").string(), (dir / "models").string()};
  const SdfWorld w = ParseSdfWorld((dir / "w.sdf").string(), opt);
  ASSERT_EQ(w.geometries.size(), 2u);
  EXPECT_EQ(w.geometries[0].model, "tile_a");
  EXPECT_EQ(w.geometries[0].element, "collision 'c'");
  EXPECT_EQ(fs::path(w.geometries[0].mesh_file).filename(), "t.obj");
  // <include><pose> replaces the model's own pose; without it the model's pose holds.
  EXPECT_LT((w.geometries[0].T_world_geometry.translation() - Vec3(0, 0, 1)).norm(), 1e-12);
  EXPECT_EQ(w.geometries[1].model, "tile");
  EXPECT_LT((w.geometries[1].T_world_geometry.translation() - Vec3(5, 5, 5)).norm(), 1e-12);
  // Two instances of one mesh: one copy.
  const SdfWriteReport r = WriteImportedWorld(w, (dir / "out.yaml").string(), nullptr, "");
  EXPECT_EQ(r.files.size(), 1u);
  EXPECT_EQ(r.world.meshes[0].file, r.world.meshes[1].file);
}

TEST(SdfImport, MeshScaleUniformAndNonUniform) {
  const fs::path dir = TestDir();
  WriteText(dir / "box.obj", ToObj(BoxMesh(Vec3(0, 0, 0), Vec3(100, 200, 300))));
  WriteText(dir / "w.sdf", Sdf("<model name='u'>" + MeshLink("box.obj", "", "", "0.01 0.01 0.01") + "</model>"));
  const SdfWorld w = ParseSdfWorld((dir / "w.sdf").string(), {});
  ASSERT_EQ(w.geometries.size(), 1u);
  EXPECT_EQ(w.geometries[0].scale, Vec3::Constant(0.01));
  const SdfWriteReport r = WriteImportedWorld(w, (dir / "u.yaml").string(), nullptr, "");
  EXPECT_DOUBLE_EQ(r.world.meshes[0].load.scale, 0.01);
  const World u = LoadWorld((dir / "u.yaml").string());
  ExpectSameVertexSet(u.mesh, Corners(Vec3(0, 0, 0), Vec3(1, 2, 3)));

  // Non-uniform and mirrored: baked into a PLY.
  WriteText(dir / "n.sdf", Sdf("<model name='n'>" + MeshLink("box.obj", "", "", "0.01 -0.02 0.5") + "</model>"));
  const SdfWorld n = ParseSdfWorld((dir / "n.sdf").string(), {});
  const SdfWriteReport rn = WriteImportedWorld(n, (dir / "n.yaml").string(), nullptr, "");
  EXPECT_EQ(fs::path(rn.world.meshes[0].file).extension(), ".ply");
  const World nw = LoadWorld((dir / "n.yaml").string());
  ExpectSameVertexSet(nw.mesh, Corners(Vec3(0, -4, 0), Vec3(1, 0, 150)));
  // Mirroring flips the winding back: the closed box keeps its outward orientation.
  EXPECT_NEAR(SignedVolume(nw.mesh), 1 * 4 * 150, 1e-3);
}

TEST(SdfImport, PrimitivesAreMeshed) {
  const fs::path dir = TestDir();
  WriteText(dir / "w.sdf",
            Sdf("<model name='p'><pose>1 2 3 0 0 0</pose><link name='l'>"
                "<collision name='b'><geometry><box><size>2 4 6</size></box></geometry></collision>"
                "<collision name='s'><pose>10 0 0 0 0 "
                "0</pose><geometry><sphere><radius>0.5</radius></sphere></geometry></collision>"
                "<collision name='c'><pose>-10 0 0 0 0 "
                "0</pose><geometry><cylinder><radius>1</radius><length>2</length></cylinder></geometry></collision>"
                "</link></model>"));
  const SdfWorld w = ParseSdfWorld((dir / "w.sdf").string(), {});
  ASSERT_EQ(w.geometries.size(), 3u);
  const TriangleMesh box = PrimitiveMesh(w.geometries[0]);
  EXPECT_NEAR(SignedVolume(box), 48.0, 1e-4);
  ExpectSameVertexSet(box, Corners(Vec3(-1, -2, -3), Vec3(1, 2, 3)));
  const TriangleMesh sphere = PrimitiveMesh(w.geometries[1]);
  for (const auto& v : sphere.vertices) EXPECT_NEAR(v.norm(), 0.5, 1e-6);
  // An inscribed polyhedron: a little less than the sphere's volume, outward winding.
  EXPECT_LT(SignedVolume(sphere), 4.0 / 3.0 * kPi * 0.125);
  EXPECT_GT(SignedVolume(sphere), 0.97 * 4.0 / 3.0 * kPi * 0.125);
  const TriangleMesh cyl = PrimitiveMesh(w.geometries[2]);
  // 64-gon prism: area 64/2 sin(2 pi / 64) r^2, times the length.
  EXPECT_NEAR(SignedVolume(cyl), 32.0 * std::sin(2 * kPi / 64) * 2.0, 1e-4);
  const SdfWriteReport r = WriteImportedWorld(w, (dir / "p.yaml").string(), nullptr, "");
  const World pw = LoadWorld((dir / "p.yaml").string());
  EXPECT_NEAR(pw.mesh.Bounds().min.x(), 1 - 10 - 1, 1e-5);
  EXPECT_NEAR(pw.mesh.Bounds().max.x(), 1 + 10 + 0.5, 1e-5);
  EXPECT_NEAR(pw.mesh.Bounds().min.z(), 0.0, 1e-5);
  EXPECT_NEAR(pw.mesh.Bounds().max.z(), 6.0, 1e-5);
}

TEST(SdfImport, ReportsWhatItSkips) {
  const fs::path dir = TestDir();
  WriteText(dir / "box.obj", ToObj(BoxMesh(Vec3(0, 0, 0), Vec3(1, 1, 1))));
  WriteText(dir / "w.sdf",
            Sdf("<light name='sun' type='directional'/><plugin name='p1' filename='libx.so'/>"
                "<actor name='walker'/>"
                "<model name='ground_plane'><link name='link'><collision name='collision'><geometry><plane>"
                "<normal>0 0 1</normal></plane></geometry></collision></link></model>"
                "<model name='m'><plugin name='p2' filename='liby.so'/>" +
                MeshLink("box.obj") + "</model>"));
  const SdfWorld w = ParseSdfWorld((dir / "w.sdf").string(), {});
  EXPECT_EQ(w.geometries.size(), 1u);
  std::string all;
  for (const auto& s : w.skipped) all += s + "\n";
  for (const char* what : {"light 'sun'", "plugin 'p1'", "actor 'walker'", "model 'ground_plane'", "ground plane",
                           "model 'm': plugin 'p2'"})
    EXPECT_NE(all.find(what), std::string::npos) << what << " not in\n" << all;
}

TEST(SdfImport, GroundPlaneMeshedOnRequestUnderTheWholeWorld) {
  const fs::path dir = TestDir();
  WriteText(dir / "box.obj", ToObj(BoxMesh(Vec3(0, 0, 0), Vec3(1, 1, 1))));
  WriteText(dir / "w.sdf",
            Sdf("<model name='ground_plane'><pose>0 0 -0.5 0 0 0</pose><link name='link'><collision name='collision'>"
                "<geometry><plane><normal>0 0 1</normal><size>1 1</size></plane></geometry></collision></link></model>"
                "<model name='a'><pose>10 -20 0 0 0 0</pose>" +
                MeshLink("box.obj") +
                "</model>"
                "<model name='b'><pose>-30 5 2 0 0 0</pose>" +
                MeshLink("box.obj") + "</model>"));
  SdfImportOptions opt;
  opt.ground_planes = true;
  const SdfWorld w = ParseSdfWorld((dir / "w.sdf").string(), opt);
  ASSERT_EQ(w.geometries.size(), 3u);
  EXPECT_EQ(w.geometries[0].kind, SdfGeometry::Kind::kPlane);
  const SdfWriteReport r = WriteImportedWorld(w, (dir / "g.yaml").string(), nullptr, "");
  // The bounds are the boxes' ([-30, 11] x [-20, 6] x [0, 3]); the plane at z = -0.5 covers their
  // footprint: its square is centred on the boxes' box with a side of its diagonal plus 2 m.
  EXPECT_NEAR(r.world.bounds.min.x(), -30, 1e-6);
  EXPECT_NEAR(r.world.bounds.max.y(), 6, 1e-6);
  const World loaded = LoadWorld((dir / "g.yaml").string());
  const Aabb all = loaded.mesh.Bounds();
  const double side = std::sqrt(41.0 * 41.0 + 26.0 * 26.0 + 3.0 * 3.0) + 2.0;
  EXPECT_NEAR(all.min.z(), -0.5, 1e-5);
  EXPECT_NEAR(all.min.x(), -9.5 - side / 2, 1e-4);
  EXPECT_NEAR(all.max.y(), -7.0 + side / 2, 1e-4);
  // Skipped by default.
  EXPECT_EQ(ParseSdfWorld((dir / "w.sdf").string(), {}).geometries.size(), 2u);
}

TEST(SdfImport, MissingModelIsAnErrorNamingItUnlessSkipped) {
  const fs::path dir = TestDir();
  WriteText(dir / "box.obj", ToObj(BoxMesh(Vec3(0, 0, 0), Vec3(1, 1, 1))));
  WriteText(dir / "w.sdf", Sdf("<model name='ok'>" + MeshLink("box.obj") + "</model>" + "<model name='tile_x_1'>" +
                               MeshLink("model://tile_x/meshes/t.obj") + "</model>" +
                               "<include><uri>model://nowhere</uri></include>"));
  try {
    ParseSdfWorld((dir / "w.sdf").string(), {});
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("w.sdf"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("tile_x_1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--skip-missing"), std::string::npos) << e.what();
  }
  SdfImportOptions opt;
  opt.skip_missing = true;
  const SdfWorld w = ParseSdfWorld((dir / "w.sdf").string(), opt);
  ASSERT_EQ(w.geometries.size(), 1u);
  EXPECT_EQ(w.geometries[0].model, "ok");
  std::string all;
  for (const auto& s : w.skipped) all += s + "\n";
  EXPECT_NE(all.find("model 'tile_x_1': missing"), std::string::npos) << all;
  EXPECT_NE(all.find("model 'nowhere': missing"), std::string::npos) << all;
}

TEST(SdfImport, MalformedXmlNamesFileAndLine) {
  const fs::path dir = TestDir();
  // Line 4 opens <model>, line 5 closes another element: tinyxml2 names the unclosed element's line.
  WriteText(
      dir / "bad.sdf",
      "<?xml version='1.0'?>\n<sdf version='1.6'>\n<world name='w'>\n<model name='m'>\n</link>\n</world></sdf>\n");
  try {
    ParseSdfWorld((dir / "bad.sdf").string(), {});
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), (dir / "bad.sdf").string());
    EXPECT_NE(e.message().find("line 4"), std::string::npos) << e.what();
    EXPECT_NE(e.message().find("model"), std::string::npos) << e.what();
  }
  // A malformed pose names the element and its line.
  WriteText(dir / "pose.sdf",
            "<sdf version='1.6'>\n<world name='w'>\n<model name='m'>\n<pose>1 2 three 0 0 "
            "0</pose>\n</model></world></sdf>\n");
  try {
    ParseSdfWorld((dir / "pose.sdf").string(), {});
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("<pose> (line 4)"), std::string::npos) << e.what();
  }
  // No <world>.
  WriteText(dir / "nw.sdf", "<sdf version='1.6'><model name='m'/></sdf>");
  EXPECT_THROW(ParseSdfWorld((dir / "nw.sdf").string(), {}), InputError);
  // Not there.
  EXPECT_THROW(ParseSdfWorld((dir / "absent.sdf").string(), {}), InputError);
}

TEST(SdfImport, MeshThatFailsToLoadWritesNothing) {
  const fs::path dir = TestDir();
  WriteText(dir / "box.obj", ToObj(BoxMesh(Vec3(0, 0, 0), Vec3(1, 1, 1))));
  WriteText(dir / "broken.obj", "v 0 0 0\nv 1 0 0\n");  // no faces
  WriteText(dir / "w.sdf", Sdf("<model name='ok'>" + MeshLink("box.obj") + "</model><model name='bad'>" +
                               MeshLink("broken.obj") + "</model>"));
  const SdfWorld w = ParseSdfWorld((dir / "w.sdf").string(), {});
  try {
    WriteImportedWorld(w, (dir / "out" / "x.yaml").string(), nullptr, "");
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("model 'bad'"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "out" / "x.yaml"));
  EXPECT_FALSE(fs::exists(dir / "out" / "x"));
}

}  // namespace
}  // namespace cb::world
