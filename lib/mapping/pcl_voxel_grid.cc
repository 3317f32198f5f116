// pcl::VoxelGrid itself, the reference VoxelGridCentroids is tested and benchmarked against (and
// its path for clouds of more than 2^32 points). The only translation unit that includes PCL.
//
// Compiled for the compiler's default ISA whatever CAVEBENCH_ARCH is (lib/mapping/CMakeLists.txt):
// PCL's classes hold fixed-size Eigen members, whose alignment follows the ISA (16 bytes for
// Debian's x86-64 build of PCL, 32 with AVX), so PCL's headers compiled for x86-64-v3 disagree
// with the library about their layout and alignment (PclVoxelGrid crashed in free() that way).
// Only std::vector<Vec3f> (no alignment) crosses this file's interface.
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "mapping/scan_filter.h"

namespace cb::mapping {

void PclVoxelGrid(std::vector<Vec3f>* points, float leaf_m) {
  if (points->size() < 2) return;
  auto in = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  in->reserve(points->size());
  for (const Vec3f& p : *points) in->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setLeafSize(leaf_m, leaf_m, leaf_m);
  grid.setInputCloud(in);
  pcl::PointCloud<pcl::PointXYZ> out;
  grid.filter(out);
  points->clear();
  points->reserve(out.size());
  for (const auto& q : out) points->emplace_back(q.x, q.y, q.z);
}

}  // namespace cb::mapping
