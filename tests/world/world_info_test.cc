// World checks: open edges of meshes whose holes are known by construction, and the DAE up-axis
// tag against the geometry.
#include "world/world_info.h"

#include <gtest/gtest.h>

#include "test_meshes.h"

namespace cb::world {
namespace {

using testing::BoxMesh;

TEST(WorldInfo, ClosedBoxHasNoOpenEdges) {
  const EdgeReport r = AnalyseEdges(BoxMesh(Vec3(0, 0, 0), Vec3(1, 2, 3)));
  EXPECT_EQ(r.edges, 18);  // 12 box edges + 6 face diagonals
  EXPECT_EQ(r.open_edges, 0);
  EXPECT_EQ(r.nonmanifold_edges, 0);
  EXPECT_TRUE(r.groups.empty());
}

TEST(WorldInfo, RemovedFacesAreHolesWhereTheyWere) {
  // Two boxes far apart, each with one face taken away (the two triangles of one quad): each hole
  // is the removed quad's 4 edges, its box that face.
  TriangleMesh a = BoxMesh(Vec3(0, 0, 0), Vec3(1, 1, 1));
  a.triangles.erase(a.triangles.begin(), a.triangles.begin() + 2);  // the z = 0 face
  TriangleMesh b = BoxMesh(Vec3(10, 0, 0), Vec3(12, 3, 1));
  b.triangles.erase(b.triangles.begin() + 2, b.triangles.begin() + 4);  // the z = 1 face
  TriangleMesh m = a;
  m.Append(b);
  const EdgeReport r = AnalyseEdges(m);
  EXPECT_EQ(r.open_edges, 8);
  ASSERT_EQ(r.groups.size(), 2u);
  for (const auto& g : r.groups) EXPECT_EQ(g.edges, 4);
  const OpenEdgeGroup& ga = r.groups[0].box.min.x() < 5 ? r.groups[0] : r.groups[1];
  const OpenEdgeGroup& gb = r.groups[0].box.min.x() < 5 ? r.groups[1] : r.groups[0];
  EXPECT_EQ(ga.box.min, Vec3(0, 0, 0));
  EXPECT_EQ(ga.box.max, Vec3(1, 1, 0));
  EXPECT_DOUBLE_EQ(ga.length_m, 4.0);
  EXPECT_EQ(gb.box.min, Vec3(10, 0, 1));
  EXPECT_EQ(gb.box.max, Vec3(12, 3, 1));
  EXPECT_DOUBLE_EQ(gb.length_m, 10.0);
}

TEST(WorldInfo, CopiesOfSeamVerticesJoinAndDuplicateFacesAreNonManifold) {
  // Two open-ended halves of one box, as separate instances (their seam vertices are copies):
  // joined by position, the seam is closed.
  TriangleMesh whole = BoxMesh(Vec3(0, 0, 0), Vec3(1, 1, 1));
  TriangleMesh h1 = whole, h2 = whole;
  h1.triangles.assign(whole.triangles.begin(), whole.triangles.begin() + 6);
  h2.triangles.assign(whole.triangles.begin() + 6, whole.triangles.end());
  TriangleMesh m = h1;
  m.Append(h2);
  EXPECT_EQ(AnalyseEdges(m).open_edges, 0);
  // The same box twice: every edge has four users.
  TriangleMesh twice = whole;
  twice.Append(whole);
  const EdgeReport r = AnalyseEdges(twice);
  EXPECT_EQ(r.open_edges, 0);
  EXPECT_EQ(r.nonmanifold_edges, 18);
}

TEST(WorldInfo, DaeUpAxisTagAgainstGeometry) {
  const auto dir = testing::TestDir();
  const TriangleMesh flat_z = BoxMesh(Vec3(0, 0, 0), Vec3(10, 8, 1));  // shortest extent along z
  testing::WriteText(dir / "z_says_y.dae", testing::ToDae(flat_z, "Y_UP"));
  testing::WriteText(dir / "z_says_z.dae", testing::ToDae(flat_z, "Z_UP"));
  const UpAxisCheck wrong = CheckDaeUpAxis((dir / "z_says_y.dae").string());
  EXPECT_TRUE(wrong.is_dae);
  EXPECT_EQ(wrong.tag, "Y_UP");
  EXPECT_EQ(wrong.shortest_axis, 2);
  EXPECT_TRUE(wrong.disagrees);
  const UpAxisCheck right = CheckDaeUpAxis((dir / "z_says_z.dae").string());
  EXPECT_EQ(right.tag, "Z_UP");
  EXPECT_FALSE(right.disagrees);
  testing::WriteText(dir / "m.obj", testing::ToObj(flat_z));
  EXPECT_FALSE(CheckDaeUpAxis((dir / "m.obj").string()).is_dae);
}

}  // namespace
}  // namespace cb::world
