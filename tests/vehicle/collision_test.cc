#include "vehicle/collision.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace cb::vehicle {
namespace {

// A closed box room [0,10] x [0,8] x [0,4], 12 triangles.
world::TriangleMesh BoxRoom(const Vec3& lo, const Vec3& hi) {
  world::TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back(static_cast<float>((i & 1) ? hi.x() : lo.x()),
                            static_cast<float>((i & 2) ? hi.y() : lo.y()),
                            static_cast<float>((i & 4) ? hi.z() : lo.z()));
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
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

  double WallDistance(const Vec3& p) const {
    return std::min((p - lo).minCoeff(), (hi - p).minCoeff());
  }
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

TEST_F(BoxRoomTest, ClearanceSaturatesAtMax) {
  EXPECT_EQ(checker.Clearance(Vec3(5, 4, 2), 1.0), 1.0);
}

TEST_F(BoxRoomTest, SegmentCheckCatchesAPassThroughTheWall) {
  // Both endpoints are clear (one inside, one outside the room), the segment crosses the wall.
  EXPECT_FALSE(checker.InCollision(Vec3(9.5, 4, 2)));
  EXPECT_FALSE(checker.InCollision(Vec3(10.5, 4, 2)));
  EXPECT_TRUE(checker.SegmentInCollision(Vec3(9.5, 4, 2), Vec3(10.5, 4, 2)));
  EXPECT_FALSE(checker.SegmentInCollision(Vec3(2, 2, 2), Vec3(8, 6, 2)));
}

}  // namespace
}  // namespace cb::vehicle
