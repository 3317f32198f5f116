// Ground-truth free space, the denominator of coverage (docs/metrics.md): the free volume reachable
// from the start, the world voxelised at map resolution and flood-filled. The world's bounds are
// cut into cubic voxels aligned to multiples of the resolution (as OctoMap's keys are); a voxel is
// free when its centre is inside the cave, decided by ray parity with Embree (rays along x, y and z
// through the voxel centres, a 2-of-3 vote, so a ray grazing an edge cannot flip a whole column);
// the free voxels 6-connected to the start voxel are the reachable free space. Works for any closed
// mesh (generated or loaded): parity does not depend on the triangles' winding. It is not a
// clearance map: the vehicle's radius is not subtracted. Overlapping closed meshes break parity
// (their overlap counts as rock): tiles must abut, not overlap, as Gazebo tiles do.
#pragma once

#include <cstdint>
#include <vector>

#include "core/geometry.h"
#include "world/embree_scene.h"
#include "world/world.h"

namespace cb::world {

struct GroundTruth {
  enum Cell : uint8_t { kSolid = 0, kFree = 1, kReachable = 2 };  // kReachable implies free

  double resolution_m = 0.0;
  Vec3 origin = Vec3::Zero();              // min corner of voxel (0, 0, 0) (m)
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();
  std::vector<uint8_t> cells;              // x fastest, then y, then z
  int64_t free_voxels = 0;                 // inside the cave, reachable or not
  int64_t reachable_voxels = 0;
  double volume_m3 = 0.0;                  // reachable_voxels * resolution^3

  size_t Index(int i, int j, int k) const {
    return (static_cast<size_t>(k) * dims.y() + j) * dims.x() + i;
  }
  Vec3 Centre(int i, int j, int k) const {
    return origin + resolution_m * Vec3(i + 0.5, j + 0.5, k + 0.5);
  }
  /// Voxel containing p; false when p is outside the grid.
  bool VoxelOf(const Vec3& p, Eigen::Vector3i* ijk) const;
  /// The cell containing p (kSolid outside the grid).
  Cell At(const Vec3& p) const;
};

/// Voxelises the world's bounds at `resolution_m` and flood-fills from world.start. Parallel over
/// slabs with TBB; the result does not depend on the thread count. Throws InputError (naming the
/// world file and key 'start') when the start voxel is not inside the cave, and on a
/// non-positive resolution.
GroundTruth ComputeGroundTruth(const World& world, const EmbreeScene& scene, double resolution_m);

}  // namespace cb::world
