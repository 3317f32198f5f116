#include "vehicle/collision.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <string>

#include "world/mesh_io.h"

namespace cb::vehicle {
namespace {

// A closed box room [0,10] x [0,8] x [0,4], 12 triangles.
world::TriangleMesh BoxRoom(const Vec3& lo, const Vec3& hi) {
  world::TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back(static_cast<float>((i & 1) ? hi.x() : lo.x()),
                            static_cast<float>((i & 2) ? hi.y() : lo.y()),
                            static_cast<float>((i & 4) ? hi.z() : lo.z()));
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.triangles.emplace_back(q[0], q[1], q[2]);
    m.triangles.emplace_back(q[0], q[2], q[3]);
  }
  return m;
}

class BoxRoomTest : public ::testing::Test {
 protected:
  Vec3 lo{0, 0, 0}, hi{10, 8, 4};
  world::EmbreeScene scene{BoxRoom(lo, hi)};
  CollisionChecker checker{scene, 0.4};

  double WallDistance(const Vec3& p) const { return std::min((p - lo).minCoeff(), (hi - p).minCoeff()); }
};

TEST_F(BoxRoomTest, FarFromWallsNoCollision) {
  EXPECT_FALSE(checker.InCollision(Vec3(5, 4, 2)));
  EXPECT_FALSE(checker.InCollision(Vec3(0.41, 4, 2)));
  EXPECT_NEAR(checker.Clearance(Vec3(5, 4, 2), 10.0), 2.0, 1e-5);
}

TEST_F(BoxRoomTest, CloserThanRadiusCollides) {
  EXPECT_TRUE(checker.InCollision(Vec3(0.39, 4, 2)));
  EXPECT_TRUE(checker.InCollision(Vec3(5, 7.7, 2)));
  EXPECT_TRUE(checker.InCollision(Vec3(5, 4, 3.9)));
  EXPECT_TRUE(checker.InCollision(Vec3(9.8, 7.8, 0.2)));  // a corner
}

TEST_F(BoxRoomTest, ClearanceEqualsAnalyticWallDistance) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(0.01, 9.99), uy(0.01, 7.99), uz(0.01, 3.99);
  for (int i = 0; i < 500; ++i) {
    const Vec3 p(ux(rng), uy(rng), uz(rng));
    const double d = WallDistance(p);
    ASSERT_NEAR(checker.Clearance(p, 10.0), d, 1e-5) << p.transpose();
    if (d < 0.4 - 1e-5) {
      ASSERT_TRUE(checker.InCollision(p)) << p.transpose();
    } else if (d > 0.4 + 1e-5) {
      ASSERT_FALSE(checker.InCollision(p)) << p.transpose();
    }
  }
}

TEST_F(BoxRoomTest, ClearanceSaturatesAtMax) { EXPECT_EQ(checker.Clearance(Vec3(5, 4, 2), 1.0), 1.0); }

TEST_F(BoxRoomTest, SegmentCheckCatchesAPassThroughTheWall) {
  // Both endpoints are clear (one inside, one outside the room), the segment crosses the wall.
  EXPECT_FALSE(checker.InCollision(Vec3(9.5, 4, 2)));
  EXPECT_FALSE(checker.InCollision(Vec3(10.5, 4, 2)));
  EXPECT_TRUE(checker.SegmentInCollision(Vec3(9.5, 4, 2), Vec3(10.5, 4, 2)));
  EXPECT_FALSE(checker.SegmentInCollision(Vec3(2, 2, 2), Vec3(8, 6, 2)));
}

// ClearanceMonitor against the query at every step (the oracle: what the mission computed before
// the monitor): the same collision steps, the same running minimum, and the same clearance bit for
// bit wherever it is asked for, over random flights that graze and cross the walls, in the box
// room and in the paper cave (a 1.5 m/s random walk at 100 Hz). The monitor must also skip most
// queries, or it is no use.
void CheckMonitorAgainstEveryStep(const world::EmbreeScene& scene, const Vec3& start, const Vec3& lo, const Vec3& hi,
                                  uint32_t seed) {
  const CollisionChecker checker(scene, 0.4);
  constexpr double kMax = 10.0;
  ClearanceMonitor monitor(checker, kMax);
  EXPECT_EQ(monitor.Clearance(), kMax);
  std::mt19937 rng(seed);
  std::normal_distribution<double> turn(0.0, 0.6);
  std::uniform_int_distribution<int> ask(0, 99);
  Vec3 p = start, v(1.0, 0.5, 0.1);
  double min_exact = kMax;
  int steps = 0, collisions = 0, asked = 0;
  for (; steps < 20000; ++steps) {
    v += Vec3(turn(rng), turn(rng), 0.3 * turn(rng)) * 0.1;
    if (v.norm() > 1.5) v *= 1.5 / v.norm();
    for (int i = 0; i < 3; ++i)  // back inside the box the walk is kept in
      if ((p[i] < lo[i] && v[i] < 0) || (p[i] > hi[i] && v[i] > 0)) v[i] = -v[i];
    p += v * 0.01;
    const double exact = checker.Clearance(p, kMax);
    min_exact = std::min(min_exact, exact);
    const bool hit = exact < checker.radius_m();
    collisions += hit;
    ASSERT_EQ(monitor.Step(p), hit) << "step " << steps << " at (" << p.transpose() << ")";
    ASSERT_EQ(monitor.min_clearance(), min_exact) << "step " << steps;
    if (ask(rng) == 0) {
      ++asked;
      ASSERT_EQ(monitor.Clearance(), exact) << "step " << steps;
    }
  }
  EXPECT_GT(collisions, 0);  // the walk does reach the walls
  EXPECT_GT(asked, 0);
  EXPECT_LT(monitor.queries(), static_cast<size_t>(steps) / 2) << collisions << " collision steps";
}

TEST(ClearanceMonitor, EveryStepsCollisionsAndMinimumInTheBoxRoom) {
  const world::EmbreeScene scene(BoxRoom(Vec3(0, 0, 0), Vec3(10, 8, 4)));
  // Kept within 0.2 m of the walls: inside the radius, so it collides now and then.
  CheckMonitorAgainstEveryStep(scene, Vec3(5, 4, 2), Vec3(0.2, 0.2, 0.2), Vec3(9.8, 7.8, 3.8), 3);
}

TEST(ClearanceMonitor, EveryStepsCollisionsAndMinimumInThePaperCave) {
  const world::EmbreeScene scene(world::LoadMesh(std::string(CAVEBENCH_SOURCE_DIR) + "/worlds/paper_cave.ply"));
  // Around the start pose (worlds/paper_cave.yaml), in a box that reaches into the rock.
  const Vec3 start(7.03, 31.97, 15.89);
  CheckMonitorAgainstEveryStep(scene, start, start - Vec3(4, 4, 2), start + Vec3(4, 4, 2), 5);
}

}  // namespace
}  // namespace cb::vehicle
