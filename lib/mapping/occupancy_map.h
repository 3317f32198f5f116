// The occupancy map every planner reads and the metrics every result reports (docs/metrics.md).
// It wraps an octomap::OcTree and adds what the stock tree does not keep:
//   - Integrate(): crop by range, PCL VoxelGrid, then one discretised OctoMap update per scan
//     (free and occupied key sets computed once for the whole scan in a dense grid around the
//     origin, leaves updated lazily, inner nodes once at the end), with the REF authors' insertion
//     range (misses and far returns clear free space up to it). Occupied: the voxel of every return,
//     as OctoMap's computeUpdate; free: one whole ray per VoxelGrid leaf plus the last few voxels
//     of every ray (MapOptions::ray_tail_voxels), which keeps the map within 1 % of OctoMap's stock
//     insertPointCloud; without the filter the tree is the stock update's, node for node. The two
//     VoxelGrid passes and the tails run on MapOptions::threads workers (TBB), the tails in fixed
//     blocks of rays merged in ray order, so the map and change sets do not depend on the thread
//     count or schedule (tests/mapping Determinism);
//   - the set of voxels each scan changed (unknown -> known, free <-> occupied), for incremental
//     frontier search and D*+ repair;
//   - explored / free / occupied volumes inside the world's bounds, kept incrementally from the
//     change sets (O(changed voxels) per scan), with a full tree walk as the reference;
//   - a bounded local distance-to-obstacle query (chosen over dynamicEDT3D; see
//     DistanceToObstacle and apps/bench/mapping_bench.cc).
//
// It is not a sensor model (scans arrive as cb::PointScan, built by the sensor module), and not
// a frontier detector. It behaves as octomap::OcTree does for everything it does not add: the
// tree is exposed read-only and saved in OctoMap's own formats.
#pragma once

#include <octomap/OcTree.h>
#include <octomap/OcTreeKey.h>

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "core/geometry.h"
#include "core/point_scan.h"
#include "mapping/map_options.h"

namespace cb::mapping {

enum class VoxelState : uint8_t { kUnknown = 0, kFree = 1, kOccupied = 2 };

const char* ToString(VoxelState s);

/// What one Integrate() call changed, in leaf keys at the finest resolution (depth 16). A key is
/// in newly_known when the voxel was unknown before the scan and is free or occupied after it; in
/// state_changed when it was free and is now occupied, or the reverse. The two lists are
/// disjoint, each key appears once, and a voxel whose state did not change (only its
/// probability) is in neither. Known voxels never become unknown.
struct ChangeSet {
  std::vector<octomap::OcTreeKey> newly_known;
  std::vector<octomap::OcTreeKey> state_changed;

  // What the scan was reduced to on its way in (for logs and the benchmark).
  size_t points_in = 0;         // rays in the PointScan
  size_t points_cropped = 0;    // dropped by the range crop, not finite, or no return (kNoReturn)
  size_t endpoints = 0;         // occupied endpoints after the voxel filter (rays cast to them)
  size_t clear_rays = 0;        // clearing rays (misses, far returns) after the voxel filter
  size_t free_updates = 0;      // distinct voxels updated as free
  size_t occupied_updates = 0;  // distinct voxels updated as occupied
  double filter_s = 0.0;        // wall time of the crop and voxel filter (for --profile; not a result)

  size_t size() const { return newly_known.size() + state_changed.size(); }
  bool empty() const { return size() == 0; }
  void Clear();
};

/// Volumes (m^3) of the known leaf voxels inside a box. A leaf of any size counts with the part of
/// it inside the box, so pruned inner nodes are neither missed nor over-counted.
struct VolumeStats {
  double free_volume_m3 = 0.0;
  double occupied_volume_m3 = 0.0;
  double explored_volume_m3 = 0.0;  // free + occupied: the explored volume of docs/metrics.md
};

class OccupancyMap {
 public:
  /// Throws cb::InputError when the options are invalid (MapOptions::Validate).
  explicit OccupancyMap(const MapOptions& options);
  ~OccupancyMap();
  OccupancyMap(const OccupancyMap&) = delete;
  OccupancyMap& operator=(const OccupancyMap&) = delete;

  /// Integrates one scan (crop, VoxelGrid, discretised ray casting from scan.origin_world()) and
  /// returns what it changed; the reference stays valid until the next Integrate().
  const ChangeSet& Integrate(const cb::PointScan& scan);
  /// The change set of the last Integrate() (empty before the first).
  const ChangeSet& last_changes() const { return changes_; }

  const octomap::OcTree& tree() const;
  const MapOptions& options() const { return options_; }
  double resolution_m() const { return options_.resolution_m; }

