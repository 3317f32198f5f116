#include "sim/resource_estimate.h"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/error.h"

namespace cb::sim {

namespace {

// Cells of a grid of edge r aligned to multiples of r and covering [lo, hi] on every axis (as the
// ground truth aligns its grid), in double so that no product overflows.
double GridCells(const Vec3& lo, const Vec3& hi, double r) {
  double n = 1.0;
  for (int a = 0; a < 3; ++a) n *= std::max(1.0, std::ceil(hi[a] / r) - std::floor(lo[a] / r));
  return n;
}

std::string Sci(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2g", x);
  return buf;
}

}  // namespace

std::string FormatBytes(double bytes) {
  char buf[48];
  if (bytes >= 1024.0 * 1024 * 1024 * 1024)
    std::snprintf(buf, sizeof buf, "%.3g TB", bytes / (1024.0 * 1024 * 1024 * 1024));
  else if (bytes >= 1024.0 * 1024 * 1024)
    std::snprintf(buf, sizeof buf, "%.3g GB", bytes / (1024.0 * 1024 * 1024));
  else
    std::snprintf(buf, sizeof buf, "%.3g MB", bytes / (1024.0 * 1024));
  return buf;
}

ResourceEstimate EstimateResources(const Scenario& s, const Aabb& b) {
  ResourceEstimate e;
  const double r = s.map.resolution_m;
  // The ground truth: one work byte per voxel of the bounds while it is computed, its bricked
  // cells (at most one byte per voxel), and the flood fill's queue of reachable cells (8 bytes
  // each, at most every cell).
  const double gt_cells = GridCells(b.min, b.max, r);
  e.items.push_back({"ground-truth grid", Sci(gt_cells) + " cells of " + FormatShortest(r) + " m over the world bounds",
                     "map.resolution_m", gt_cells * kGroundTruthBytesPerCell});
  // The D*+ grid: the cells of the bricks written in the window over the known map plus
  // window_margin_m; a mission that explores the whole world writes the bounds plus the margin on
  // every side (the bound charged here; a mission that explores part of it stores less).
  const double m = s.path_planner.window_margin_m + r;
  const double w_cells = GridCells(b.min - Vec3::Constant(m), b.max + Vec3::Constant(m), r);
  e.items.push_back(
      {"D*+ window",
       Sci(w_cells) + " cells of " + FormatShortest(r) + " m over the world bounds and path_planner.window_margin_m",
       "map.resolution_m", w_cells * kDStarBytesPerCell});
  // One scan: the ray pattern's directions, the points in two frames, the hit flags, the filter's
  // and the map update's copies.
  const sensor::SensorOptions so = s.sensor.Resolved();
  double rays = 0.0;
  std::string key, detail;
  if (so.is_lidar()) {
    rays = static_cast<double>(so.channels) * static_cast<double>(so.azimuth_steps);
    key = so.channels >= so.azimuth_steps ? "sensor.channels" : "sensor.azimuth_steps";
    detail = std::to_string(so.channels) + " channels x " + std::to_string(so.azimuth_steps) + " azimuth steps";
  } else {
    rays = static_cast<double>(so.width_px) * static_cast<double>(so.height_px);
    key = so.width_px >= so.height_px ? "sensor.width_px" : "sensor.height_px";
    detail = std::to_string(so.width_px) + " x " + std::to_string(so.height_px) + " pixels";
  }
  e.items.push_back({"rays of one scan", Sci(rays) + " rays (" + detail + ")", key, rays * kBytesPerRay});
  // The octree: every voxel a scan updates lies within map.insert_range_m of the sensor (returns
  // beyond it clear up to it and mark nothing), and the vehicle stays inside the bounds, so the map
  // never holds more leaves than the voxels of the bounds grown by the insertion range. Counted
  // unpruned: an upper bound (OctoMap prunes uniform free space, and a cave fills a fraction of
  // its box).
  // The vehicle's path bounds it too: every updated voxel touches the ball of the insertion range
  // around a point the vehicle flew through, and the path is no longer than kSpeedAllowance times
  // vehicle.max_speed_mps times mission.duration_s (the dynamics do not enforce the speed limit;
  // the controller keeps to it). The voxels touching that swept ball lie inside the swept ball of
  // the radius grown by a voxel's diagonal: its volume over a voxel's is a bound, far below the
  // bounds' for a large world.
  const double ins = s.map.insert_range_m;
  const double o_bounds = GridCells(b.min - Vec3::Constant(ins), b.max + Vec3::Constant(ins), r);
  const double path_m = kSpeedAllowance * s.vehicle.max_speed_mps * s.mission.duration_s;
  const double rr = ins + std::sqrt(3.0) * r;
  const double o_swept = (M_PI * rr * rr * path_m + 4.0 / 3.0 * M_PI * rr * rr * rr) / (r * r * r);
  const bool swept = o_swept < o_bounds;
  const double o_cells = swept ? o_swept : o_bounds;
  e.items.push_back({"octree map",
                     "at most " + Sci(o_cells) + " leaves of " + FormatShortest(r) + " m " +
                         (swept ? "within map.insert_range_m of a path of vehicle.max_speed_mps x mission.duration_s"
                                : "over the world bounds and map.insert_range_m"),
                     "map.resolution_m", o_cells * kOctreeBytesPerLeaf});
  for (const auto& i : e.items) e.total_bytes += i.bytes;
  return e;
}

double MemoryBudgetBytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  double budget = pages > 0 && page > 0 ? kMemoryShare * static_cast<double>(pages) * static_cast<double>(page) : 0.0;
  for (int res : {RLIMIT_AS, RLIMIT_DATA}) {
    struct rlimit rl;
    if (::getrlimit(res, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY)
      budget = budget > 0 ? std::min(budget, static_cast<double>(rl.rlim_cur)) : static_cast<double>(rl.rlim_cur);
  }
  return budget > 0 ? budget : 1e18;
}

void CheckResources(const Scenario& s, const Aabb& world_bounds, const std::string& file, double budget_bytes) {
  const ResourceEstimate e = EstimateResources(s, world_bounds);
  if (e.total_bytes <= budget_bytes) return;
  const ResourceItem& big =
      *std::max_element(e.items.begin(), e.items.end(), [](const auto& a, const auto& b) { return a.bytes < b.bytes; });
  std::string parts;
  for (const auto& i : e.items)
    parts += (parts.empty() ? "" : "; ") + i.what + " " + FormatBytes(i.bytes) + ": " + i.detail;
  std::string advice =
      big.key == "map.resolution_m" ? "raise map.resolution_m or shrink the world's bounds" : "lower " + big.key;
  throw InputError(file, big.key,
                   "this configuration would need about " + FormatBytes(e.total_bytes) + " of memory (" + parts +
                       "), more than the " + FormatBytes(budget_bytes) + " a run may use here; " + advice);
}

}  // namespace cb::sim
