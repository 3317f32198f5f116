// The obstacle points the controller's potential field is built from: occupied voxel centres in a
// cube around the vehicle, from the map and, while a map update is still running beside the flight
// (timing.map_pipeline), from the newest scan's returns, keyed the way the map will key them.
// Reads only; it does not change the map.
#pragma once

#include <cstdint>
#include <vector>

#include "core/geometry.h"
#include "core/point_scan.h"
#include "mapping/occupancy_map.h"

namespace cb::mapping {

/// Centres of the map's occupied leaves that overlap the cube of half-edge `half_edge_m` around p,
/// in the octree's leaf iteration order.
std::vector<Vec3> NearbyOccupied(const OccupancyMap& map, const Vec3& p, double half_edge_m);

/// The voxels of a scan's returns within `half_edge_m` of p (each coordinate), each once, as sorted
/// x-major codes (PackKeyXMajor), keyed as the map keys a return (voxel::KeyOf is OctoMap's
/// coordToKeyChecked of the float point). Reads only the scan, so it can run before a pending map
/// update is joined.
void ScanObstacleCodes(const PointScan& scan, const Vec3& p, double resolution_m, double half_edge_m,
                       std::vector<uint64_t>* codes);

/// Appends to `out` the centres of the voxels of ScanObstacleCodes, the way the map will mark them
/// occupied, except those the map already holds as occupied inside the cube of half-edge
/// `half_edge_m` around `map_box_center` that NearbyOccupied drew `out`'s map points from (a point
/// in both would count twice). Reads the map: no update may be running.
void AppendScanObstacles(const OccupancyMap& map, const std::vector<uint64_t>& codes, const Vec3& map_box_center,
                         double half_edge_m, std::vector<Vec3>* out);

}  // namespace cb::mapping
