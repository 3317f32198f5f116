#include "sensor/ray_pattern.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

namespace cb::sensor {

RayPattern MakeLidarPattern(const SensorOptions& r) {
  assert(r.is_lidar() && r.channels >= 1 && r.azimuth_steps >= 1);
  RayPattern p;
  p.rows = r.channels;
  p.cols = r.azimuth_steps;
  p.column_major = true;
  const double vfov = DegToRad(r.vertical_fov_deg);
  const double hfov = DegToRad(r.horizontal_fov_deg);
  p.elevations_rad.resize(p.rows);
  for (int j = 0; j < p.rows; ++j) p.elevations_rad[j] = p.rows == 1 ? 0.0 : -0.5 * vfov + j * vfov / (p.rows - 1);
  p.azimuths_rad.resize(p.cols);
  for (int i = 0; i < p.cols; ++i) p.azimuths_rad[i] = -0.5 * hfov + (i + 0.5) * hfov / p.cols;
  p.directions_sensor.resize(static_cast<size_t>(p.rows) * p.cols);
  for (int i = 0; i < p.cols; ++i) {
    const double ca = std::cos(p.azimuths_rad[i]), sa = std::sin(p.azimuths_rad[i]);
    for (int j = 0; j < p.rows; ++j) {
      const double ce = std::cos(p.elevations_rad[j]), se = std::sin(p.elevations_rad[j]);
      p.directions_sensor[p.Index(j, i)] = Vec3(ce * ca, ce * sa, se).normalized().cast<float>();
    }
  }
  return p;
}

RayPattern MakeDepthCameraPattern(const SensorOptions& r) {
  assert(!r.is_lidar() && r.width_px >= 1 && r.height_px >= 1);
  RayPattern p;
  p.rows = r.height_px;
  p.cols = r.width_px;
  p.column_major = false;
  const double fx = 0.5 * p.cols / std::tan(0.5 * DegToRad(r.horizontal_fov_deg));
  const double fy = r.vertical_fov_deg > 0.0 ? 0.5 * p.rows / std::tan(0.5 * DegToRad(r.vertical_fov_deg)) : fx;
  const double cx = 0.5 * p.cols, cy = 0.5 * p.rows;
  p.directions_sensor.resize(static_cast<size_t>(p.rows) * p.cols);
  for (int v = 0; v < p.rows; ++v)
    for (int u = 0; u < p.cols; ++u) {
      // Optical axis along +x; image u grows to the right (-y), v grows downwards (-z).
      const Vec3 d(1.0, -(u + 0.5 - cx) / fx, -(v + 0.5 - cy) / fy);
      p.directions_sensor[p.Index(v, u)] = d.normalized().cast<float>();
    }
  return p;
}

namespace {

// Visits the tiles of a pattern in scan order, calling f(row0, col0) for each tile's corner.
template <class F>
void ForEachTile(const RayPattern& p, int tr, int tc, F&& f) {
  if (p.column_major) {
    for (int c0 = 0; c0 < p.cols; c0 += tc)
      for (int r0 = 0; r0 < p.rows; r0 += tr) f(r0, c0);
  } else {
    for (int r0 = 0; r0 < p.rows; r0 += tr)
      for (int c0 = 0; c0 < p.cols; c0 += tc) f(r0, c0);
  }
}

}  // namespace

std::vector<RayPacket16> MakePackets(const RayPattern& p, int tr, int tc) {
  assert(tr * tc == 16);
  std::vector<RayPacket16> packets;
  packets.reserve(((p.rows + tr - 1) / tr) * static_cast<size_t>((p.cols + tc - 1) / tc));
  ForEachTile(p, tr, tc, [&](int r0, int c0) {
    RayPacket16 k;
    k.count = 0;
    // Within a tile, lanes follow the pattern's own order too.
    auto add = [&](int row, int col) {
      const size_t i = p.Index(row, col);
      const Vec3f& d = p.directions_sensor[i];
      k.dx[k.count] = d.x();
      k.dy[k.count] = d.y();
      k.dz[k.count] = d.z();
      k.valid[k.count] = -1;
      k.index[k.count] = static_cast<uint32_t>(i);
      ++k.count;
    };
    const int r1 = std::min(r0 + tr, p.rows), c1 = std::min(c0 + tc, p.cols);
    if (p.column_major) {
      for (int c = c0; c < c1; ++c)
        for (int r = r0; r < r1; ++r) add(r, c);
    } else {
      for (int r = r0; r < r1; ++r)
        for (int c = c0; c < c1; ++c) add(r, c);
    }
    // Padding lanes repeat the first ray (harmless to trace) but are masked off.
    for (int l = k.count; l < 16; ++l) {
      k.dx[l] = k.dx[0];
      k.dy[l] = k.dy[0];
      k.dz[l] = k.dz[0];
      k.valid[l] = 0;
      k.index[l] = k.index[0];
    }
    packets.push_back(k);
  });
  return packets;
}

std::pair<int, int> ChooseTile(const RayPattern& p) {
  static constexpr std::pair<int, int> kShapes[] = {{1, 16}, {2, 8}, {4, 4}, {8, 2}, {16, 1}};
  std::pair<int, int> best = {1, 16};
  double best_cost = std::numeric_limits<double>::infinity();
  for (const auto& shape : kShapes) {
    const int tr = shape.first, tc = shape.second;  // plain names: the lambda below captures them
    // The angular diameter of a tile, approximated by the largest angle between its corner rays;
    // a padded edge tile counts as the full tile would (the lanes are wasted either way).
    double sum = 0.0;
    size_t n = 0;
    ForEachTile(p, tr, tc, [&](int r0, int c0) {
      const int r1 = std::min(r0 + tr, p.rows) - 1, c1 = std::min(c0 + tc, p.cols) - 1;
      const Vec3f& a = p.directions_sensor[p.Index(r0, c0)];
      const Vec3f& b = p.directions_sensor[p.Index(r1, c1)];
      const Vec3f& c = p.directions_sensor[p.Index(r0, c1)];
      const Vec3f& d = p.directions_sensor[p.Index(r1, c0)];
      const double diag =
          std::max(std::acos(std::clamp(a.dot(b), -1.f, 1.f)), std::acos(std::clamp(c.dot(d), -1.f, 1.f)));
      const double used = static_cast<double>(r1 - r0 + 1) * (c1 - c0 + 1);
      sum += diag * 16.0 / used;  // cost per useful ray
      ++n;
    });
    const double cost = n ? sum / n : 0.0;
    if (cost < best_cost - 1e-12) {
      best_cost = cost;
      best = {tr, tc};
    }
  }
  return best;
}

}  // namespace cb::sensor
