#include "mapping/obstacle_points.h"

#include <algorithm>
#include <cmath>

#include "mapping/voxel_key.h"
#include "mapping/voxel_walk.h"

namespace cb::mapping {

std::vector<Vec3> NearbyOccupied(const OccupancyMap& map, const Vec3& p, double half_edge_m) {
  std::vector<Vec3> out;
  const auto& tree = map.tree();
  const octomap::point3d lo(static_cast<float>(p.x() - half_edge_m), static_cast<float>(p.y() - half_edge_m),
                            static_cast<float>(p.z() - half_edge_m));
  const octomap::point3d hi(static_cast<float>(p.x() + half_edge_m), static_cast<float>(p.y() + half_edge_m),
                            static_cast<float>(p.z() + half_edge_m));
  for (auto it = tree.begin_leafs_bbx(lo, hi), end = tree.end_leafs_bbx(); it != end; ++it)
    if (tree.isNodeOccupied(*it)) out.emplace_back(it.getX(), it.getY(), it.getZ());
  return out;
}

void ScanObstacleCodes(const PointScan& scan, const Vec3& p, double resolution_m, double half_edge_m,
                       std::vector<uint64_t>* codes) {
  codes->clear();
  const double inv_res = 1.0 / resolution_m;  // OctoMap's resolution_factor
  const size_t n = std::min(scan.points_world.size(), scan.hit.size());
  uint64_t last = ~uint64_t{0};  // neighbouring returns of a ring mostly share a voxel
  for (size_t i = 0; i < n; ++i) {
    if (scan.hit[i] != PointScan::kReturn) continue;
    const Vec3f& q = scan.points_world[i];
    // The box test in double, as the map's key: a NaN coordinate fails it.
    if (!(std::abs(static_cast<double>(q.x()) - p.x()) <= half_edge_m &&
          std::abs(static_cast<double>(q.y()) - p.y()) <= half_edge_m &&
          std::abs(static_cast<double>(q.z()) - p.z()) <= half_edge_m))
      continue;
    int k[3];
    if (!voxel::KeyOf(inv_res, q.x(), &k[0]) || !voxel::KeyOf(inv_res, q.y(), &k[1]) ||
        !voxel::KeyOf(inv_res, q.z(), &k[2]))
      continue;
    const uint64_t code = PackKeyXMajor(k[0], k[1], k[2]);
    if (code == last) continue;
    last = code;
    codes->push_back(code);
  }
  std::sort(codes->begin(), codes->end());
  codes->erase(std::unique(codes->begin(), codes->end()), codes->end());
}

void AppendScanObstacles(const OccupancyMap& map, const std::vector<uint64_t>& codes, const Vec3& map_box_center,
                         double half_edge_m, std::vector<Vec3>* out) {
  for (const uint64_t code : codes) {
    const octomap::OcTreeKey key = UnpackKeyXMajor(code);
    const Vec3 c = map.Center(key);
    if ((c - map_box_center).cwiseAbs().maxCoeff() <= half_edge_m && map.State(key) == VoxelState::kOccupied) continue;
    out->push_back(c);
  }
}

}  // namespace cb::mapping
