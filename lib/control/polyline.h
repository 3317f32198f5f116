// A path from the planner as a polyline parameterised by arc length, for the controllers: the
// projection of the vehicle onto the path, points and tangents at an arc length, the remaining
// length. Not a smoother or a shortcutter (planning/ owns those); a path of one point is a goal,
// an empty path is not allowed here (the controllers substitute a hold point).
#pragma once

#include <vector>

#include "core/geometry.h"

namespace cb::control {

class Polyline {
 public:
  /// points must not be empty; consecutive duplicates are dropped.
  explicit Polyline(const std::vector<Vec3>& points);

  double length_m() const { return cumulative_.back(); }
  /// Arc length of the point of the path closest to p (the first such point on ties).
  double Project(const Vec3& p) const;
  /// The point at arc length s, clamped to [0, length].
  Vec3 PointAt(double s) const;
  /// Unit tangent at arc length s (of the segment containing s); zero for a one-point path.
  Vec3 TangentAt(double s) const;
  /// Index of the first vertex strictly beyond arc length s (the "next waypoint"); the last
  /// vertex when s is at or past the end.
  size_t NextVertex(double s) const;
  const std::vector<Vec3>& points() const { return points_; }

 private:
  size_t Segment(double s) const;

  std::vector<Vec3> points_;
  std::vector<double> cumulative_;  // arc length at each vertex
};

}  // namespace cb::control
