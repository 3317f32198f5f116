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

bool CollisionChecker::InCollision(const Vec3& p) const { return scene_.ClosestDistance(p, radius_m_) < radius_m_; }

bool CollisionChecker::SegmentInCollision(const Vec3& a, const Vec3& b) const {
  const double len = (b - a).norm();
  const int n = std::max(1, static_cast<int>(std::ceil(len / (0.5 * radius_m_))));
  for (int i = 0; i <= n; ++i)
    if (InCollision(a + (b - a) * (static_cast<double>(i) / n))) return true;
  return false;
}

ClearanceMonitor::ClearanceMonitor(const CollisionChecker& checker, double max_m)
    : checker_(checker), max_m_(max_m), clearance_(max_m), min_(max_m) {}

double ClearanceMonitor::Query(const Vec3& p) {
  ++queries_;
  anchor_ = p;
  anchor_clearance_ = checker_.Clearance(p, max_m_);
  return anchor_clearance_;
}

bool ClearanceMonitor::Step(const Vec3& p) {
  p_ = p;
  // NaN before the first query (and for a NaN position): no bound, so a query.
  const double bound = anchor_clearance_ - (p - anchor_).norm() - kSlackM;
  if (bound > min_ && bound > checker_.radius_m()) {
    exact_ = false;  // c(p) > bound: neither a new minimum nor a collision
    return false;
  }
  clearance_ = Query(p);
  exact_ = true;
  min_ = std::min(min_, clearance_);
  return clearance_ < checker_.radius_m();
}

double ClearanceMonitor::Clearance() {
  if (!exact_) {
    clearance_ = Query(p_);
    exact_ = true;
  }
  return clearance_;
}

}  // namespace cb::vehicle
