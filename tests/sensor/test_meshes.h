// Test worlds with known geometry for the sensor oracles: a closed box room (exact planar walls)
// and an icosphere (every vertex on the sphere), plus brute-force and analytic ray oracles.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <utility>

#include "core/geometry.h"
#include "world/mesh.h"

namespace cb::sensor::testing {

/// The six faces of an axis-aligned box, two triangles each (12 triangles).
inline world::TriangleMesh BoxMesh(const Vec3& lo, const Vec3& hi) {
  world::TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back(
        Vec3((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(), (i & 4) ? hi.z() : lo.z()).cast<float>());
  const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : q) {
    m.triangles.emplace_back(f[0], f[1], f[2]);
    m.triangles.emplace_back(f[0], f[2], f[3]);
  }
  return m;
}

/// Distance from an interior point o along unit d to the wall of the box [lo, hi].
inline double BoxExitDistance(const Vec3& lo, const Vec3& hi, const Vec3& o, const Vec3& d) {
  double t = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (d[k] > 0) t = std::min(t, (hi[k] - o[k]) / d[k]);
    if (d[k] < 0) t = std::min(t, (lo[k] - o[k]) / d[k]);
  }
  return t;
}

/// An icosahedron subdivided `level` times, vertices projected onto the sphere of radius r.
inline world::TriangleMesh IcoSphere(double r, int level) {
  std::vector<Vec3> v;
  std::vector<std::array<int, 3>> f;
  const double p = (1.0 + std::sqrt(5.0)) / 2.0;
  for (const Vec3& c :
       {Vec3(-1, p, 0), Vec3(1, p, 0), Vec3(-1, -p, 0), Vec3(1, -p, 0), Vec3(0, -1, p), Vec3(0, 1, p), Vec3(0, -1, -p),
        Vec3(0, 1, -p), Vec3(p, 0, -1), Vec3(p, 0, 1), Vec3(-p, 0, -1), Vec3(-p, 0, 1)})
    v.push_back(c.normalized());
  f = {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
       {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
       {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int l = 0; l < level; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      return mid[key] = static_cast<int>(v.size()) - 1;
    };
    std::vector<std::array<int, 3>> g;
    g.reserve(f.size() * 4);
    for (const auto& t : f) {
      const int ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]), ca = midpoint(t[2], t[0]);
      g.push_back({t[0], ab, ca});
      g.push_back({t[1], bc, ab});
      g.push_back({t[2], ca, bc});
      g.push_back({ab, bc, ca});
    }
    f = std::move(g);
  }
  world::TriangleMesh m;
  for (const Vec3& x : v) m.vertices.push_back((r * x).cast<float>());
  for (const auto& t : f) m.triangles.emplace_back(t[0], t[1], t[2]);
  return m;
}

/// Circumradius of a triangle.
inline double Circumradius(const Vec3& a, const Vec3& b, const Vec3& c) {
  const double la = (b - c).norm(), lb = (c - a).norm(), lc = (a - b).norm();
  const double area2 = (b - a).cross(c - a).norm();  // twice the area
  return la * lb * lc / (2.0 * area2);
}

/// Exit distance from an interior point o along unit d to the sphere of radius r about the origin.
inline double SphereExitDistance(double r, const Vec3& o, const Vec3& d) {
  const double b = o.dot(d), c = o.squaredNorm() - r * r;
  return -b + std::sqrt(b * b - c);
}

/// Möller–Trumbore in double: the distance to triangle abc along o + t d, or +inf.
inline double MollerTrumbore(const Vec3& o, const Vec3& d, const Vec3& a, const Vec3& b, const Vec3& c) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const Vec3 e1 = b - a, e2 = c - a;
  const Vec3 p = d.cross(e2);
  const double det = e1.dot(p);
  if (std::abs(det) < 1e-14) return kInf;
  const double inv = 1.0 / det;
  const Vec3 s = o - a;
  const double u = s.dot(p) * inv;
  if (u < 0.0 || u > 1.0) return kInf;
  const Vec3 q = s.cross(e1);
  const double w = d.dot(q) * inv;
  if (w < 0.0 || u + w > 1.0) return kInf;
  const double t = e2.dot(q) * inv;
  return t > 0.0 ? t : kInf;
}

/// The nearest hit of a ray over every triangle of the mesh (brute force).
inline double BruteForceHit(const world::TriangleMesh& m, const Vec3& o, const Vec3& d) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& t : m.triangles)
    best = std::min(best, MollerTrumbore(o, d, m.vertices[t[0]].cast<double>(), m.vertices[t[1]].cast<double>(),
                                         m.vertices[t[2]].cast<double>()));
  return best;
}

inline Iso3 MakePose(double x, double y, double z, double roll, double pitch, double yaw) {
  return Pose{x, y, z, roll, pitch, yaw}.ToIsometry();
}

}  // namespace cb::sensor::testing
