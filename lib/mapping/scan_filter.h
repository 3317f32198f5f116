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
};

/// Crops by range, splits returns from clearing rays, keeps both as raw_*, and (when
/// options.voxel_filter) runs PCL's VoxelGrid with leaf options.voxel_leaf_m() over each of the two
/// sets. Deterministic.
void FilterScan(const PointScan& scan, const MapOptions& options, FilteredScan* out);

}  // namespace cb::mapping
