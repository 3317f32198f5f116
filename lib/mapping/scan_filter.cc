#include "mapping/scan_filter.h"

#include <tbb/parallel_invoke.h>

#include <boost/sort/spreadsort/integer_sort.hpp>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace cb::mapping {

namespace {

// floorf(y) as a float, without the libm call for |y| < 2^31 (std::floor exactly).
inline float FloorF(float y) {
  if (!(std::abs(y) < 2147483520.0f)) return std::floor(y);
  const int i = static_cast<int>(y);
  return static_cast<float>(i - (static_cast<float>(i) > y ? 1 : 0));
}

}  // namespace

void VoxelGridCentroids(std::vector<Vec3f>* points, float leaf_m, VoxelGridScratch* scratch) {
  // The leaves are pcl::VoxelGrid<PointXYZ>::applyFilter's (PCL 1.13, the filter's defaults: no
  // field limits, downsample_all_data, min_points_per_voxel 0), in its float arithmetic: the
  // bounding box, each point's leaf index idx = i0 + i1 * div0 + i2 * div0 * div1 from the floor of
  // p * (1 / leaf) less the box's minimum leaf, and the output ordered by idx. Only the centroid
  // arithmetic is ours: PCL sums in float in the order its unstable sort of every point leaves,
  // and that sort is a large part of the filter's time (apps/bench times both on the cave scans).
  const size_t n = points->size();
  if (n < 2) return;
  if (n > std::numeric_limits<uint32_t>::max()) return PclVoxelGrid(points, leaf_m);
  const float inv = 1.0f / leaf_m;  // inverse_leaf_size_ = Ones / leaf_size_
  float min_p[3], max_p[3];
  for (int i = 0; i < 3; ++i) {
    min_p[i] = std::numeric_limits<float>::max();
    max_p[i] = std::numeric_limits<float>::lowest();
  }
  static_assert(sizeof(Vec3f) == 3 * sizeof(float), "Vec3f must be three packed floats");
  const float* xyz = points->data()->data();
  // One pass without an early exit (so it has no branch): the box, and whether every coordinate
  // is finite (v - v is 0 for a finite v, NaN otherwise), as Vec3f::allFinite tests.
  bool finite = true;
  for (size_t j = 0; j < n; ++j) {
    for (int i = 0; i < 3; ++i) {
      const float v = xyz[3 * j + i];
      finite &= (v - v) == 0.0f;
      min_p[i] = v < min_p[i] ? v : min_p[i];  // std::min(min_p, v)
      max_p[i] = max_p[i] < v ? v : max_p[i];  // std::max(max_p, v)
    }
  }
  if (!finite) {
    // PCL's non-dense handling: points with a non-finite coordinate are skipped, the box and the
    // leaves are those of the others.
    points->erase(std::remove_if(points->begin(), points->end(), [](const Vec3f& p) { return !p.allFinite(); }),
                  points->end());
    if (points->size() >= 2) VoxelGridCentroids(points, leaf_m, scratch);
    return;
  }
  int64_t cells = 1;
  for (int i = 0; i < 3; ++i) cells *= static_cast<int64_t>((max_p[i] - min_p[i]) * inv) + 1;
  if (cells > static_cast<int64_t>(std::numeric_limits<int32_t>::max())) return;  // PCL: output = input
  int min_b[3], div_b[3];
  for (int i = 0; i < 3; ++i) {
    min_b[i] = static_cast<int>(FloorF(min_p[i] * inv));
    div_b[i] = static_cast<int>(FloorF(max_p[i] * inv)) - min_b[i] + 1;
  }
  const int mul1 = div_b[0], mul2 = div_b[0] * div_b[1];
  std::vector<uint32_t>& leaf = scratch->leaf;
  leaf.resize(n);
  // FloorF's fast path holds for every point when it holds for the box's corners (p * inv is
  // monotonic in p): then the loop has no branch. Otherwise FloorF per point.
  bool fast = true;
  for (int i = 0; i < 3; ++i)
    fast = fast && std::abs(min_p[i] * inv) < 2147483520.0f && std::abs(max_p[i] * inv) < 2147483520.0f;
  const float min_f[3] = {static_cast<float>(min_b[0]), static_cast<float>(min_b[1]), static_cast<float>(min_b[2])};
  uint32_t* out_leaf = leaf.data();
  // FloorF without its guard: truncate, one down where that rounded up.
  auto floor_fast = [](float y) {
    const int t = static_cast<int>(y);
    return static_cast<float>(t - (static_cast<float>(t) > y ? 1 : 0));
  };
  auto fill = [&](auto floor_f) {
    for (size_t j = 0; j < n; ++j) {
      const int i0 = static_cast<int>(floor_f(xyz[3 * j] * inv) - min_f[0]);
      const int i1 = static_cast<int>(floor_f(xyz[3 * j + 1] * inv) - min_f[1]);
      const int i2 = static_cast<int>(floor_f(xyz[3 * j + 2] * inv) - min_f[2]);
      out_leaf[j] = static_cast<uint32_t>(i0 + i1 * mul1 + i2 * mul2);
    }
  };
  if (fast)
    fill(floor_fast);
  else
    fill(FloorF);
  // Per leaf, the double sum of its points in input order; the mean is rounded once to float.
  std::vector<Vec3f>& out = scratch->out;
  out.clear();
  auto centroid = [](double x, double y, double z, uint32_t count) {
    const double c = static_cast<double>(count);
    return Vec3f(static_cast<float>(x / c), static_cast<float>(y / c), static_cast<float>(z / c));
  };
  const int64_t dense_cells = int64_t{div_b[0]} * div_b[1] * div_b[2];
  if (dense_cells <= kDenseLeaves) {
    // A leaf table over the box: consecutive points of a scan mostly share a leaf, so the table
    // is read once per run of points. Its entries are -1 between calls.
    std::vector<int32_t>& slot = scratch->slot;
    if (slot.size() < static_cast<size_t>(dense_cells)) slot.resize(static_cast<size_t>(dense_cells), -1);
    std::vector<VoxelGridScratch::Sum>& sums = scratch->sums;
    sums.clear();
    uint32_t last = std::numeric_limits<uint32_t>::max();
    VoxelGridScratch::Sum* sum = nullptr;
    for (size_t j = 0; j < n; ++j) {
      if (out_leaf[j] != last) {
        last = out_leaf[j];
        int32_t& s = slot[last];
        if (s < 0) {
          s = static_cast<int32_t>(sums.size());
          sums.push_back({0.0, 0.0, 0.0, 0, last});
        }
        sum = &sums[static_cast<size_t>(s)];
      }
      sum->x += xyz[3 * j];
      sum->y += xyz[3 * j + 1];
      sum->z += xyz[3 * j + 2];
      ++sum->count;
    }
    std::vector<uint64_t>& order = scratch->order;
    order.clear();
    for (size_t k = 0; k < sums.size(); ++k) {
      order.push_back(uint64_t{sums[k].leaf} << 32 | static_cast<uint32_t>(k));
      slot[sums[k].leaf] = -1;  // leaves the table as it found it
    }
    std::sort(order.begin(), order.end());
    for (const uint64_t o : order) {
      const VoxelGridScratch::Sum& s = sums[static_cast<uint32_t>(o)];
      out.push_back(centroid(s.x, s.y, s.z, s.count));
    }
  } else {
    // A box too large for the table: (leaf, point) pairs sorted, so each leaf's points are again
    // summed in input order.
    std::vector<uint64_t>& keyed = scratch->keyed;
    keyed.resize(n);
    for (size_t j = 0; j < n; ++j) keyed[j] = uint64_t{out_leaf[j]} << 32 | static_cast<uint32_t>(j);
    boost::sort::spreadsort::integer_sort(keyed.begin(), keyed.end());
    for (size_t first = 0; first < n;) {
      const uint64_t leaf_of = keyed[first] >> 32;
      double x = 0.0, y = 0.0, z = 0.0;
      uint32_t count = 0;
      size_t k = first;
      for (; k < n && keyed[k] >> 32 == leaf_of; ++k) {
        const size_t j = static_cast<uint32_t>(keyed[k]);
        x += xyz[3 * j];
        y += xyz[3 * j + 1];
        z += xyz[3 * j + 2];
        ++count;
      }
      out.push_back(centroid(x, y, z, count));
      first = k;
    }
  }
  points->swap(out);
}

void FilterScan(const PointScan& scan, const MapOptions& options, FilteredScan* out, bool parallel) {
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
    if (!std::isfinite(r) || r < options.crop_min_range_m || r > options.crop_max_range_m || r <= 0.0) {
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
  auto returns = [&] { VoxelGridCentroids(&out->endpoints, leaf, &out->grid_scratch); };
  auto clears = [&] { VoxelGridCentroids(&out->clear_ends, leaf, &out->grid_scratch_clear); };
  if (parallel) {
    tbb::parallel_invoke(returns, clears);
  } else {
    returns();
    clears();
  }
}

}  // namespace cb::mapping
