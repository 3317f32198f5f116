// Test fixture for the planner: a small labelled voxel grid (unknown / free / occupied) written into
// an octomap::OcTree, and an independent oracle: the D*+ cell cost model evaluated by brute force
// over the labels and a plain Dijkstra over the 26-connected grid with the same edge convention
// (|u − v| × (cost(u) + cost(v)) / 2). Nothing here calls the planner's code.
#pragma once

#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <vector>

#include "core/geometry.h"
#include "core/rng.h"
#include "planning/dstar_plus.h"

namespace cb::planning::test {

enum Label : uint8_t { kUnknown = 0, kFree = 1, kOcc = 2 };
constexpr double kInf = std::numeric_limits<double>::infinity();

struct GridWorld {
  int nx = 0, ny = 0, nz = 0;
  double res = 1.0;
  std::vector<uint8_t> label;

  GridWorld(int x, int y, int z, double r) : nx(x), ny(y), nz(z), res(r), label(size_t(x) * y * z, kUnknown) {}

  size_t Index(int x, int y, int z) const { return size_t(x) + size_t(nx) * (y + size_t(ny) * z); }
  bool Inside(int x, int y, int z) const { return x >= 0 && y >= 0 && z >= 0 && x < nx && y < ny && z < nz; }
  uint8_t& At(int x, int y, int z) { return label[Index(x, y, z)]; }
  uint8_t At(int x, int y, int z) const { return label[Index(x, y, z)]; }
  Vec3 Center(int x, int y, int z) const { return {(x + 0.5) * res, (y + 0.5) * res, (z + 0.5) * res}; }

  /// Occupied outer shell, so whatever lies beyond the box (unknown to the planner) is unreachable.
  void Shell() {
    for (int z = 0; z < nz; ++z)
      for (int y = 0; y < ny; ++y)
        for (int x = 0; x < nx; ++x)
          if (x == 0 || y == 0 || z == 0 || x == nx - 1 || y == ny - 1 || z == nz - 1) At(x, y, z) = kOcc;
  }

  octomap::OcTreeKey Key(const octomap::OcTree& tree, int x, int y, int z) const {
    const Vec3 c = Center(x, y, z);
    return tree.coordToKey(octomap::point3d(float(c.x()), float(c.y()), float(c.z())));
  }

  /// Writes cell (x, y, z) into the tree (unknown deletes the node); returns the changed key.
  octomap::OcTreeKey Write(octomap::OcTree& tree, int x, int y, int z) const {
    const octomap::OcTreeKey k = Key(tree, x, y, z);
    const uint8_t l = At(x, y, z);
    if (l == kUnknown) {
      tree.deleteNode(k);
    } else {
      // Set the log-odds outright so that free and occupied are unambiguous after any history.
      tree.setNodeValue(k, l == kOcc ? 2.0f : -2.0f, /*lazy_eval=*/false);
    }
    return k;
  }

  std::vector<octomap::OcTreeKey> WriteAll(octomap::OcTree& tree) const {
    std::vector<octomap::OcTreeKey> keys;
    for (int z = 0; z < nz; ++z)
      for (int y = 0; y < ny; ++y)
        for (int x = 0; x < nx; ++x)
          if (At(x, y, z) != kUnknown) keys.push_back(Write(tree, x, y, z));
    return keys;
  }

  /// unseen_surfaces by brute force: a free cell over or under an unknown cell with an occupied
  /// cell among its 26 neighbours.
  bool Suspect(int x, int y, int z) const {
    if (!Inside(x, y, z) || At(x, y, z) != kFree) return false;
    auto unknown_beside_rock = [&](int ux, int uy, int uz) {
      if (!Inside(ux, uy, uz) || At(ux, uy, uz) != kUnknown) return false;
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx)
            if ((dx || dy || dz) && Inside(ux + dx, uy + dy, uz + dz) && At(ux + dx, uy + dy, uz + dz) == kOcc)
              return true;
      return false;
    };
    return unknown_beside_rock(x, y, z - 1) || unknown_beside_rock(x, y, z + 1);
  }