  VoxelState State(const Vec3& p) const;  // unknown outside the tree's key range
  VoxelState State(const octomap::OcTreeKey& key) const;
  /// Leaf key of a point; false when it lies outside the tree's range.
  bool Key(const Vec3& p, octomap::OcTreeKey* key) const;
  Vec3 Center(const octomap::OcTreeKey& key) const;

  /// Sets the box whose volumes are kept incrementally (normally the world's bounds). Until it is
  /// called, the whole map counts. Calling it later recomputes the counters by one tree walk.
  void SetTrackedBounds(const Aabb& bounds);
  const Aabb& tracked_bounds() const { return tracked_bounds_; }
  /// Volumes inside `bounds`: the incremental counters when bounds equal the tracked bounds
  /// (O(1)), else a full tree walk.
  VolumeStats Volumes(const Aabb& bounds) const;
  /// Volumes inside the tracked bounds, O(1).
  VolumeStats TrackedVolumes() const;
  /// The reference: walks every leaf of the tree and clips it to `bounds`.
  VolumeStats VolumesByTreeWalk(const Aabb& bounds) const;

  /// Distance (m) from p to the centre of the nearest occupied leaf voxel, if one lies within
  /// radius_m; radius_m otherwise. Bounded local query: visits the leaves of the cube of half-edge
  /// radius_m around p (pruned leaves included, their nearest fine-voxel centre taken). Cost grows
  /// with (radius/resolution)^3 but not with the map; no state to keep up to date per scan. The
  /// benchmark compares it with dynamicEDT3D for the sim's query pattern.
  double DistanceToObstacle(const Vec3& p, double radius_m) const;

  /// Writes the tree: ".bt" (OctoMap binary, max-likelihood: free/occupied only) or ".ot"
  /// (full probabilities), chosen by the extension; atomically (temporary beside it, then rename).
  /// Throws cb::InputError for another extension or an unwritable directory.
  void Save(const std::string& path) const;

  /// Bytes the tree occupies (octomap's estimate, nodes and child arrays).
  size_t MemoryBytes() const;
  /// Number of scans integrated.
  size_t num_scans() const { return num_scans_; }

 private:
  struct Scratch;
  class Tree;

  void ApplyChange(const octomap::OcTreeKey& key, VoxelState before, VoxelState after);
  double ClippedLeafVolume(const octomap::OcTreeKey& key) const;  // in tracked bounds, m^3

  MapOptions options_;
  std::unique_ptr<Tree> tree_;
  std::unique_ptr<Scratch> scratch_;
  ChangeSet changes_;
  size_t num_scans_ = 0;

  // Incremental volumes in the tracked bounds. Leaves fully inside the bounds are counted as
  // integers (exact); leaves cut by the bounds add their clipped volume.
  Aabb tracked_bounds_;
  bool tracked_everything_ = true;
  long long full_free_ = 0, full_occupied_ = 0;
  double partial_free_m3_ = 0.0, partial_occupied_m3_ = 0.0;
};

/// Volume of scan returns voxelised at a fixed edge (0.5 m by default): the number of distinct
/// voxels that ever held a return, times the voxel volume. This is how the CMU exploration
/// environment counts explored volume; it is reported beside the occupancy map's explored volume
/// (surface_volume_m3 in timeseries.csv) so results can be compared with that line of work. It is
/// not a map: it has no free space and never forgets.
class SurfaceVolume {
 public:
  explicit SurfaceVolume(double voxel_m = 0.5);
  ~SurfaceVolume();
  SurfaceVolume(const SurfaceVolume&) = delete;
  SurfaceVolume& operator=(const SurfaceVolume&) = delete;

  /// Adds the returns (hit = 1) of a scan; misses are ignored. Returns within `max_range_m` of
  /// the sensor only when that is positive.
  void Add(const cb::PointScan& scan, double max_range_m = 0.0);
  size_t num_voxels() const;
  /// How Add() stores the voxels: in 8x8x8 blocks of bits, each block a hash-map entry found
  /// once for a run of returns that fall into it (the default), or, with `plain`, every voxel's code
  /// inserted into a hash set (the plain alternative, for the benchmark and tests). Counts are the
  /// same either way; switch before the first Add().
  void set_plain(bool plain) { plain_ = plain; }
  double volume_m3() const { return static_cast<double>(num_voxels()) * voxel_m_ * voxel_m_ * voxel_m_; }
  double voxel_m() const { return voxel_m_; }

 private:
  struct Set;
  double voxel_m_;
  bool plain_ = false;
  std::unique_ptr<Set> set_;
};

}  // namespace cb::mapping
