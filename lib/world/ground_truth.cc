#include "world/ground_truth.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <map>
#include <stdexcept>

#include "core/error.h"
#include "world/mesh_io.h"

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
  return Get(c.x(), c.y(), c.z());
}

BrickedGrid BrickedGrid::Uniform(const Eigen::Vector3i& dims, uint8_t value) {
  return Build(dims, [value](const Eigen::Vector3i&, uint8_t* out) { std::fill_n(out, kBrickCells, value); });
}

BrickedGrid BrickedGrid::Build(const Eigen::Vector3i& dims,
                               const std::function<void(const Eigen::Vector3i& brick_min, uint8_t* out)>& fill) {
  constexpr int e = 1 << kShift;
  BrickedGrid g;
  g.dims_ = dims.cwiseMax(0);
  g.bricks_ = (g.dims_.array() + (e - 1)) / e;
  const int layers = g.bricks_.z();
  const size_t per_layer = static_cast<size_t>(g.bricks_.x()) * g.bricks_.y();
  g.table_.assign(per_layer * layers, 0);
  // Each layer of bricks (one brick high) is packed on its own, its stored bricks numbered from 0
  // in x-fastest order; the layers' pools are then joined in order and their indices offset, so
  // the result is the same for any thread count.
  std::vector<std::vector<uint8_t>> pools(static_cast<size_t>(layers));
  tbb::parallel_for(tbb::blocked_range<int>(0, layers), [&](const tbb::blocked_range<int>& range) {
    std::array<uint8_t, kBrickCells> brick;
    for (int bz = range.begin(); bz < range.end(); ++bz) {
      std::vector<uint8_t>& pool = pools[static_cast<size_t>(bz)];
      for (int by = 0; by < g.bricks_.y(); ++by)
        for (int bx = 0; bx < g.bricks_.x(); ++bx) {
          const Eigen::Vector3i lo(bx * e, by * e, bz * e);
          fill(lo, brick.data());
          // Voxels past the grid's far faces are not part of it: they take the brick's first value,
          // so that they never keep a brick from being uniform.
          const Eigen::Vector3i n = (g.dims_ - lo).cwiseMin(e);
          bool uniform = true;
          for (int z = 0; z < e; ++z)
            for (int y = 0; y < e; ++y)
              for (int x = 0; x < e; ++x) {
                uint8_t& v = brick[static_cast<size_t>((z * e + y) * e + x)];
                if (x >= n.x() || y >= n.y() || z >= n.z()) v = brick[0];
                uniform = uniform && v == brick[0];
              }
          uint32_t& entry = g.table_[bz * per_layer + static_cast<size_t>(by) * g.bricks_.x() + bx];
          if (uniform) {
            entry = kUniform | brick[0];
          } else {
            entry = static_cast<uint32_t>(pool.size() / kBrickCells);
            pool.insert(pool.end(), brick.begin(), brick.end());
          }
        }
    }
  });
  size_t total = 0;
  for (const auto& pool : pools) total += pool.size() / kBrickCells;
  if (total >= kUniform) throw std::length_error("BrickedGrid: more than 2^31 stored bricks");
  size_t stored = 0;
  for (int bz = 0; bz < layers; ++bz) {
    for (size_t b = 0; b < per_layer; ++b) {
      uint32_t& entry = g.table_[bz * per_layer + b];
      if (!(entry & kUniform)) entry += static_cast<uint32_t>(stored);
    }
    stored += pools[static_cast<size_t>(bz)].size() / kBrickCells;
  }
  g.pool_.reserve(stored * kBrickCells);
  for (auto& pool : pools) {
    g.pool_.insert(g.pool_.end(), pool.begin(), pool.end());
    std::vector<uint8_t>().swap(pool);
  }
  return g;
}