  /// The D*+ cell cost by brute force.
  double Cost(int x, int y, int z, const DStarPlusOptions& o) const {
    const uint8_t l = At(x, y, z);
    if (l == kOcc) return kInf;
    const bool suspect = o.unseen_surfaces && Suspect(x, y, z);
    bool near_suspect = suspect;
    const int reach = int(std::ceil(o.vehicle_radius_m / res)) + o.risk_voxels + 1;
    int best = 1 << 30;
    for (int dz = -reach; dz <= reach; ++dz)
      for (int dy = -reach; dy <= reach; ++dy)
        for (int dx = -reach; dx <= reach; ++dx) {
          if (!Inside(x + dx, y + dy, z + dz)) continue;
          const bool occupied = At(x + dx, y + dy, z + dz) == kOcc;
          if (!occupied && !(o.unseen_surfaces && Suspect(x + dx, y + dy, z + dz))) continue;
          const int d2 = dx * dx + dy * dy + dz * dz;
          // Clearance: the gap between this cell's box and the occupied voxel's box, in metres,
          // from the nearest corners (each axis: the faces' distance, 0 when they overlap).
          // clearance_from = centre: from this cell's centre instead (half a voxel nearer).
          const double from = o.clearance_from == "centre" ? 0.5 : 1.0;
          Vec3 gap;
          for (int i = 0; i < 3; ++i) {
            const int d = i == 0 ? dx : (i == 1 ? dy : dz);
            gap[i] = std::max(0.0, (std::abs(d) - from) * res);
          }
          if (!occupied) {  // a suspect cell marks its clearance ball, no risk zone
            if (gap.norm() < o.vehicle_radius_m) near_suspect = true;
            continue;
          }
          if (gap.norm() < o.vehicle_radius_m) return kInf;
          const int r = o.risk_voxels;
          if (std::abs(dx) <= r && std::abs(dy) <= r && std::abs(dz) <= r) best = std::min(best, d2);
        }
    // A suspect cell costs as if it were unknown; other free cells of a suspect's clearance ball
    // at least unseen_surface_cost.
    const bool unknown = l == kUnknown || suspect;
    if (unknown && !o.unknown_passable) return kInf;
    const bool risky = best != (1 << 30);
    const double risk = risky ? o.risk_cost / (best + 2.0) : 0.0;
    if (!unknown) {
      const double cost = risky ? risk : 1.0;
      return near_suspect ? std::max(cost, o.unseen_surface_cost) : cost;
    }
    return o.unknown_cost + risk;
  }

  /// Whether every cell of the unit square or cube spanned by the step (dx, dy, dz) from (x, y, z)
  /// is passable (cells outside the box are not).
  bool CornersPassable(const std::vector<double>& cost, int x, int y, int z, int dx, int dy, int dz) const {
    for (int cz = std::min(0, dz); cz <= std::max(0, dz); ++cz)
      for (int cy = std::min(0, dy); cy <= std::max(0, dy); ++cy)
        for (int cx = std::min(0, dx); cx <= std::max(0, dx); ++cx)
          if (!Inside(x + cx, y + cy, z + cz) || cost[Index(x + cx, y + cy, z + cz)] == kInf) return false;
    return true;
  }

  std::vector<double> Costs(const DStarPlusOptions& o) const {
    std::vector<double> c(label.size());
    for (int z = 0; z < nz; ++z)
      for (int y = 0; y < ny; ++y)
        for (int x = 0; x < nx; ++x) c[Index(x, y, z)] = Cost(x, y, z, o);
    return c;
  }

  /// Plain Dijkstra from (sx, sy, sz) over the whole box; returns the cost to every cell. With
  /// `no_corner_cutting` (clearance_from = centre) a diagonal step is taken only when every other
  /// cell of the unit square or cube it spans is passable.
  std::vector<double> Dijkstra(const std::vector<double>& cost, int sx, int sy, int sz,
                               bool no_corner_cutting = false) const {
    std::vector<double> dist(label.size(), kInf);
    using Item = std::pair<double, size_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> q;
    const size_t s = Index(sx, sy, sz);
    if (cost[s] == kInf) return dist;
    dist[s] = 0.0;
    q.push({0.0, s});
    while (!q.empty()) {
      const auto [d, u] = q.top();
      q.pop();
      if (d > dist[u]) continue;
      const int x = int(u % nx), y = int((u / nx) % ny), z = int(u / (size_t(nx) * ny));
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            if (!dx && !dy && !dz) continue;
            if (!Inside(x + dx, y + dy, z + dz)) continue;
            const size_t v = Index(x + dx, y + dy, z + dz);
            if (cost[v] == kInf) continue;
            if (no_corner_cutting && !CornersPassable(cost, x, y, z, dx, dy, dz)) continue;
            const double len = res * std::sqrt(double(dx * dx + dy * dy + dz * dz));
            const double nd = d + len * 0.5 * (cost[u] + cost[v]);
            if (nd < dist[v]) {
              dist[v] = nd;
              q.push({nd, v});
            }
          }
    }
    return dist;
  }

  double OracleCost(const DStarPlusOptions& o, const Vec3i& a, const Vec3i& b) const {
    const auto c = Costs(o);
    return Dijkstra(c, a.x(), a.y(), a.z(), o.clearance_from == "centre")[Index(b.x(), b.y(), b.z())];
  }

  /// Cell coordinates of a point.
  Vec3i CellOf(const Vec3& p) const {
    return {int(std::floor(p.x() / res)), int(std::floor(p.y() / res)), int(std::floor(p.z() / res))};
  }

  /// Random labels inside a shell.
  static GridWorld Random(uint64_t seed, int nx, int ny, int nz, double res, double p_occ, double p_unknown) {
    GridWorld w(nx, ny, nz, res);
    Rng rng(seed);
    for (auto& l : w.label) {
      const double u = rng.Uniform();
      l = u < p_occ ? kOcc : (u < p_occ + p_unknown ? kUnknown : kFree);
    }
    w.Shell();
    return w;
  }
};

}  // namespace cb::planning::test
