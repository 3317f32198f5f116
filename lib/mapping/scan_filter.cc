#include "mapping/scan_filter.h"

#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cmath>

namespace cb::mapping {

namespace {

void VoxelFilter(std::vector<Vec3f>* points, float leaf_m, pcl::PointCloud<pcl::PointXYZ>::Ptr in,
                 pcl::PointCloud<pcl::PointXYZ>* out) {
  if (points->size() < 2) return;
  in->clear();
  in->reserve(points->size());
  for (const Vec3f& p : *points) in->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setLeafSize(leaf_m, leaf_m, leaf_m);
  grid.setInputCloud(in);
  out->clear();
  grid.filter(*out);
  points->clear();
  points->reserve(out->size());
  for (const auto& q : *out) points->emplace_back(q.x, q.y, q.z);
}

}  // namespace

void FilterScan(const PointScan& scan, const MapOptions& options, FilteredScan* out) {
  out->origin = scan.origin_world();
  out->endpoints.clear();
  out->clear_ends.clear();
  out->cropped = 0;
  const Vec3f o = out->origin.cast<float>();
  const double insert = options.insert_range_m;
  const size_t n = std::min(scan.points_world.size(), scan.hit.size());
  out->cropped += scan.size() - n;
  for (size_t i = 0; i < n; ++i) {
    if (scan.hit[i] == PointScan::kNoReturn) {  // dropout or below min range: no information
      ++out->cropped;
      continue;
    }
    // Range and clearing end in OctoMap's own arithmetic (computeUpdate: the float vector's norm
    // in double, the direction normalised in float), so that without the voxel filter the map is
    // OctoMap's stock update exactly.
    const Vec3f d = scan.points_world[i] - o;
    const double r = std::sqrt(static_cast<double>(d.x() * d.x() + d.y() * d.y() + d.z() * d.z()));
    if (!std::isfinite(r) || r < options.crop_min_range_m || r > options.crop_max_range_m ||
        r <= 0.0) {
      ++out->cropped;
      continue;
    }
    if (scan.hit[i] == PointScan::kReturn && r <= insert) {
      out->endpoints.push_back(scan.points_world[i]);
    } else if (r <= insert) {  // a miss within the insertion range clears up to its point
      out->clear_ends.push_back(scan.points_world[i]);
    } else {
      const Vec3f dir = d / static_cast<float>(r);
      out->clear_ends.push_back(o + dir * static_cast<float>(insert));
    }
  }
  out->raw_endpoints = out->endpoints;
  out->raw_clear_ends = out->clear_ends;
  if (!options.voxel_filter) return;
  const float leaf = static_cast<float>(options.voxel_leaf_m());
  auto in = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  pcl::PointCloud<pcl::PointXYZ> filtered;
  VoxelFilter(&out->endpoints, leaf, in, &filtered);
  VoxelFilter(&out->clear_ends, leaf, in, &filtered);
}

}  // namespace cb::mapping
