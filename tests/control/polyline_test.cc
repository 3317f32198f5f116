#include "control/polyline.h"

#include <gtest/gtest.h>

#include <random>

namespace cb::control {
namespace {

TEST(Polyline, LengthPointsTangents) {
  const Polyline p({Vec3(0, 0, 0), Vec3(3, 0, 0), Vec3(3, 4, 0)});
  EXPECT_DOUBLE_EQ(p.length_m(), 7.0);
  EXPECT_TRUE(p.PointAt(1.5).isApprox(Vec3(1.5, 0, 0)));
  EXPECT_TRUE(p.PointAt(5.0).isApprox(Vec3(3, 2, 0)));
  EXPECT_TRUE(p.PointAt(100).isApprox(Vec3(3, 4, 0)));
  EXPECT_TRUE(p.PointAt(-1).isApprox(Vec3(0, 0, 0)));
  EXPECT_TRUE(p.TangentAt(1.0).isApprox(Vec3(1, 0, 0)));
  EXPECT_TRUE(p.TangentAt(6.0).isApprox(Vec3(0, 1, 0)));
  EXPECT_EQ(p.NextVertex(1.0), 1u);
  EXPECT_EQ(p.NextVertex(3.0), 2u);
  EXPECT_EQ(p.NextVertex(7.0), 2u);
}

TEST(Polyline, ProjectionMatchesBruteForceSampling) {
  const Polyline p({Vec3(0, 0, 0), Vec3(2, 1, 0), Vec3(2, 3, 1), Vec3(-1, 3, 2)});
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-2, 4);
  for (int i = 0; i < 200; ++i) {
    const Vec3 q(u(rng), u(rng), u(rng));
    double best = 1e9;
    for (int k = 0; k <= 20000; ++k) best = std::min(best, (p.PointAt(p.length_m() * k / 20000) - q).norm());
    ASSERT_NEAR((p.PointAt(p.Project(q)) - q).norm(), best, 1e-3);
  }
}

TEST(Polyline, SinglePointAndDuplicates) {
  const Polyline p({Vec3(1, 2, 3), Vec3(1, 2, 3)});
  EXPECT_EQ(p.length_m(), 0.0);
  EXPECT_TRUE(p.PointAt(5).isApprox(Vec3(1, 2, 3)));
  EXPECT_EQ(p.TangentAt(0), Vec3::Zero());
  EXPECT_EQ(p.Project(Vec3(9, 9, 9)), 0.0);
}

}  // namespace
}  // namespace cb::control
