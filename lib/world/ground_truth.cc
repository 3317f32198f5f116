#include "world/ground_truth.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>

#include "core/error.h"

namespace cb::world {

bool GroundTruth::VoxelOf(const Vec3& p, Eigen::Vector3i* ijk) const {
  const Vec3 q = (p - origin) / resolution_m;
  const Eigen::Vector3i c(static_cast<int>(std::floor(q.x())), static_cast<int>(std::floor(q.y())),
                          static_cast<int>(std::floor(q.z())));
  if ((c.array() < 0).any() || (c.array() >= dims.array()).any()) return false;
  *ijk = c;
  return true;
}

GroundTruth::Cell GroundTruth::At(const Vec3& p) const {
  Eigen::Vector3i c;
  if (!VoxelOf(p, &c)) return kSolid;
  return static_cast<Cell>(cells[Index(c.x(), c.y(), c.z())]);
}

namespace {

// All hit distances along a ray (origin outside the grid, direction unit), in increasing order.
// After each hit the ray restarts just past it; a restart margin of 1e-4 m merges the duplicate
// hits Embree may report on an edge shared by two triangles.
void AllHits(const EmbreeScene& scene, const Vec3f& org, const Vec3f& dir, float t_max,
             std::vector<float>* hits) {
  hits->clear();
  float t = 0.0f;
  for (int guard = 0; guard < 100000; ++guard) {
    const RayHit h = scene.Intersect(org, dir, t, t_max);
    if (!h.hit) break;
    hits->push_back(h.distance_m);
    t = h.distance_m + 1e-4f;
  }
}

}  // namespace

GroundTruth ComputeGroundTruth(const World& world, const EmbreeScene& scene, double resolution_m) {
  if (!(resolution_m > 0.0) || !std::isfinite(resolution_m))
    throw InputError(world.file, "resolution_m", "expected a number > 0 (got " + std::to_string(resolution_m) + ")");
  GroundTruth gt;
  gt.resolution_m = resolution_m;
  const double r = resolution_m;
  // Align to multiples of the resolution, covering the bounds.
  const Vec3 lo = (world.bounds.min / r).array().floor() * r;
  const Vec3 hi = (world.bounds.max / r).array().ceil() * r;
  gt.origin = lo;
  gt.dims = ((hi - lo) / r).array().round().cast<int>().max(1);
  const Eigen::Vector3i d = gt.dims;
  const size_t n = static_cast<size_t>(d.x()) * d.y() * d.z();
  std::vector<uint8_t> votes(n, 0);

  // Parity along each axis: a column of voxel centres is one ray, started outside the mesh's box.
  const Aabb mb = world.mesh.Bounds();
  for (int axis = 0; axis < 3; ++axis) {
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    const double start = std::min(mb.min[axis], lo[axis]) - 1.0;
    const double end = std::max(mb.max[axis], hi[axis]) + 1.0;
    tbb::parallel_for(tbb::blocked_range<int>(0, d[v]), [&](const tbb::blocked_range<int>& range) {
      std::vector<float> hits;
      for (int b = range.begin(); b < range.end(); ++b)
        for (int a = 0; a < d[u]; ++a) {
          Vec3 o = Vec3::Zero();
          o[axis] = start;
          o[u] = lo[u] + (a + 0.5) * r;
          o[v] = lo[v] + (b + 0.5) * r;
          Vec3f dir = Vec3f::Zero();
          dir[axis] = 1.0f;
          AllHits(scene, o.cast<float>(), dir, static_cast<float>(end - start), &hits);
          size_t h = 0;
          for (int c = 0; c < d[axis]; ++c) {
            const double t = lo[axis] + (c + 0.5) * r - start;
            while (h < hits.size() && hits[h] < t) ++h;
            if (h % 2 == 1) {
              Eigen::Vector3i ijk;
              ijk[axis] = c;
              ijk[u] = a;
              ijk[v] = b;
              // Each voxel lies on exactly one column per axis: writes are disjoint.
              votes[gt.Index(ijk.x(), ijk.y(), ijk.z())] += 1;
            }
          }
        }
    });
  }
  gt.cells.assign(n, GroundTruth::kSolid);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n), [&](const tbb::blocked_range<size_t>& range) {
    for (size_t c = range.begin(); c < range.end(); ++c)
      gt.cells[c] = votes[c] >= 2 ? GroundTruth::kFree : GroundTruth::kSolid;
  });
  for (uint8_t c : gt.cells) gt.free_voxels += c != GroundTruth::kSolid;

  Eigen::Vector3i s;
  if (!gt.VoxelOf(world.start.position(), &s))
    throw InputError(world.file, "start", "the start is outside the ground-truth grid");
  if (gt.cells[gt.Index(s.x(), s.y(), s.z())] != GroundTruth::kFree)
    throw InputError(world.file, "start", "the start is not inside the cave's free space (it lies in rock, or the mesh is not closed)");

  // 6-connected flood fill (breadth-first, sequential: the order is fixed).
  std::vector<int64_t> queue;
  queue.reserve(1 << 16);
  const auto push = [&](int i, int j, int k) {
    const size_t c = gt.Index(i, j, k);
    if (gt.cells[c] != GroundTruth::kFree) return;
    gt.cells[c] = GroundTruth::kReachable;
    queue.push_back(static_cast<int64_t>(c));
  };
  push(s.x(), s.y(), s.z());
  const int64_t sx = d.x(), sxy = static_cast<int64_t>(d.x()) * d.y();
  for (size_t q = 0; q < queue.size(); ++q) {
    const int64_t c = queue[q];
    const int k = static_cast<int>(c / sxy);
    const int j = static_cast<int>((c % sxy) / sx);
    const int i = static_cast<int>(c % sx);
    if (i > 0) push(i - 1, j, k);
    if (i + 1 < d.x()) push(i + 1, j, k);
    if (j > 0) push(i, j - 1, k);
    if (j + 1 < d.y()) push(i, j + 1, k);
    if (k > 0) push(i, j, k - 1);
    if (k + 1 < d.z()) push(i, j, k + 1);
  }
  gt.reachable_voxels = static_cast<int64_t>(queue.size());
  gt.volume_m3 = gt.reachable_voxels * r * r * r;
  return gt;
}

}  // namespace cb::world