namespace {

// The per-voxel byte of ComputeGroundTruth: a triangle touches the voxel (kTouched); its centre
// lies too close to the mesh to take part in the flood (kNotClear, step 4); it joins the reachable space next
// to the flood (kAccept); from bit kVoteShift, its parity votes (0-3: on how many axes a column
// through its centre crossed the mesh an odd number of times before it); and it is reachable
// (kReached).
constexpr uint8_t kTouched = 1, kNotClear = 2, kAccept = 4;
constexpr int kVoteShift = 3;
constexpr uint8_t kVoteMask = 3 << kVoteShift, kReached = 32;

// All hit distances along a ray (origin outside the grid, direction unit), in increasing order.
// After each hit the ray restarts just past it; a restart margin of 1e-4 m merges the duplicate
// hits Embree may report on an edge shared by two triangles.
void AllHits(const EmbreeScene& scene, const Vec3f& org, const Vec3f& dir, float t_max, std::vector<float>* hits) {
  hits->clear();
  float t = 0.0f;
  for (int guard = 0; guard < 100000; ++guard) {
    const RayHit h = scene.Intersect(org, dir, t, t_max);
    if (!h.hit) break;
    hits->push_back(h.distance_m);
    t = h.distance_m + 1e-4f;
  }
}

// Triangle / axis-aligned box overlap (Akenine-Moeller's separating axis test, in double): the
// box's 3 axes, the triangle's normal and the 9 edge cross products. The box is closed: touching
// counts as overlap.
bool TriangleBoxOverlap(const Vec3& centre, double half, const Vec3& a0, const Vec3& b0, const Vec3& c0) {
  const Vec3 v0 = a0 - centre, v1 = b0 - centre, v2 = c0 - centre;
  const Vec3 e[3] = {v1 - v0, v2 - v1, v0 - v2};
  for (int ax = 0; ax < 3; ++ax) {
    const double lo = std::min({v0[ax], v1[ax], v2[ax]}), hi = std::max({v0[ax], v1[ax], v2[ax]});
    if (lo > half || hi < -half) return false;
  }
  const Vec3 n = e[0].cross(e[1]);
  {
    const double d = n.dot(v0);
    const double rad = half * n.cwiseAbs().sum();
    if (d > rad || d < -rad) return false;
  }
  for (int i = 0; i < 3; ++i)
    for (int ax = 0; ax < 3; ++ax) {
      Vec3 unit = Vec3::Zero();
      unit[ax] = 1.0;
      const Vec3 axis = unit.cross(e[i]);
      const double p0 = axis.dot(v0), p1 = axis.dot(v1), p2 = axis.dot(v2);
      const double rad = half * axis.cwiseAbs().sum();
      if (std::min({p0, p1, p2}) > rad || std::max({p0, p1, p2}) < -rad) return false;
    }
  return true;
}

// True when the segment from a to b crosses (or touches) the mesh.
bool Blocked(const EmbreeScene& scene, const Vec3& a, const Vec3& b) {
  const Vec3 d = b - a;
  const double len = d.norm();
  if (len == 0.0) return false;
  return scene.Intersect(a.cast<float>(), (d / len).cast<float>(), 0.0f, static_cast<float>(len)).hit;
}

// The vote of ray parity along x, y and z at one point: inside when at least two rays from outside
// the box cross the mesh an odd number of times.
bool ParityInside(const EmbreeScene& scene, const Aabb& box, const Vec3& p) {
  int votes = 0;
  std::vector<float> hits;
  for (int axis = 0; axis < 3; ++axis) {
    Vec3 o = p;
    o[axis] = box.min[axis] - 1.0;
    Vec3f dir = Vec3f::Zero();
    dir[axis] = 1.0f;
    AllHits(scene, o.cast<float>(), dir, static_cast<float>(p[axis] - o[axis]), &hits);
    votes += hits.size() % 2;
  }
  return votes >= 2;
}

// Whether every edge of the mesh (vertices joined by position) is used by exactly two triangles.
bool IsClosed(const TriangleMesh& mesh) {
  std::map<std::array<float, 3>, int> ids;
  std::vector<int> id(mesh.vertices.size());
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Vec3f& v = mesh.vertices[i];
    id[i] = ids.emplace(std::array<float, 3>{v.x() + 0.0f, v.y() + 0.0f, v.z() + 0.0f}, static_cast<int>(ids.size()))
                .first->second;
  }
  std::map<std::pair<int, int>, int> uses;
  for (const auto& t : mesh.triangles) {
    const int a = id[t[0]], b = id[t[1]], c = id[t[2]];
    if (a == b || b == c || a == c) continue;
    ++uses[std::minmax(a, b)];
    ++uses[std::minmax(b, c)];
    ++uses[std::minmax(c, a)];
  }
  for (const auto& [e, n] : uses)
    if (n != 2) return false;
  return !uses.empty();
}

