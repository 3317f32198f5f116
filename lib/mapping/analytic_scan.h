// Synthetic LiDAR scans of shapes whose geometry is known in closed form (a box room seen from
// inside, a straight round tunnel): ray/plane and ray/cylinder intersections. They are the oracle of
// the mapping tests and the input of the mapping benchmark when no cave mesh is at hand.
//
// This is not the sensor module (no Embree, no noise, no meshes); it only reproduces a spinning
// LiDAR's ray pattern (VLP-16 by default: 16 channels over +-15 degrees, 1800 azimuth steps) and
// fills a cb::PointScan the way the sensor module does (misses carry the point at max range).
#pragma once

#include <cmath>
#include <limits>
#include <vector>

#include "core/geometry.h"
#include "core/point_scan.h"

namespace cb::mapping::analytic {

struct LidarPattern {
  int channels = 16;
  double min_elevation_deg = -15.0;
  double max_elevation_deg = 15.0;
  int azimuth_steps = 1800;
  double max_range_m = 100.0;
};

/// Unit ray directions in the sensor frame, channel-major within each azimuth step.
inline std::vector<Vec3> RayDirections(const LidarPattern& p) {
  std::vector<Vec3> dirs;
  dirs.reserve(static_cast<size_t>(p.channels) * p.azimuth_steps);
  for (int a = 0; a < p.azimuth_steps; ++a) {
    const double az = 2.0 * kPi * a / p.azimuth_steps;
    for (int c = 0; c < p.channels; ++c) {
      const double el = DegToRad(p.channels == 1 ? p.min_elevation_deg
                                                 : p.min_elevation_deg + (p.max_elevation_deg - p.min_elevation_deg) *
                                                                             c / (p.channels - 1));
      dirs.emplace_back(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    }
  }
  return dirs;
}

/// Distance along a ray from a point inside the box to its boundary.
inline double RayBoxInside(const Vec3& o, const Vec3& d, const Aabb& box) {
  double t = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    if (d[i] > 1e-12) t = std::min(t, (box.max[i] - o[i]) / d[i]);
    if (d[i] < -1e-12) t = std::min(t, (box.min[i] - o[i]) / d[i]);
  }
  return t;
}

/// Distance along a ray from inside an infinite cylinder along x (axis through (y0, z0)) to its wall.
inline double RayTunnelInside(const Vec3& o, const Vec3& d, double y0, double z0, double radius_m) {
  const double dy = d.y(), dz = d.z();
  const double oy = o.y() - y0, oz = o.z() - z0;
  const double a = dy * dy + dz * dz;
  if (a < 1e-12) return std::numeric_limits<double>::infinity();
  const double b = 2.0 * (oy * dy + oz * dz);
  const double c = oy * oy + oz * oz - radius_m * radius_m;
  const double disc = b * b - 4 * a * c;
  if (disc < 0) return std::numeric_limits<double>::infinity();
  return (-b + std::sqrt(disc)) / (2 * a);
}

/// Builds a scan from a range function range(origin_world, dir_world) -> distance (inf: no hit).
template <class RangeFn>
PointScan MakeScan(const Iso3& T_world_sensor, const std::vector<Vec3>& dirs_sensor, double max_range_m, RangeFn range,
                   double t_s = 0.0) {
  PointScan s;
  s.t_s = t_s;
  s.T_world_sensor = T_world_sensor;
  s.max_range_m = static_cast<float>(max_range_m);
  s.points_sensor.reserve(dirs_sensor.size());
  s.points_world.reserve(dirs_sensor.size());
  s.hit.reserve(dirs_sensor.size());
  const Vec3 o = T_world_sensor.translation();
  for (const Vec3& ds : dirs_sensor) {
    const Vec3 dw = T_world_sensor.linear() * ds;
    double t = range(o, dw);
    const bool hit = t <= max_range_m;
    if (!hit) t = max_range_m;
    s.points_sensor.push_back((ds * t).cast<float>());
    s.points_world.push_back((o + dw * t).cast<float>());
    s.hit.push_back(hit ? 1 : 0);
  }
  return s;
}

inline PointScan ScanBox(const Aabb& room, const Iso3& T_world_sensor, const std::vector<Vec3>& dirs,
                         double max_range_m) {
  return MakeScan(T_world_sensor, dirs, max_range_m,
                  [&](const Vec3& o, const Vec3& d) { return RayBoxInside(o, d, room); });
}

inline PointScan ScanTunnel(double y0, double z0, double radius_m, const Iso3& T_world_sensor,
                            const std::vector<Vec3>& dirs, double max_range_m) {
  return MakeScan(T_world_sensor, dirs, max_range_m,
                  [&](const Vec3& o, const Vec3& d) { return RayTunnelInside(o, d, y0, z0, radius_m); });
}

}  // namespace cb::mapping::analytic
