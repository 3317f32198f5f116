// Ground-truth free space, the denominator of coverage (docs/metrics.md): the free volume reachable
// from the start, the world voxelised at map resolution and flood-filled. The world's bounds are
// cut into cubic voxels aligned to multiples of the resolution (as OctoMap's keys are), so each
// map voxel is one ground-truth cell. Every voxel a triangle touches is found by an exact triangle/cube test. The
// reachable free space is a 6-connected flood fill from the start: voxels no triangle touches
// connect freely; a touched voxel joins when its centre is at least max(a tenth of a voxel, half
// the world's min_gap_m) from the mesh and the segment from its neighbour's centre crosses no
// triangle (cast with Embree). Then every touched voxel whose centre a flooded voxel among its 26
// neighbours sees is added (its centre is on the free side). So a wall thinner than a voxel holds
// and a gap narrower than both min_gap_m (0.3 m by default) and a voxel, a crack or a tile seam, is
// not threaded; walls of overlapping tiles block only where they are (the space inside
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
//
// The cells are kept in 8x8x8 bricks (BrickedGrid): a cave fills a small part of its bounds, so
// most bricks are uniform (all rock, or all free inside a gallery) and are held as one value, and
// the grid takes a fraction of a byte per voxel of the bounds. A lookup reads the brick's entry in
// the table and, in a brick that is not uniform, one byte of its 512.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "core/geometry.h"
#include "world/embree_scene.h"
#include "world/world.h"

namespace cb::world {

/// One byte per voxel of a grid of `dims`, stored in 8x8x8 bricks: a brick whose 512 bytes are all
/// equal is held as that value alone, any other as its 512 bytes in a pool. Read-only once built.
class BrickedGrid {
 public:
  static constexpr int kShift = 3;  // brick edge 1 << kShift voxels
  static constexpr int kBrickCells = 1 << (3 * kShift);

  BrickedGrid() = default;
  /// The grid whose every voxel holds `value`.
  static BrickedGrid Uniform(const Eigen::Vector3i& dims, uint8_t value);
  /// The grid of `dims` whose bricks `fill` writes: fill(brick_min, out) sets out[(z * 8 + y) * 8
  /// + x] to the value of voxel brick_min + (x, y, z) for the voxels inside the grid (the rest of
  /// out is ignored). Bricks are filled in parallel (TBB), so `fill` must be safe to call
  /// concurrently; the result does not depend on the thread count.
  static BrickedGrid Build(const Eigen::Vector3i& dims,
                           const std::function<void(const Eigen::Vector3i& brick_min, uint8_t* out)>& fill);

  /// The value of voxel (i, j, k), which must lie inside the grid.
  uint8_t Get(int i, int j, int k) const {
    const uint32_t e =
        table_[(static_cast<size_t>(k >> kShift) * bricks_.y() + (j >> kShift)) * bricks_.x() + (i >> kShift)];
    if (e & kUniform) return static_cast<uint8_t>(e);
    constexpr int m = (1 << kShift) - 1;
    return pool_[(static_cast<size_t>(e) << (3 * kShift)) |
                 static_cast<size_t>((((k & m) << kShift | (j & m)) << kShift) | (i & m))];
  }
  const Eigen::Vector3i& dims() const { return dims_; }
  size_t num_voxels() const { return static_cast<size_t>(dims_.x()) * dims_.y() * dims_.z(); }
  /// Bricks held as 512 bytes (the others are uniform).
  size_t num_stored_bricks() const { return pool_.size() / kBrickCells; }
  /// Memory held: the brick table and the pool.
  size_t bytes() const { return table_.size() * sizeof(uint32_t) + pool_.size(); }
  bool operator==(const BrickedGrid& o) const { return dims_ == o.dims_ && table_ == o.table_ && pool_ == o.pool_; }

 private:
  static constexpr uint32_t kUniform = 0x80000000u;  // table entry: a uniform brick, value in the low byte
  Eigen::Vector3i dims_ = Eigen::Vector3i::Zero();
  Eigen::Vector3i bricks_ = Eigen::Vector3i::Zero();  // bricks per axis
  std::vector<uint32_t> table_;                       // per brick, x fastest: kUniform | value, or pool index
  std::vector<uint8_t> pool_;                         // the stored bricks, 512 bytes each, x fastest
};

struct GroundTruth {
  enum Cell : uint8_t { kSolid = 0, kFree = 1, kReachable = 2 };  // kReachable implies free

  double resolution_m = 0.0;
  Vec3 origin = Vec3::Zero();  // min corner of voxel (0, 0, 0) (m)
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();
  BrickedGrid cells;        // a Cell per voxel
  int64_t free_voxels = 0;  // reachable, or inside by parity (see above)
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

  /// The cell of voxel (i, j, k), which must lie inside the grid.
  Cell Get(int i, int j, int k) const { return static_cast<Cell>(cells.Get(i, j, k)); }
  /// Index of voxel (i, j, k) in a dense array over the grid, x fastest, then y, then z.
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
