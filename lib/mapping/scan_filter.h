// Internal to the mapping module: the PCL stage in front of OctoMap (crop by range, VoxelGrid).
// Kept behind a PCL-free header so PCL's slow headers are compiled in scan_filter.cc only.
// Not a public API: OccupancyMap::Integrate is the way in.
#pragma once

#include <cstddef>
#include <vector>

#include "core/geometry.h"
#include "core/point_scan.h"
#include "mapping/map_options.h"

namespace cb::mapping {

/// pcl/filters/impl/voxel_grid.hpp's cloud_point_index_idx: the same layout and order, so that
/// boost's integer_sort permutes it exactly as in PCL.
struct LeafIndex {
  unsigned int idx;
  unsigned int cloud_point_index;
  LeafIndex() = default;
  LeafIndex(unsigned int i, unsigned int c) : idx(i), cloud_point_index(c) {}
  bool operator<(const LeafIndex& p) const { return idx < p.idx; }
};

/// Buffers of VoxelGridCentroids, kept between scans.
struct VoxelGridScratch {
  std::vector<LeafIndex> index;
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

/// The same filter without the PointCloud copies, PCL's indices vector and libm floor calls: PCL
/// 1.13's VoxelGrid::applyFilter replayed step for step in the same float arithmetic (bounding box,
/// leaf indices, boost's integer_sort, per-leaf float sums in sorted order), so the output is
/// PclVoxelGrid's bit for bit (tests/mapping VoxelGridCentroids; apps/bench/mapping_bench.cc).
/// FilterScan uses it.
void VoxelGridCentroids(std::vector<Vec3f>* points, float leaf_m, VoxelGridScratch* scratch);

/// Crops by range, splits returns from clearing rays, keeps both as raw_*, and (when
/// options.voxel_filter) runs PCL's VoxelGrid with leaf options.voxel_leaf_m() over each of the two
/// sets (VoxelGridCentroids). With `parallel`, the two sets are filtered at the same time
/// (tbb::parallel_invoke, in the caller's task arena); the output is the same. Deterministic.
void FilterScan(const PointScan& scan, const MapOptions& options, FilteredScan* out, bool parallel = false);

}  // namespace cb::mapping
