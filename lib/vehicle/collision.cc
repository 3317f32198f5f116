#include "vehicle/collision.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace cb::vehicle {

CollisionChecker::CollisionChecker(const world::EmbreeScene& scene, double radius_m)
    : scene_(scene), radius_m_(radius_m) {
  assert(radius_m > 0.0);
}

double CollisionChecker::Clearance(const Vec3& p, double max_m) const {
  const double d = scene_.ClosestDistance(p, max_m);
  return std::isfinite(d) ? std::min(d, max_m) : max_m;
}

bool CollisionChecker::InCollision(const Vec3& p) const {
  return scene_.ClosestDistance(p, radius_m_) < radius_m_;
}

bool CollisionChecker::SegmentInCollision(const Vec3& a, const Vec3& b) const {
  const double len = (b - a).norm();
  const int n = std::max(1, static_cast<int>(std::ceil(len / (0.5 * radius_m_))));
  for (int i = 0; i <= n; ++i)
    if (InCollision(a + (b - a) * (static_cast<double>(i) / n))) return true;
  return false;
}

}  // namespace cb::vehicle
