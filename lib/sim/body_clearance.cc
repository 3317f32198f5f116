#include "sim/body_clearance.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>
#include <unordered_set>

namespace cb::sim {

std::vector<ClearanceBox> GatherClearanceBoxes(const mapping::OccupancyMap& map, const Vec3& p,
                                               double occupied_half_edge_m, double unknown_half_edge_m) {
  std::vector<ClearanceBox> out;
  const auto& tree = map.tree();
  const double h = occupied_half_edge_m;
  const octomap::point3d lo(static_cast<float>(p.x() - h), static_cast<float>(p.y() - h),
                            static_cast<float>(p.z() - h));
  const octomap::point3d hi(static_cast<float>(p.x() + h), static_cast<float>(p.y() + h),
                            static_cast<float>(p.z() + h));
  for (auto it = tree.begin_leafs_bbx(lo, hi), end = tree.end_leafs_bbx(); it != end; ++it)
    if (tree.isNodeOccupied(*it)) out.push_back({Vec3(it.getX(), it.getY(), it.getZ()), 0.5 * it.getSize(), false});

  octomap::OcTreeKey k0;
  if (!map.Key(p, &k0)) return out;
  const double res = map.resolution_m();
  const int n = static_cast<int>(std::ceil(unknown_half_edge_m / res));
  auto shifted = [&](const octomap::OcTreeKey& k, int dx, int dy, int dz, octomap::OcTreeKey* s) {
    const int x = k[0] + dx, y = k[1] + dy, z = k[2] + dz;
    if (x < 0 || y < 0 || z < 0 || x > 0xFFFF || y > 0xFFFF || z > 0xFFFF) return false;
    *s = octomap::OcTreeKey(static_cast<uint16_t>(x), static_cast<uint16_t>(y), static_cast<uint16_t>(z));
    return true;
  };
  static constexpr int kFace[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (int dz = -n; dz <= n; ++dz)
    for (int dy = -n; dy <= n; ++dy)
      for (int dx = -n; dx <= n; ++dx) {
        octomap::OcTreeKey k;
        if (!shifted(k0, dx, dy, dz, &k) || map.State(k) != mapping::VoxelState::kUnknown) continue;
        bool boundary = false;
        for (const auto& f : kFace) {
          octomap::OcTreeKey nb;
          if (shifted(k, f[0], f[1], f[2], &nb) && map.State(nb) == mapping::VoxelState::kFree) {
            boundary = true;
            break;
          }
        }
        if (boundary) out.push_back({map.Center(k), 0.5 * res, true});
      }
  return out;
}

namespace {
// A voxel of edge 1 / inv_res holding q, as one code (21 bits an axis).
uint64_t VoxelCode(const Vec3& q, double inv_res) {
  const auto axis = [&](double c) {
    return static_cast<uint64_t>(static_cast<int64_t>(std::floor(c * inv_res)) & 0x1FFFFF);
  };
  return (axis(q.x()) << 42) | (axis(q.y()) << 21) | axis(q.z());
}
}  // namespace

bool BodyClearance::Blind(const Vec3& p, const Vec3& q) const {
  const Vec3 d = q - p;
  return std::abs(d.z()) > std::tan(options_.vertical_half_fov_rad) * d.head<2>().norm();
}

void BodyClearance::AddScan(const PointScan& scan, const Vec3& p) {
  const double reach = options_.reach_m + kSlackM;
  const double inv_res = 1.0 / options_.resolution_m;
  // One return per voxel: the nearest to p.
  std::unordered_map<uint64_t, std::pair<double, Vec3>> nearest;
  const size_t n = std::min(scan.points_world.size(), scan.hit.size());
  for (size_t i = 0; i < n; ++i) {
    if (scan.hit[i] != PointScan::kReturn) continue;
    const Vec3 q = scan.points_world[i].cast<double>();
    const double d2 = (q - p).squaredNorm();
    if (!(d2 <= reach * reach)) continue;  // a NaN fails too
    const uint64_t code = VoxelCode(q, inv_res);
    auto [it, inserted] = nearest.try_emplace(code, d2, q);
    if (!inserted && d2 < it->second.first) it->second = {d2, q};
  }
  std::vector<Vec3> kept;
  kept.reserve(nearest.size());
  for (const auto& [code, dq] : nearest) kept.push_back(dq.second);
  // The map's iteration order is not fixed across library versions: sort so the controller's sums
  // run in one order.
  std::sort(kept.begin(), kept.end(), [](const Vec3& a, const Vec3& b) {
    return a.x() != b.x() ? a.x() < b.x() : a.y() != b.y() ? a.y() < b.y() : a.z() < b.z();
  });
  returns_.push_back(std::move(kept));
  while (static_cast<int>(returns_.size()) > kReturnScans) returns_.pop_front();
}

void BodyClearance::Points(const Vec3& p, const std::vector<ClearanceBox>& boxes, std::vector<Vec3>* out) const {
  out->clear();
  const double reach2 = options_.reach_m * options_.reach_m;
  const double inv_res = 1.0 / options_.resolution_m;
  std::unordered_set<uint64_t> occupied;  // the map-resolution voxels the occupied boxes cover
  // The nearest unknown point above and below (a NaN: none): the unknown boundary the body keeps
  // clear of vertically. One point each, so a wide unseen ceiling pushes like one obstacle.
  Vec3 above = Vec3::Constant(std::numeric_limits<double>::quiet_NaN()), below = above;
  double above2 = reach2, below2 = reach2;
  for (const ClearanceBox& b : boxes) {
    const Vec3 h = Vec3::Constant(b.half_m);
    const Vec3 q = p.cwiseMax(b.centre - h).cwiseMin(b.centre + h);
    const double d2 = (q - p).squaredNorm();
    if (!b.unknown) {
      // Occupied voxels as their centres: a point on the face nearest the vehicle would gather a
      // wall's voxels into a cluster at the vehicle's foot point, and the predicted positions
      // along the wall would be pushed away from that cluster, along the wall, not off it.
      out->push_back(b.centre);
      if (d2 <= reach2) {
        const int n = std::max(1, static_cast<int>(std::lround(2.0 * b.half_m * inv_res)));
        const Vec3 lo = b.centre - h + Vec3::Constant(0.5 * options_.resolution_m);
        for (int i = 0; i < n; ++i)
          for (int j = 0; j < n; ++j)
            for (int k = 0; k < n; ++k) occupied.insert(VoxelCode(lo + options_.resolution_m * Vec3(i, j, k), inv_res));
      }
    } else if (d2 > 1e-12 && d2 <= reach2 && Blind(p, q)) {
      if (q.z() > p.z() && d2 < above2) {
        above = q;
        above2 = d2;
      } else if (q.z() < p.z() && d2 < below2) {
        below = q;
        below2 = d2;
      }
    }
  }
  if (options_.unseen_space && above.allFinite()) out->push_back(above);
  if (options_.unseen_space && below.allFinite()) out->push_back(below);
  // One return per voxel over all kept scans, the nearest to p (a voxel seen by ten scans is one
  // piece of rock, not ten); returns in an occupied voxel are inside its box, whose nearest point
  // is already in the set.
  std::unordered_map<uint64_t, std::pair<double, Vec3>> nearest;
  for (const std::vector<Vec3>& scan : returns_)
    for (const Vec3& q : scan) {
      const double d2 = (q - p).squaredNorm();
      if (d2 > reach2) continue;
      const uint64_t code = VoxelCode(q, inv_res);
      if (occupied.count(code)) continue;
      auto [it, inserted] = nearest.try_emplace(code, d2, q);
      if (!inserted && d2 < it->second.first) it->second = {d2, q};
    }
  const size_t first = out->size();
  for (const auto& [code, dq] : nearest) out->push_back(dq.second);
  // The hash map's order is the library's: sort so the controller's sums run in one order.
  std::sort(out->begin() + static_cast<std::ptrdiff_t>(first), out->end(), [](const Vec3& a, const Vec3& b) {
    return a.x() != b.x() ? a.x() < b.x() : a.y() != b.y() ? a.y() < b.y() : a.z() < b.z();
  });
}

}  // namespace cb::sim
