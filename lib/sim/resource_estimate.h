// What a scenario will need before anything is allocated: the memory of its largest structures,
// computed from the configuration and the world's bounds alone, so that a configuration that
// cannot fit (a fine map.resolution_m over a large world, a sensor of millions of rays per scan)
// is refused at validation, with how much it would take and which key to change, instead of
// ending in std::bad_alloc after minutes and gigabytes.
//
// The figures are upper estimates of the dominant allocations (the ground-truth grid, the D*+
// window over the whole world, the octree map at its largest, one scan's rays), not a model of the
// whole process. The octree grows with what the mission explores; its bound is the voxels within
// the insertion range of the bounds, unpruned (see the .cc). This is not a memory limiter either;
// nothing is enforced while flying.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry.h"
#include "sim/scenario.h"

namespace cb::sim {

/// One structure of the estimate.
struct ResourceItem {
  std::string what;    // "ground-truth grid"
  std::string detail;  // "1.2e+08 cells of 0.05 m over the world bounds"
  std::string key;     // the scenario key that sizes it ("map.resolution_m")
  double bytes = 0.0;
};

struct ResourceEstimate {
  std::vector<ResourceItem> items;
  double total_bytes = 0.0;
};

/// Bytes per cell and per ray the estimate charges. Per cell, the arrays each grid holds (see the
/// .cc); per ray, the growth of the peak resident size with the rays of a scan (about 121 bytes a
/// ray on the small cave with 16 and 4000 LiDAR channels, the scan buffers, the filter's cloud,
/// the obstacle lists and the map update's key sets together), rounded up.
inline constexpr double kGroundTruthBytesPerCell = 10.0;
inline constexpr double kDStarBytesPerCell = 32.0;
inline constexpr double kBytesPerRay = 128.0;
/// Per octree leaf: OctoMap's 16-byte node in a 32-byte heap chunk, plus its share of the inner
/// nodes (one per 7 leaves in a full tree, each a 32-byte node and an 80-byte chunk holding its 8
/// child pointers: 16 bytes a leaf), plus the frontier and state caches' byte or two.
inline constexpr double kOctreeBytesPerLeaf = 50.0;

/// The octree's bound from the vehicle's path: the path is taken as this many times the speed
/// limit times the mission's duration long (the controller may overshoot the limit a little).
inline constexpr double kSpeedAllowance = 1.5;

/// The share of the machine's memory a run may plan to use (the rest: the process, the system).
inline constexpr double kMemoryShare = 0.8;

/// The estimate of a scenario flown in a world with these bounds.
ResourceEstimate EstimateResources(const Scenario& s, const Aabb& world_bounds);

/// Memory this process may use: kMemoryShare of the machine's physical memory, lowered to
/// RLIMIT_AS or RLIMIT_DATA when they are set lower.
double MemoryBudgetBytes();

/// InputError naming `file`, the key of the largest item and every item's size when the estimate
/// exceeds budget_bytes.
void CheckResources(const Scenario& s, const Aabb& world_bounds, const std::string& file,
                    double budget_bytes = MemoryBudgetBytes());

/// "1.5 GB", "320 MB".
std::string FormatBytes(double bytes);

}  // namespace cb::sim
