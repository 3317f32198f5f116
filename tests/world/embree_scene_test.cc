// EmbreeScene: closest distance against brute force over all triangles; ray hits against analytic
// geometry.
#include "world/embree_scene.h"

#include <gtest/gtest.h>

#include "core/rng.h"
#include "test_meshes.h"

namespace cb::world {
namespace {

// Brute-force point-triangle distance by a different method: the minimum of the distance to the
// plane (when the projection falls inside, by barycentric signs) and to the three edge segments.
double SegmentDistance(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}
double TriangleDistance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 n = (b - a).cross(c - a);
  const Vec3 q = p - n.dot(p - a) / n.squaredNorm() * n;  // projection on the plane
  const bool inside =
      n.dot((b - a).cross(q - a)) >= 0 && n.dot((c - b).cross(q - b)) >= 0 && n.dot((a - c).cross(q - c)) >= 0;
  if (inside) return (p - q).norm();
  return std::min({SegmentDistance(p, a, b), SegmentDistance(p, b, c), SegmentDistance(p, c, a)});
}

TEST(EmbreeScene, ClosestDistanceMatchesBruteForce) {
  TriangleMesh mesh = testing::IcoSphere(Vec3(0, 0, 0), 3.0, 2);
  mesh.Append(testing::BoxMesh(Vec3(4, -1, -1), Vec3(6, 1, 2)));
  mesh.Append(testing::IcoSphere(Vec3(-5, 2, 1), 1.0, 1));
  const EmbreeScene scene(mesh);
  Rng rng(7);
  for (int n = 0; n < 500; ++n) {
    const Vec3 p(rng.Uniform(-9, 9), rng.Uniform(-5, 5), rng.Uniform(-5, 5));
    double brute = std::numeric_limits<double>::infinity();
    for (const auto& t : mesh.triangles)
      brute = std::min(brute, TriangleDistance(p, mesh.vertices[t[0]].cast<double>(),
                                               mesh.vertices[t[1]].cast<double>(), mesh.vertices[t[2]].cast<double>()));
    Vec3 closest;
    const double d = scene.ClosestDistance(p, 100.0, &closest);
    EXPECT_NEAR(d, brute, 1e-4) << p.transpose();
    EXPECT_NEAR((closest - p).norm(), d, 1e-4);
    // With a search radius below the distance, nothing is found.
    if (brute > 0.2) {
      EXPECT_TRUE(std::isinf(scene.ClosestDistance(p, 0.9 * brute)));
    }
  }
}

TEST(EmbreeScene, RayFromBoxCentreHitsWallsAtAnalyticDistance) {
  const EmbreeScene scene(testing::BoxMesh(Vec3(-2, -3, -1), Vec3(2, 3, 4)));
  const Vec3f o(0.5f, -0.5f, 1.0f);
  EXPECT_NEAR(scene.Intersect(o, Vec3f::UnitX(), 0, 100).distance_m, 1.5, 1e-5);
  EXPECT_NEAR(scene.Intersect(o, -Vec3f::UnitY(), 0, 100).distance_m, 2.5, 1e-5);
  EXPECT_NEAR(scene.Intersect(o, Vec3f::UnitZ(), 0, 100).distance_m, 3.0, 1e-5);
  EXPECT_FALSE(scene.Intersect(o, Vec3f::UnitZ(), 0, 2.0).hit);
}

}  // namespace
}  // namespace cb::world
