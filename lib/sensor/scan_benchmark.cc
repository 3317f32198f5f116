#include "sensor/scan_benchmark.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "core/timer.h"
#include "sensor/sensor.h"

namespace cb::sensor {

size_t CastOneRayAtATime(const world::EmbreeScene& scene, const RayPattern& pattern, const Iso3& T_world_sensor,
                         float max_range_m, std::vector<float>* range_m) {
  range_m->resize(pattern.size());
  const Eigen::Matrix3f R = T_world_sensor.linear().cast<float>();
  const Vec3f o = T_world_sensor.translation().cast<float>();
  const RTCScene handle = scene.handle();
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  size_t hits = 0;
  for (size_t i = 0; i < pattern.size(); ++i) {
    const Vec3f d = R * pattern.directions_sensor[i];
    RTCRayHit rh;
    rh.ray.org_x = o.x();
    rh.ray.org_y = o.y();
    rh.ray.org_z = o.z();
    rh.ray.dir_x = d.x();
    rh.ray.dir_y = d.y();
    rh.ray.dir_z = d.z();
    rh.ray.tnear = 0.f;
    rh.ray.tfar = max_range_m;
    rh.ray.time = 0.f;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.ray.id = 0;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(handle, &ctx, &rh);
    const bool hit = rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
    hits += hit;
    (*range_m)[i] = hit ? rh.ray.tfar : max_range_m;
  }
  return hits;
}

Vec3 SyntheticTunnelCentre(double x) { return Vec3(x, 4.0 * std::sin(x / 13.0), 1.5 * std::sin(x / 7.0)); }

world::TriangleMesh SyntheticTunnelMesh() {
  constexpr int kRings = 1201, kSegs = 84;
  constexpr double kLength = 120.0, kRadius = 3.0;
  world::TriangleMesh m;
  for (int i = 0; i < kRings; ++i) {
    const double x = kLength * i / (kRings - 1);
    for (int j = 0; j < kSegs; ++j) {
      const double a = 2 * kPi * j / kSegs;
      // Roughness at wavelengths from about 7 m down to 0.5 m.
      const double r = kRadius + 0.35 * std::sin(0.9 * x + 3 * a) + 0.2 * std::sin(2.3 * x - 5 * a + 1.0) +
                       0.08 * std::sin(7.1 * x + 11 * a) + 0.05 * std::cos(13.0 * x - 17 * a);
      m.vertices.push_back((SyntheticTunnelCentre(x) + Vec3(0, r * std::cos(a), 1.2 * r * std::sin(a))).cast<float>());
    }
  }
  for (int i = 0; i + 1 < kRings; ++i)
    for (int j = 0; j < kSegs; ++j) {
      const int a = i * kSegs + j, b = i * kSegs + (j + 1) % kSegs, c = a + kSegs, d = b + kSegs;
      m.triangles.emplace_back(a, c, b);
      m.triangles.emplace_back(b, c, d);
    }
  for (int end = 0; end < 2; ++end) {  // fan caps close the tube
    const int ring = end == 0 ? 0 : kRings - 1;
    const int centre = static_cast<int>(m.vertices.size());
    m.vertices.push_back(SyntheticTunnelCentre(end == 0 ? 0.0 : kLength).cast<float>());
    for (int j = 0; j < kSegs; ++j) m.triangles.emplace_back(centre, ring * kSegs + j, ring * kSegs + (j + 1) % kSegs);
  }
  return m;
}

namespace {

Iso3 PoseAt(const Iso3& start, int k) {
  Iso3 T = start;
  T.linear() = T.linear() * RotationRPY(0, 0, kPi / 4 * (k % 8));
  return T;
}

template <class F>
ScanBenchRow Time(const std::string& label, size_t rays, int threads, int scans, F&& scan) {
  for (int k = 0; k < 3; ++k) scan(k);
  std::vector<double> ms;
  double hit_fraction = 0;
  for (int k = 0; k < scans; ++k) {
    Stopwatch w;
    hit_fraction = scan(k);
    ms.push_back(w.ElapsedMs());
  }
  std::sort(ms.begin(), ms.end());
  ScanBenchRow row;
  row.label = label;
  row.rays = rays;
  row.threads = threads;
  row.median_ms = ms.empty() ? 0 : ms[ms.size() / 2];
  row.min_ms = ms.empty() ? 0 : ms.front();
  row.hit_fraction = hit_fraction;
  return row;
}

std::string Name(const SensorOptions& r) {
  if (!r.is_lidar()) return r.model + "_" + std::to_string(r.width_px) + "x" + std::to_string(r.height_px);
  if (r.model == "os1-64") return "os1-64_" + std::to_string(r.azimuth_steps);
  return r.model;
}

}  // namespace

std::vector<ScanBenchRow> RunScanBenchmark(const world::EmbreeScene& scene, const Iso3& start,
                                           const std::vector<SensorOptions>& sensors, int scans) {
  std::vector<ScanBenchRow> rows;
  for (const SensorOptions& o : sensors) {
    auto sensor = MakeSensor(o, scene, 1);
    const std::string name = Name(sensor->options());
    PointScan scan;
    for (int threads : {1, 2}) {
      sensor->set_num_threads(threads);
      rows.push_back(Time(name + " packet16", sensor->num_rays(), threads, scans, [&](int k) {
        sensor->ScanInto(PoseAt(start, k), 0.0, static_cast<uint64_t>(k), &scan);
        return static_cast<double>(scan.num_hits()) / scan.size();
      }));
    }
    std::vector<float> range;
    const auto max_range = static_cast<float>(sensor->options().max_range_m);
    rows.push_back(Time(name + " plain_rtcIntersect1", sensor->num_rays(), 1, scans, [&](int k) {
      return static_cast<double>(CastOneRayAtATime(scene, sensor->pattern(), PoseAt(start, k), max_range, &range)) /
             range.size();
    }));
  }
  return rows;
}

std::string FormatScanBenchmark(const std::vector<ScanBenchRow>& rows) {
  std::ostringstream out;
  char line[256];
  std::snprintf(line, sizeof line, "%-42s %8s %7s %10s %10s %10s %8s\n", "scan", "rays", "threads", "median_ms",
                "min_ms", "Mrays/s", "hits");
  out << line;
  for (const auto& r : rows) {
    std::snprintf(line, sizeof line, "%-42s %8zu %7d %10.3f %10.3f %10.2f %8.3f\n", r.label.c_str(), r.rays, r.threads,
                  r.median_ms, r.min_ms, r.mrays_per_s(), r.hit_fraction);
    out << line;
  }
  // Per model: packet16 at 1 and 2 threads, then the plain loop (the order RunScanBenchmark uses).
  for (size_t i = 0; i + 2 < rows.size(); i += 3) {
    const auto& p1 = rows[i];
    const auto& p2 = rows[i + 1];
    const auto& plain = rows[i + 2];
    const std::string model = p1.label.substr(0, p1.label.find(' '));
    std::snprintf(line, sizeof line,
                  "%-22s packets vs plain loop (1 thread) %.2fx; 2 threads vs 1 %.2fx; "
                  "2-thread packets vs plain loop %.2fx\n",
                  model.c_str(), plain.median_ms / p1.median_ms, p1.median_ms / p2.median_ms,
                  plain.median_ms / p2.median_ms);
    out << line;
  }
  return out.str();
}

}  // namespace cb::sensor
