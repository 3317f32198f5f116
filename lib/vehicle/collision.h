// Clearance and collision queries of the vehicle against the ground-truth cave mesh: the simulator
// logs clearance every second and records a collision event in the summary. Built on
// world::EmbreeScene::ClosestDistance (Embree's rtcPointQuery), so a query costs a BVH descent, not
// a scan of the triangles.
//
// Clearance is the plain Euclidean distance from the vehicle's centre to the closest point of the
// mesh — the collision radius is NOT subtracted (a clearance of 0.5 m with radius 0.4 m leaves
// 0.1 m of air). A collision is a centre closer to the mesh than the radius. This is not the map:
// the planners and controllers never see it; they see the octomap's occupied voxels instead.
//
// Thread safety: const queries on a const scene, safe from several threads.
#pragma once

#include <cstddef>
#include <limits>

#include "core/geometry.h"
#include "world/embree_scene.h"

namespace cb::vehicle {

class CollisionChecker {
 public:
  /// Keeps a reference to `scene`, which must outlive the checker. radius_m > 0.
  CollisionChecker(const world::EmbreeScene& scene, double radius_m);

  /// Distance (m) from p to the closest point of the mesh, or max_m when nothing is within max_m
  /// (so a logged clearance saturates instead of becoming infinite).
  double Clearance(const Vec3& p, double max_m) const;

  /// True when the mesh is strictly closer than radius_m to p.
  bool InCollision(const Vec3& p) const;

  /// Checks the straight segment a→b at steps of at most radius_m/2 (a swept sphere, so a fast
  /// step cannot tunnel through a thin wall); true if any sample collides.
  bool SegmentInCollision(const Vec3& a, const Vec3& b) const;

  double radius_m() const { return radius_m_; }

 private:
  const world::EmbreeScene& scene_;
  double radius_m_;
};

/// The clearance of a flight step by step, for its minimum and the collision test, without a
/// closest-point query at every step. The clearance is a distance, so 1-Lipschitz in the
/// position: after a query at q, the clearance at p is at least c(q) - |p - q| - kSlackM (the
/// slack covers the float arithmetic of both queries). While that bound is above both the
/// minimum so far and the radius, the step can change neither, and its query is skipped. The
/// exact clearance at the last step is computed on demand (Clearance(), for the logged rows).
/// Every result is the one a query at every step gives (tests/vehicle ClearanceMonitor).
class ClearanceMonitor {
 public:
  /// Float rounding of a query (coordinates of up to a few hundred metres carry errors of
  /// 1e-5 m), with a wide margin.
  static constexpr double kSlackM = 0.01;

  /// Keeps a reference to `checker`; clearances saturate at max_m (CollisionChecker::Clearance).
  ClearanceMonitor(const CollisionChecker& checker, double max_m);

  /// The vehicle is at p after a step. True when p is a collision (clearance below the radius).
  bool Step(const Vec3& p);
  /// The exact clearance at the last step's position (max_m before the first step).
  double Clearance();
  /// The least clearance over all steps so far (max_m before the first step).
  double min_clearance() const { return min_; }
  /// Closest-point queries made (the tests check that most steps skip theirs).
  size_t queries() const { return queries_; }

 private:
  double Query(const Vec3& p);

  const CollisionChecker& checker_;
  double max_m_;
  Vec3 p_ = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());  // the last step's position
  bool exact_ = true;                                                  // clearance_ is the clearance at p_
  double clearance_;
  Vec3 anchor_ = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());  // the last query's point
  double anchor_clearance_ = 0.0;
  double min_;
  size_t queries_ = 0;
};

}  // namespace cb::vehicle
