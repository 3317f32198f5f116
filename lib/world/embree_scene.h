// One Embree 3 scene per world, built once. It answers the two geometric
// questions the simulator asks of the ground-truth cave: where does a ray first hit a wall
// (the LiDAR, in sensor/), and how far is the nearest wall from a point (vehicle clearance and
// collision, via rtcPointQuery). It is not the map: planners never see it.
//
// Thread safety: after construction all queries are const and safe from several threads.
#pragma once

#include <embree3/rtcore.h>

#include <memory>

#include "core/geometry.h"
#include "world/mesh.h"

namespace cb::world {

struct RayHit {
  bool hit = false;
  float distance_m = 0.0f;       // along the (unit) direction
  Vec3f normal = Vec3f::Zero();  // geometric normal, unit, as Embree reports it (not oriented)
  unsigned triangle = 0;
};

class EmbreeScene {
 public:
  /// Builds the BVH (high quality, robust) over the mesh. Throws InputError on an empty mesh or
  /// an Embree failure (Embree's error callback is wrapped here).
  explicit EmbreeScene(const TriangleMesh& mesh);
  ~EmbreeScene();
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;

  RTCScene handle() const { return scene_; }
  const TriangleMesh& mesh() const { return mesh_; }

  /// First hit along origin + t*dir for t in [t_near, t_far]; dir must be unit length.
  RayHit Intersect(const Vec3f& origin, const Vec3f& dir, float t_near, float t_far) const;

  /// Distance from p to the closest point on the mesh, searching up to max_radius_m (returns
  /// +inf when nothing lies within it). The closest point is written to *closest if given.
  double ClosestDistance(const Vec3& p, double max_radius_m, Vec3* closest = nullptr) const;

 private:
  TriangleMesh mesh_;  // owned copy: Embree shares its vertex and index buffers
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
};

}  // namespace cb::world
