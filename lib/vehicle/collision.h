// Clearance and collision queries of the vehicle against the ground-truth cave mesh (issue 2,
// "Vehicle"): the simulator logs clearance every second and records a collision event in the
// summary. Built on world::EmbreeScene::ClosestDistance (Embree's rtcPointQuery), so a query costs
// a BVH descent, not a scan of the triangles.
//
// Clearance is the plain Euclidean distance from the vehicle's centre to the closest point of the
// mesh — the collision radius is NOT subtracted (a clearance of 0.5 m with radius 0.4 m leaves
// 0.1 m of air). A collision is a centre closer to the mesh than the radius. This is not the map:
// the planners and controllers never see it; they see the octomap's occupied voxels instead.
//
// Thread safety: const queries on a const scene, safe from several threads.
#pragma once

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

}  // namespace cb::vehicle
