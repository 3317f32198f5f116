// Internal to the mapping module: the PCL stage in front of OctoMap (crop by range, VoxelGrid).
// Kept behind a PCL-free header: PCL's slow headers (and its Eigen ABI) stay in pcl_voxel_grid.cc.
// Not a public API: OccupancyMap::Integrate is the way in.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/geometry.h"
#include "core/point_scan.h"
#include "mapping/map_options.h"

namespace cb::mapping {

/// Buffers of VoxelGridCentroids, kept between scans.
struct VoxelGridScratch {
  std::vector<uint32_t> leaf;  // each point's leaf index (PCL's idx)
  std::vector<int32_t> slot;   // dense path: leaf index -> its slot in `sums`, -1 if none
  struct Sum {
    double x, y, z;
    uint32_t count;
    uint32_t leaf;
  };
  std::vector<Sum> sums;        // one per occupied leaf, in order of first point
  std::vector<uint64_t> order;  // (leaf index << 32 | slot), sorted: the output order
  std::vector<uint64_t> keyed;  // sorted path: (leaf index << 32 | point index)
  std::vector<Vec3f> out;
};

/// A scan reduced to what ray casting needs, in the world frame.
struct FilteredScan {
  Vec3 origin = Vec3::Zero();
  /// Returns within insert_range_m: their voxel is marked occupied, the ray to them cleared.
  std::vector<Vec3f> endpoints;
  /// Ends of clearing rays: misses and returns beyond insert_range_m, cut at
  /// min(range, insert_range_m). The ray up to (not including) the end voxel is cleared.
  std::vector<Vec3f> clear_ends;
  /// The two sets before the VoxelGrid (equal to the above when the filter is off): the occupied
  /// voxels are those of every return, and every ray clears the tail of its length (see
  /// MapOptions::ray_tail_voxels).
  std::vector<Vec3f> raw_endpoints;
  std::vector<Vec3f> raw_clear_ends;
  size_t cropped = 0;  // points dropped by the crop (or not finite)
  VoxelGridScratch grid_scratch, grid_scratch_clear;
};

/// PCL's VoxelGrid (leaf edge leaf_m, its default settings) over the points: one point per
/// occupied leaf, the centroid of the leaf's points, in PCL's output order. This is
/// pcl::VoxelGrid<pcl::PointXYZ>::filter itself, through a PointCloud copy of the points.
void PclVoxelGrid(std::vector<Vec3f>* points, float leaf_m);

/// The same filter without the PointCloud copies and without the sort of every point: PCL
/// 1.13's leaves (its bounding box, leaf indices and output order, ascending leaf index; its
/// non-finite and index-overflow cases), each point added to its leaf's sum in one pass (a dense
/// leaf table when the box has at most kDenseLeaves leaves, else a sort of (leaf, point) pairs).
/// The centroid differs from PCL's in the last bits: PCL sums a leaf's points in float in the
/// order its unstable integer_sort leaves them, which depends on every other point of the cloud;
/// here the sum is in double over the points in input order, and the mean rounded once to float
/// (within an ulp of the exact mean; tests/mapping VoxelGridCentroids). FilterScan uses it.
void VoxelGridCentroids(std::vector<Vec3f>* points, float leaf_m, VoxelGridScratch* scratch);

/// The largest leaf box VoxelGridCentroids indexes densely (4 bytes a leaf; at 0.3 m the 10 m
/// insertion sphere's box is about 70^3 = 0.34 M leaves).
inline constexpr int64_t kDenseLeaves = int64_t{1} << 22;

/// Crops by range, splits returns from clearing rays, keeps both as raw_*, and (when
/// options.voxel_filter) runs PCL's VoxelGrid with leaf options.voxel_leaf_m() over each of the two
/// sets (VoxelGridCentroids). With `parallel`, the two sets are filtered at the same time
/// (tbb::parallel_invoke, in the caller's task arena); the output is the same. Deterministic.
void FilterScan(const PointScan& scan, const MapOptions& options, FilteredScan* out, bool parallel = false);

}  // namespace cb::mapping