// The cells from the per-voxel bytes: reachable; else free when parity puts the centre on the
// start's side of the mesh (inside it for a start it encloses, outside it, outside every closed
// solid, otherwise); else solid. Then the counts: the reachable voxels, the free ones, and the
// reachable ones on the grid's faces.
void Tally(const std::vector<uint8_t>& flags, GroundTruth* gt) {
  const Eigen::Vector3i d = gt->dims;
  const bool enclosed = gt->start_enclosed;
  const auto cell = [&](size_t c) {
    if (flags[c] & kReached) return GroundTruth::kReachable;
    return (((flags[c] & kVoteMask) >> kVoteShift) >= 2) == enclosed ? GroundTruth::kFree : GroundTruth::kSolid;
  };
  gt->cells = BrickedGrid::Build(d, [&](const Eigen::Vector3i& lo, uint8_t* out) {
    constexpr int e = 1 << BrickedGrid::kShift;
    const Eigen::Vector3i n = (d - lo).cwiseMin(e);
    for (int z = 0; z < n.z(); ++z)
      for (int y = 0; y < n.y(); ++y)
        for (int x = 0; x < n.x(); ++x) out[(z * e + y) * e + x] = cell(gt->Index(lo.x() + x, lo.y() + y, lo.z() + z));
  });
  gt->reachable_voxels = gt->free_voxels = 0;
  for (size_t c = 0; c < flags.size(); ++c) {
    const GroundTruth::Cell v = cell(c);
    gt->reachable_voxels += v == GroundTruth::kReachable;
    gt->free_voxels += v != GroundTruth::kSolid;
  }
  gt->reachable_at_bounds = 0;
  for (int k = 0; k < d.z(); ++k)
    for (int j = 0; j < d.y(); ++j)
      for (int i = 0; i < d.x(); ++i) {
        const bool face = i == 0 || j == 0 || k == 0 || i == d.x() - 1 || j == d.y() - 1 || k == d.z() - 1;
        if (face && (flags[gt->Index(i, j, k)] & kReached)) ++gt->reachable_at_bounds;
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
  const TriangleMesh& mesh = world.mesh;

  // One byte per voxel holds what the stages below find (see kTouched): this byte and the bricked
  // result (at most a byte per voxel, mostly far less) are all the memory the computation takes
  // per voxel, besides the flood's queue.
  // 1. Surface voxels: every voxel a triangle touches (exact test against the closed cube).
  std::vector<uint8_t> surface(n, 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, mesh.triangles.size()), [&](const tbb::blocked_range<size_t>& range) {
    for (size_t t = range.begin(); t < range.end(); ++t) {
      const Vec3 a = mesh.vertices[mesh.triangles[t][0]].cast<double>();
      const Vec3 b = mesh.vertices[mesh.triangles[t][1]].cast<double>();
      const Vec3 c = mesh.vertices[mesh.triangles[t][2]].cast<double>();
      const Vec3 tmin = a.cwiseMin(b).cwiseMin(c), tmax = a.cwiseMax(b).cwiseMax(c);
      Eigen::Vector3i i0, i1;
      bool outside = false;
      for (int ax = 0; ax < 3; ++ax) {
        // A point on a voxel face belongs to both voxels: the range includes either.
        i0[ax] = std::max(0, static_cast<int>(std::ceil((tmin[ax] - lo[ax]) / r)) - 1);
        i1[ax] = std::min(d[ax] - 1, static_cast<int>(std::floor((tmax[ax] - lo[ax]) / r)));
        outside = outside || i0[ax] > i1[ax];
      }
      if (outside) continue;
      for (int k = i0.z(); k <= i1.z(); ++k)
        for (int j = i0.y(); j <= i1.y(); ++j)
          for (int i = i0.x(); i <= i1.x(); ++i) {
            uint8_t& cell = surface[gt.Index(i, j, k)];
            if (std::atomic_ref<uint8_t>(cell).load(std::memory_order_relaxed)) continue;
            if (TriangleBoxOverlap(gt.Centre(i, j, k), 0.5 * r * (1.0 + 1e-9), a, b, c))
              std::atomic_ref<uint8_t>(cell).store(kTouched, std::memory_order_relaxed);
          }
    }
  });

  // 2. Parity inside/outside, for the free-but-unreachable cells (closed chambers) and the start's
  // rock check on closed meshes. Along each axis a column of voxel centres is one ray.
  const Aabb mb = mesh.Bounds();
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
              surface[gt.Index(ijk.x(), ijk.y(), ijk.z())] += uint8_t{1} << kVoteShift;
            }
          }
        }
    });
  }

  // 3. The start: on a closed mesh it must be inside by parity (else it lies in rock). Its seed is
  // the nearest voxel of its 5x5x5 neighbourhood clear of the mesh (no triangle touches it) whose
  // centre it sees (a straight segment that crosses no triangle).
  const Vec3 sp = world.start.position();
  Eigen::Vector3i s;
  if (!gt.VoxelOf(sp, &s)) throw InputError(world.file, "start", "the start is outside the ground-truth grid");
  // Which side of the mesh is free is decided at the start (see the header): enclosed by the mesh
  // (odd parity), the free space is inside it; not enclosed, it is outside every closed solid. Only
  // a closed mesh wound as a cave's shell (triangles facing the space they enclose: negative
  // signed volume) says that the space outside it is rock.
  gt.start_enclosed = ParityInside(scene, Aabb{mb.min.cwiseMin(lo), mb.max.cwiseMax(hi)}, sp);
  if (!gt.start_enclosed && IsClosed(mesh) && SignedVolume(mesh) < 0.0)
    throw InputError(world.file, "start",
                     "the start is not inside the cave's free space: it lies outside the cave's closed shell (the "
                     "mesh is closed and its triangles face the space it encloses), in the rock around it");
  const int64_t sx = d.x(), sxy = static_cast<int64_t>(d.x()) * d.y();
  const auto ijk_of = [&](int64_t c) {
    return Eigen::Vector3i(static_cast<int>(c % sx), static_cast<int>((c % sxy) / sx), static_cast<int>(c / sxy));
  };
  std::vector<std::pair<double, int64_t>> candidates;
  for (int dk = -2; dk <= 2; ++dk)
    for (int dj = -2; dj <= 2; ++dj)
      for (int di = -2; di <= 2; ++di) {
        const Eigen::Vector3i q = s + Eigen::Vector3i(di, dj, dk);
        if ((q.array() < 0).any() || (q.array() >= d.array()).any()) continue;
        const int64_t c = static_cast<int64_t>(gt.Index(q.x(), q.y(), q.z()));
        if (!(surface[c] & kTouched)) candidates.emplace_back((gt.Centre(q.x(), q.y(), q.z()) - sp).norm(), c);
      }
  std::stable_sort(candidates.begin(), candidates.end());
  int64_t seed = -1;
  for (const auto& [dist, c] : candidates) {
    const Eigen::Vector3i q = ijk_of(c);
    if (!Blocked(scene, sp, gt.Centre(q.x(), q.y(), q.z()))) {
      seed = c;
      break;
    }
  }
  if (seed < 0)
    throw InputError(world.file, "start",
                     "the start is not inside the cave's free space: no voxel near it is clear of the mesh and in "
                     "sight of it (it lies in a wall, or in a gap narrower than the resolution)");

  // 4. The flood: 6-connected, breadth-first and sequential (the order is fixed). Two voxels no
  // triangle touches connect (the segment between their centres lies in their two cubes). A
  // touched voxel takes part only when its centre is at least `clear` from the mesh, and connects
  // to a neighbour when the segment between their centres crosses no triangle. So the flood
  // crosses no wall however thin. A voxel no triangle touches has its whole cube clear, so it fits
  // only in a gap wider than a voxel; a touched one in a gap of width w lies within w / 2 of a
  // side: with clear = max(r / 10, min_gap_m / 2) the flood threads no gap narrower than both
  // min_gap_m and a voxel (cracks, and seams of tiles whose ends do not quite match), while
  // passages a voxel or two wide still join.
  const double clear = std::max(0.1 * r, 0.5 * world.min_gap_m);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n), [&](const tbb::blocked_range<size_t>& range) {
    for (size_t c = range.begin(); c < range.end(); ++c) {
      if (!(surface[c] & kTouched)) continue;
      const Eigen::Vector3i q = ijk_of(static_cast<int64_t>(c));
      if (scene.ClosestDistance(gt.Centre(q.x(), q.y(), q.z()), clear) < clear) surface[c] |= kNotClear;
    }
  });
  std::vector<int64_t> queue;
  queue.reserve(1 << 16);
  const auto push = [&](int64_t from, int64_t to) {
    if (surface[to] & (kReached | kNotClear)) return;
    if (from >= 0 && ((surface[from] | surface[to]) & kTouched)) {
      const Eigen::Vector3i a = ijk_of(from), b = ijk_of(to);
      if (Blocked(scene, gt.Centre(a.x(), a.y(), a.z()), gt.Centre(b.x(), b.y(), b.z()))) return;
    }
    surface[to] |= kReached;
    queue.push_back(to);
  };
  push(-1, seed);
  const int64_t step[3] = {1, sx, sxy};
  for (size_t q = 0; q < queue.size(); ++q) {
    const int64_t c = queue[q];
    const Eigen::Vector3i ijk = ijk_of(c);
    for (int ax = 0; ax < 3; ++ax) {
      if (ijk[ax] + 1 < d[ax]) push(c, c + step[ax]);
      if (ijk[ax] > 0) push(c, c - step[ax]);
    }
  }

  // 5. Touched voxels next to the flood: those whose centre a flooded voxel among its 26
  // neighbours sees. Their centre lies on the free side of the surface, as the flooded one's does.
  // (A task sets kAccept only in the bytes of its own voxels and reads its neighbours' kReached,
  // which this step does not change; the bytes are shared, so both go through atomic_ref.)
  tbb::parallel_for(tbb::blocked_range<int>(0, d.z()), [&](const tbb::blocked_range<int>& range) {
    for (int k = range.begin(); k < range.end(); ++k)
      for (int j = 0; j < d.y(); ++j)
        for (int i = 0; i < d.x(); ++i) {
          const size_t v = gt.Index(i, j, k);
          if (!(surface[v] & kTouched) || (surface[v] & kReached)) continue;
          const Vec3 cv = gt.Centre(i, j, k);
          bool seen = false;
          for (int dk = -1; dk <= 1 && !seen; ++dk)
            for (int dj = -1; dj <= 1 && !seen; ++dj)
              for (int di = -1; di <= 1 && !seen; ++di) {
                const int a = i + di, b = j + dj, c = k + dk;
                if (a < 0 || b < 0 || c < 0 || a >= d.x() || b >= d.y() || c >= d.z()) continue;
                const uint8_t nb = std::atomic_ref<uint8_t>(surface[gt.Index(a, b, c)]).load(std::memory_order_relaxed);
                if (!(nb & kReached)) continue;
                seen = !Blocked(scene, gt.Centre(a, b, c), cv);
              }
          if (seen) std::atomic_ref<uint8_t>(surface[v]).fetch_or(kAccept, std::memory_order_relaxed);
        }
  });
  for (size_t c = 0; c < n; ++c)
    if (surface[c] & kAccept) surface[c] |= kReached;

  Tally(surface, &gt);
  gt.volume_m3 = gt.reachable_voxels * r * r * r;
  return gt;
}

}  // namespace cb::world
