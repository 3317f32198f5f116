// Ground-truth free space, the denominator of coverage (docs/metrics.md): the free volume reachable
// from the start, the world voxelised at map resolution and flood-filled. The world's bounds are
// cut into cubic voxels aligned to multiples of the resolution (as OctoMap's keys are), so each
// map voxel is one ground-truth cell. Every voxel a triangle touches is found by an exact triangle/cube test. The
// reachable free space is a 6-connected flood fill from the start: voxels no triangle touches
// connect freely; a touched voxel joins when its centre is at least a tenth of a voxel from the mesh
// and the segment from its neighbour's centre crosses no triangle (cast with Embree). Then every
// touched voxel whose centre a flooded voxel among its 26 neighbours sees is added (its centre is
// on the free side). So a wall thinner than a voxel holds and a seam gap narrower than about a fifth
// of a voxel is not threaded; walls of overlapping tiles block only where they are (the space inside
// an overlap counts and the flood crosses seams); duplicate faces change nothing; where the mesh
// is open the free space runs on to the bounds, which close it. The start is seeded at the
// nearest voxel of its 5x5x5 neighbourhood clear of the mesh that it sees.
//
// Two kinds of world, one rule. A cave is either a shell around its free space (the generated
// caves, a tile world closed by caps) or solids standing inside the bounds (mine models: a floor
// slab and wall slabs, each a thin closed box, open on top and at the portals). Either way the free
// space is what lies inside the bounds, on the start's side of every surface, and reachable from
// the start: the flood above never crosses a triangle, so it stays inside a shell and outside every
// solid without being told which is which, and where the mesh is open the bounds close it. Ray
// parity at the start (x, y, z rays, a 2-of-3 vote) says which side is the start's: odd, the mesh
// encloses it (a shell: free inside); even, it lies outside every closed part (solids: free
// outside). The start is refused as lying in rock only where the geometry says so unambiguously: on
// a closed mesh (every edge used by two triangles) wound as a cave's shell (triangles facing the
// space they enclose, negative signed volume, as the cave generator writes them) that does not
// enclose it. (A closed mesh wound outwards that does not enclose the start is a solid: the start
// stands beside it.)
//
// Cells not reachable are kFree when parity puts their centre on the start's side (closed chambers
// of a shell, sealed pockets between solids) and kSolid otherwise; this is informative only, parity
// being meaningless on open or overlapping meshes. Not a clearance map: the vehicle's radius is not
// subtracted.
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
  Vec3 origin = Vec3::Zero();  // min corner of voxel (0, 0, 0) (m)
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();
  std::vector<uint8_t> cells;  // x fastest, then y, then z
  int64_t free_voxels = 0;     // reachable, or inside by parity (see above)
  int64_t reachable_voxels = 0;
  double volume_m3 = 0.0;           // reachable_voxels * resolution^3
  bool start_enclosed = false;      // the mesh encloses the start by parity (see above)
  int64_t reachable_at_bounds = 0;  // reachable voxels on the grid's faces: the bounds close the space there

  /// What kind of world this is (cavebench world-info): a shell that closes the reachable free
  /// space alone, an open shell whose openings the bounds close, or solids inside the bounds.
  enum class Kind { kClosedShell, kOpenShell, kSolidsInBounds };
  Kind kind() const {
    if (reachable_at_bounds == 0) return Kind::kClosedShell;
    return start_enclosed ? Kind::kOpenShell : Kind::kSolidsInBounds;
  }

  size_t Index(int i, int j, int k) const { return (static_cast<size_t>(k) * dims.y() + j) * dims.x() + i; }
  Vec3 Centre(int i, int j, int k) const { return origin + resolution_m * Vec3(i + 0.5, j + 0.5, k + 0.5); }
  /// Voxel containing p; false when p is outside the grid.
  bool VoxelOf(const Vec3& p, Eigen::Vector3i* ijk) const;
  /// The cell containing p (kSolid outside the grid).
  Cell At(const Vec3& p) const;
};

/// Voxelises the world's bounds at `resolution_m` and flood-fills from world.start. Parallel with
/// TBB; the result does not depend on the thread count. Throws InputError (naming the world file
/// and key 'start') when the start lies in rock of a closed mesh or walls separate it from every
/// voxel centre around it, and on a non-positive resolution.
GroundTruth ComputeGroundTruth(const World& world, const EmbreeScene& scene, double resolution_m);

}  // namespace cb::world
