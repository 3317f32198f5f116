#include "control/polyline.h"

#include <algorithm>
#include <cassert>
#include <limits>

namespace cb::control {

Polyline::Polyline(const std::vector<Vec3>& points) {
  assert(!points.empty());
  for (const auto& p : points)
    if (points_.empty() || (p - points_.back()).norm() > 1e-9) points_.push_back(p);
  cumulative_.assign(points_.size(), 0.0);
  for (size_t i = 1; i < points_.size(); ++i)
    cumulative_[i] = cumulative_[i - 1] + (points_[i] - points_[i - 1]).norm();
}

double Polyline::Project(const Vec3& p) const {
  if (points_.size() == 1) return 0.0;
  double best_d2 = std::numeric_limits<double>::infinity(), best_s = 0.0;
  for (size_t i = 0; i + 1 < points_.size(); ++i) {
    const Vec3 a = points_[i], ab = points_[i + 1] - a;
    const double len2 = ab.squaredNorm();
    const double t = std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
    const double d2 = (a + t * ab - p).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best_s = cumulative_[i] + t * (cumulative_[i + 1] - cumulative_[i]);
    }
  }
  return best_s;
}

size_t Polyline::Segment(double s) const {
  // Segment i spans [cumulative_[i], cumulative_[i+1]].
  const auto it = std::upper_bound(cumulative_.begin(), cumulative_.end(), s);
  const size_t i = static_cast<size_t>(std::max<std::ptrdiff_t>(0, (it - cumulative_.begin()) - 1));
  return std::min(i, points_.size() - 2);
}

Vec3 Polyline::PointAt(double s) const {
  if (points_.size() == 1) return points_[0];
  s = std::clamp(s, 0.0, length_m());
  const size_t i = Segment(s);
  const double seg = cumulative_[i + 1] - cumulative_[i];
  const double t = std::clamp((s - cumulative_[i]) / seg, 0.0, 1.0);
  return points_[i] + t * (points_[i + 1] - points_[i]);
}

Vec3 Polyline::TangentAt(double s) const {
  if (points_.size() == 1) return Vec3::Zero();
  const size_t i = Segment(std::clamp(s, 0.0, length_m()));
  return (points_[i + 1] - points_[i]).normalized();
}

size_t Polyline::NextVertex(double s) const {
  const auto it = std::upper_bound(cumulative_.begin(), cumulative_.end(), s + 1e-9);
  return it == cumulative_.end() ? points_.size() - 1 : static_cast<size_t>(it - cumulative_.begin());
}

}  // namespace cb::control
