// Tests of the occupancy map against independent oracles: analytic geometry (box room, single
// rays of known length), brute force (the tree expanded into fine voxels and diffed, distances
// over every occupied voxel), and OctoMap itself (whole-tree inner update, reading saved files).
#include <gtest/gtest.h>
#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <vector>

#include "core/options.h"
#include "mapping/analytic_scan.h"
#include "mapping/occupancy_map.h"
#include "mapping/scan_filter.h"
#include "mapping/voxel_walk.h"

namespace cb::mapping {
namespace {

/// Distance along the ray p + t·d (t > 0) at which it enters the solid box (slab test); infinity
/// when it misses the box or starts inside it. For obstacles inside the analytic tunnel.
double RayBoxEntry(const Vec3& p, const Vec3& d, const Aabb& box) {
  double t0 = 0, t1 = 1e9;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-12) {
      if (p[a] < box.min[a] || p[a] > box.max[a]) t0 = 1e10;
      continue;
    }
    double ta = (box.min[a] - p[a]) / d[a], tb = (box.max[a] - p[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 <= t1 && t0 > 0 ? t0 : std::numeric_limits<double>::infinity();
}

using octomap::OcTreeKey;

uint64_t Pack(const OcTreeKey& k) { return (uint64_t{k[0]} << 32) | (uint64_t{k[1]} << 16) | uint64_t{k[2]}; }

// Every known fine voxel of a tree with its state; pruned leaves expanded into their fine voxels.
std::map<uint64_t, VoxelState> ExpandLeaves(const octomap::OcTree& tree) {
  std::map<uint64_t, VoxelState> out;
  const double res = tree.getResolution();
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    const VoxelState st = tree.isNodeOccupied(*it) ? VoxelState::kOccupied : VoxelState::kFree;
    const double size = it.getSize();
    const int n = static_cast<int>(std::lround(size / res));
    const octomap::point3d c = it.getCoordinate();
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k) {
          const double x = c.x() - 0.5 * size + (i + 0.5) * res;
          const double y = c.y() - 0.5 * size + (j + 0.5) * res;
          const double z = c.z() - 0.5 * size + (k + 0.5) * res;
          out[Pack(tree.coordToKey(x, y, z))] = st;
        }
  }
  return out;
}

// A dense full-sphere pattern, so a room is seen everywhere from one pose.
analytic::LidarPattern Sphere() {
  analytic::LidarPattern p;
  p.channels = 120;
  p.min_elevation_deg = -89.0;
  p.max_elevation_deg = 89.0;
  p.azimuth_steps = 480;
  p.max_range_m = 30.0;
  return p;
}

Iso3 At(double x, double y, double z, double yaw = 0.0) {
  Pose pose;
  pose.x = x;
  pose.y = y;
  pose.z = z;
  pose.yaw = yaw;
  return pose.ToIsometry();
}

// ------------------------------------------------------------------------------------------------

TEST(MapOptions, DefaultsAreValid) {
  MapOptions o;
  EXPECT_NO_THROW(o.Validate());
  EXPECT_DOUBLE_EQ(o.voxel_leaf_m(), o.resolution_m);
  o.voxel_filter_leaf_m = 0.2;
  EXPECT_DOUBLE_EQ(o.voxel_leaf_m(), 0.2);
}

TEST(MapOptions, BadValuesRejected) {
  auto rejects = [](auto mutate) {
    MapOptions o;
    mutate(o);
    EXPECT_THROW(o.Validate(), InputError);
    EXPECT_THROW(OccupancyMap{o}, InputError);
  };
  rejects([](MapOptions& o) { o.resolution_m = 0.0; });
  rejects([](MapOptions& o) { o.resolution_m = -0.5; });
  rejects([](MapOptions& o) { o.insert_range_m = 0.0; });
  rejects([](MapOptions& o) { o.prob_hit = 0.4; });
  rejects([](MapOptions& o) { o.prob_miss = 0.6; });
  rejects([](MapOptions& o) { o.clamp_min = 0.0; });
  rejects([](MapOptions& o) { o.clamp_max = 1.0; });
  rejects([](MapOptions& o) { o.voxel_filter_leaf_m = -0.1; });
  rejects([](MapOptions& o) { o.crop_min_range_m = 20.0; });  // above insert_range_m
  rejects([](MapOptions& o) { o.occupancy_threshold = 1.0; });
  rejects([](MapOptions& o) { o.threads = -1; });
  try {
    MapOptions bad;
    bad.threads = -2;
    bad.Validate("s.yaml");
    FAIL() << "threads -2 accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "map.threads");
    EXPECT_EQ(e.file(), "s.yaml");
  }
}

TEST(MapOptions, ReadFromYamlWithKeysInErrors) {
  MapOptions o;
  YamlReader::ReadInto(YAML::Load("{resolution_m: 0.3, insert_range_m: 8, prob_hit: 0.8}"), "s.yaml", "map", o);
  EXPECT_DOUBLE_EQ(o.resolution_m, 0.3);
  EXPECT_DOUBLE_EQ(o.insert_range_m, 8.0);
  EXPECT_DOUBLE_EQ(o.prob_hit, 0.8);
  try {
    MapOptions bad;
    YamlReader::ReadInto(YAML::Load("{resolution_m: 0}"), "s.yaml", "map", bad);
    FAIL() << "resolution 0 accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "map.resolution_m");
    EXPECT_EQ(e.file(), "s.yaml");
  }
  MapOptions unknown;
  EXPECT_THROW(YamlReader::ReadInto(YAML::Load("{resolution: 0.5}"), "s.yaml", "map", unknown), InputError);
}

// ------------------------------------------------------------------------------------------------
// Hand-computed volumes: one ray along +x from a voxel centre.

PointScan OneRay(const Vec3& origin, const Vec3& end, bool hit) {
  PointScan s;
  s.T_world_sensor = Iso3::Identity();
  s.T_world_sensor.translation() = origin;
  s.max_range_m = 30.0f;
  s.points_world.push_back(end.cast<float>());
  s.points_sensor.push_back((end - origin).cast<float>());
  s.hit.push_back(hit ? 1 : 0);
  return s;
}

TEST(Volumes, MissClearsUpToInsertRange) {
  MapOptions o;  // 0.5 m, insert range 10 m
  OccupancyMap map(o);
  // From the centre of voxel x-index 0, a miss at 30 m: cleared to 10 m, the voxel holding the
  // 10 m point (x = 10.25, index 20) excluded: indices 0..19, 20 voxels of 0.125 m^3.
  const ChangeSet& c = map.Integrate(OneRay({0.25, 0.25, 0.25}, {30.25, 0.25, 0.25}, false));
  EXPECT_EQ(c.newly_known.size(), 20u);
  EXPECT_TRUE(c.state_changed.empty());
  const VolumeStats v = map.TrackedVolumes();
  EXPECT_NEAR(v.free_volume_m3, 2.5, 1e-9);
  EXPECT_NEAR(v.occupied_volume_m3, 0.0, 1e-12);
  EXPECT_NEAR(v.explored_volume_m3, 2.5, 1e-9);
  EXPECT_EQ(map.State(Vec3(9.9, 0.25, 0.25)), VoxelState::kFree);
  EXPECT_EQ(map.State(Vec3(10.1, 0.25, 0.25)), VoxelState::kUnknown);
  EXPECT_EQ(map.State(Vec3(0.25, 0.8, 0.25)), VoxelState::kUnknown);
}

TEST(Volumes, NoReturnRayClearsNothing) {
  // A dropout (or a return below the sensor's minimum range) is kNoReturn: a surface was there,
  // so clearing along the ray to the insertion range would carve free space through the wall.
  OccupancyMap map(MapOptions{});
  PointScan s = OneRay({0.25, 0.25, 0.25}, {30.25, 0.25, 0.25}, false);
  s.hit[0] = PointScan::kNoReturn;
  const ChangeSet& c = map.Integrate(s);
  EXPECT_TRUE(c.empty());
  EXPECT_EQ(c.points_cropped, 1u);
  EXPECT_NEAR(map.TrackedVolumes().explored_volume_m3, 0.0, 1e-12);
  EXPECT_EQ(map.State(Vec3(2.25, 0.25, 0.25)), VoxelState::kUnknown);
}

TEST(Volumes, HitMarksItsVoxelAndClearsBefore) {
  OccupancyMap map(MapOptions{});
  // A return at x = 4.25: voxels 0..7 free (1.0 m^3), voxel 8 occupied (0.125 m^3).
  map.Integrate(OneRay({0.25, 0.25, 0.25}, {4.25, 0.25, 0.25}, true));
  VolumeStats v = map.TrackedVolumes();
  EXPECT_NEAR(v.free_volume_m3, 1.0, 1e-9);
  EXPECT_NEAR(v.occupied_volume_m3, 0.125, 1e-9);
  EXPECT_EQ(map.State(Vec3(4.25, 0.25, 0.25)), VoxelState::kOccupied);
  // Clipped to x in [0, 1.2]: voxels [0, 0.5] and [0.5, 1.0] whole, [1.0, 1.5] cut to 0.2 m.
  const Aabb clip{{0.0, -100.0, -100.0}, {1.2, 100.0, 100.0}};
  v = map.Volumes(clip);  // tree walk
  EXPECT_NEAR(v.free_volume_m3, 2 * 0.125 + 0.2 * 0.25, 1e-9);
  EXPECT_NEAR(v.occupied_volume_m3, 0.0, 1e-12);
  map.SetTrackedBounds(clip);
  v = map.TrackedVolumes();
  EXPECT_NEAR(v.free_volume_m3, 0.3, 1e-9);
  // A second ray, now counted incrementally in the clipped bounds: along +y through x in
  // [0.5, 1.0] (whole in x), from y index 0 (already free) to the 10 m cut: 19 new voxels, all
  // whole inside the clip box.
  map.Integrate(OneRay({0.75, 0.25, 0.25}, {0.75, 30.25, 0.25}, false));
  EXPECT_NEAR(map.TrackedVolumes().free_volume_m3, 0.3 + 19 * 0.125, 1e-9);
  EXPECT_NEAR(map.VolumesByTreeWalk(clip).free_volume_m3, 0.3 + 19 * 0.125, 1e-9);
}

TEST(Volumes, FarReturnClearsToInsertRangeAndCropDrops) {
  OccupancyMap map(MapOptions{});  // insert range 10 m, crop below 0.3 m
  // A return at 15 m is beyond the insertion range: it clears 20 voxels like a miss, marks none.
  ChangeSet c = map.Integrate(OneRay({0.25, 0.25, 0.25}, {15.25, 0.25, 0.25}, true));
  EXPECT_EQ(c.newly_known.size(), 20u);
  EXPECT_NEAR(map.TrackedVolumes().occupied_volume_m3, 0.0, 1e-12);
  EXPECT_EQ(map.State(Vec3(15.25, 0.25, 0.25)), VoxelState::kUnknown);
  // A return 0.2 m from the sensor is cropped: nothing changes.
  c = map.Integrate(OneRay({0.25, 5.25, 0.25}, {0.25, 5.45, 0.25}, true));
  EXPECT_TRUE(c.empty());
  EXPECT_EQ(c.points_cropped, 1u);
}

TEST(Volumes, RepeatedHitsFlipAFreeVoxel) {
  OccupancyMap map(MapOptions{});
  map.Integrate(OneRay({0.25, 0.25, 0.25}, {4.25, 0.25, 0.25}, true));
  ASSERT_EQ(map.State(Vec3(2.25, 0.25, 0.25)), VoxelState::kFree);
  // One hit (log-odds +0.85) on a voxel with one miss (-0.41) makes it occupied: a state change.
  const ChangeSet& c = map.Integrate(OneRay({0.25, 0.25, 0.25}, {2.25, 0.25, 0.25}, true));
  ASSERT_EQ(c.state_changed.size(), 1u);
  EXPECT_EQ(map.Center(c.state_changed[0]).x(), 2.25);
  EXPECT_TRUE(c.newly_known.empty());
  EXPECT_NEAR(map.TrackedVolumes().occupied_volume_m3, 0.25, 1e-9);
  EXPECT_NEAR(map.TrackedVolumes().free_volume_m3, 1.0 - 0.125, 1e-9);
}

// ------------------------------------------------------------------------------------------------
// A box room scanned from inside, at every paper resolution.

// Signed distance from p to the boundary of the box (negative inside).
double SignedDistance(const Vec3& p, const Aabb& b) {
  const Vec3 c = 0.5 * (b.min + b.max), h = 0.5 * b.Size();
  const Vec3 q = (p - c).cwiseAbs() - h;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

class BoxRoom : public ::testing::TestWithParam<double> {};

TEST_P(BoxRoom, FreeInsideOccupiedWallsUnknownBeyond) {
  const double res = GetParam();
  // Walls deliberately off the voxel grid.
  const Aabb room{{-4.13, -3.27, -1.36}, {4.31, 3.71, 2.18}};
  MapOptions o;
  o.resolution_m = res;
  o.insert_range_m = 20.0;  // the whole room is within range: every ray ends on a wall
  OccupancyMap map(o);
  const auto dirs = analytic::RayDirections(Sphere());
  const std::vector<Iso3> poses = {At(0.1, 0.2, 0.3), At(-2.5, -1.6, 0.9, 0.4), At(2.7, 2.1, -0.4, -1.0)};
  std::set<uint64_t> hit_voxels;  // oracle: voxels holding an analytic return
  for (const Iso3& T : poses) {
    const PointScan s = analytic::ScanBox(room, T, dirs, 30.0);
    for (size_t i = 0; i < s.size(); ++i) {
      ASSERT_TRUE(s.hit[i]);
      const Vec3f& p = s.points_world[i];
      hit_voxels.insert(Pack(map.tree().coordToKey(p.x(), p.y(), p.z())));
    }
    map.Integrate(s);
  }
  // Every fine voxel of the room grown by 2 m, classified by the signed distance of its centre.
  // Within one voxel of the boundary (|d| <= res) either state is allowed; this band holds the
  // walls, rays that graze a wall voxel, and the voxel-filter centroids.
  Aabb region = room;
  region.min -= Vec3::Constant(2.0);
  region.max += Vec3::Constant(2.0);
  const OcTreeKey lo = map.tree().coordToKey(region.min.x(), region.min.y(), region.min.z());
  const OcTreeKey hi = map.tree().coordToKey(region.max.x(), region.max.y(), region.max.z());
  size_t inside = 0, inside_free = 0, beyond = 0, beyond_unknown = 0;
  for (unsigned x = lo[0]; x <= hi[0]; ++x)
    for (unsigned y = lo[1]; y <= hi[1]; ++y)
      for (unsigned z = lo[2]; z <= hi[2]; ++z) {
        const OcTreeKey k(x, y, z);
        const double d = SignedDistance(map.Center(k), room);
        const VoxelState st = map.State(k);
        if (d < -res) {
          ++inside;
          inside_free += st == VoxelState::kFree;
        } else if (d > res) {
          ++beyond;
          beyond_unknown += st == VoxelState::kUnknown;
        }
      }
  EXPECT_GT(inside, 50u);
  EXPECT_EQ(inside_free, inside) << "voxels more than one voxel inside the walls must be free";
  EXPECT_EQ(beyond_unknown, beyond) << "voxels more than one voxel beyond the walls must be unknown";
  // Walls: voxels holding a return are occupied. A few corner voxels, hit from one pose and
  // crossed by grazing rays from another, may end free: allow 1 %.
  size_t occupied = 0;
  for (uint64_t packed : hit_voxels) {
    const OcTreeKey k(static_cast<uint16_t>(packed >> 32), static_cast<uint16_t>(packed >> 16),
                      static_cast<uint16_t>(packed));
    occupied += map.State(k) == VoxelState::kOccupied;
  }
  EXPECT_GE(static_cast<double>(occupied), 0.99 * static_cast<double>(hit_voxels.size()))
      << occupied << " of " << hit_voxels.size() << " wall voxels occupied";
  // Free volume: at least the interior minus a boundary layer of one voxel, at most the interior
  // grown by one voxel.
  const VolumeStats v = map.TrackedVolumes();
  const Vec3 sz = room.Size();
  const double shrunk = (sz.array() - 2 * res).prod(), grown = (sz.array() + 2 * res).prod();
  EXPECT_GE(v.free_volume_m3, shrunk);
  EXPECT_LE(v.explored_volume_m3, grown);
  EXPECT_NEAR(v.explored_volume_m3, map.VolumesByTreeWalk(map.tracked_bounds()).explored_volume_m3, 1e-6);
}

INSTANTIATE_TEST_SUITE_P(PaperResolutions, BoxRoom, ::testing::Values(0.3, 0.5, 0.7, 0.9));

// ------------------------------------------------------------------------------------------------
// Change sets and incremental volumes against brute force, over a sequence of scans.

struct ScanCase {
  double res;
  bool voxel_filter;
  int threads = 1;  // MapOptions::threads (0: every core; above 1 the tail walk runs in blocks)
};

class ChangeSetOracle : public ::testing::TestWithParam<ScanCase> {};

TEST_P(ChangeSetOracle, EqualsDiffOfTreesAndVolumesEqualWalk) {
  MapOptions o;
  o.resolution_m = GetParam().res;
  o.voxel_filter = GetParam().voxel_filter;
  o.threads = GetParam().threads;
  o.insert_range_m = 6.0;  // so misses and far returns clear to the insertion range
  OccupancyMap map(o);
  const Aabb bounds{{-3.0, -2.2, -1.1}, {14.3, 2.6, 1.7}};  // cuts voxels on every side
  map.SetTrackedBounds(bounds);
  analytic::LidarPattern vlp;  // VLP-16
  vlp.azimuth_steps = 600;
  vlp.max_range_m = 12.0;
  const auto dirs = analytic::RayDirections(vlp);
  // A tunnel of radius 2.5 m along x; the sensor moves along it, rolls, and at the end looks
  // back, so later scans both discover and revisit (including a box obstacle appearing).
  for (int i = 0; i < 8; ++i) {
    Pose pose;
    pose.x = 1.3 * i;
    pose.y = 0.3 * std::sin(i);
    pose.z = 0.2 * std::cos(i);
    pose.roll = 0.3 * i;
    pose.yaw = i == 7 ? kPi : 0.1 * i;
    const Aabb obstacle{{7.0, -0.5, -0.5}, {7.6, 0.5, 0.5}};
    const PointScan s = analytic::MakeScan(pose.ToIsometry(), dirs, vlp.max_range_m, [&](const Vec3& p, const Vec3& d) {
      double t = analytic::RayTunnelInside(p, d, 0.0, 0.0, 2.5);
      if (i >= 4) {  // the obstacle appears half-way: free voxels turn occupied
        t = std::min(t, RayBoxEntry(p, d, obstacle));
      }
      return t;
    });
    const octomap::OcTree before_tree(map.tree());
    const auto before = ExpandLeaves(before_tree);
    const ChangeSet& c = map.Integrate(s);
    const auto after = ExpandLeaves(map.tree());

    std::set<uint64_t> want_new, want_changed;
    for (const auto& [k, st] : after) {
      auto b = before.find(k);
      if (b == before.end())
        want_new.insert(k);
      else if (b->second != st)
        want_changed.insert(k);
    }
    for (const auto& [k, st] : before) ASSERT_TRUE(after.count(k)) << "a known voxel became unknown";
    std::set<uint64_t> got_new, got_changed;
    for (const auto& k : c.newly_known) EXPECT_TRUE(got_new.insert(Pack(k)).second) << "duplicate key";
    for (const auto& k : c.state_changed) EXPECT_TRUE(got_changed.insert(Pack(k)).second) << "duplicate key";
    EXPECT_EQ(got_new, want_new) << "scan " << i;
    EXPECT_EQ(got_changed, want_changed) << "scan " << i;
    EXPECT_GT(want_new.size() + want_changed.size(), 0u) << "scan " << i;
    if (i == 4) {
      EXPECT_GT(want_changed.size(), 0u) << "the obstacle should turn free voxels occupied";
    }

    const VolumeStats inc = map.TrackedVolumes();
    const VolumeStats walk = map.VolumesByTreeWalk(bounds);
    EXPECT_NEAR(inc.free_volume_m3, walk.free_volume_m3, 1e-6);
    EXPECT_NEAR(inc.occupied_volume_m3, walk.occupied_volume_m3, 1e-6);
    EXPECT_NEAR(inc.explored_volume_m3, walk.explored_volume_m3, 1e-6);
    const VolumeStats all = map.VolumesByTreeWalk(Aabb{Vec3::Constant(-1e9), Vec3::Constant(1e9)});
    const double fine = std::pow(o.resolution_m, 3);
    size_t n_free = 0, n_occ = 0;
    for (const auto& [k, st] : after) (st == VoxelState::kFree ? n_free : n_occ)++;
    EXPECT_NEAR(all.free_volume_m3, n_free * fine, 1e-6);
    EXPECT_NEAR(all.occupied_volume_m3, n_occ * fine, 1e-6);

    // The restricted inner-node update leaves the tree as OctoMap's whole-tree update and prune
    // would: same node count, same inner values.
    octomap::OcTree reference(map.tree());
    reference.updateInnerOccupancy();
    reference.prune();
    EXPECT_EQ(reference.size(), map.tree().size()) << "scan " << i;
    // The counted memory is octomap's own, which walks the tree to count its leaves.
    EXPECT_EQ(map.MemoryBytes(), map.tree().memoryUsage()) << "scan " << i;
    auto it_ref = reference.begin_tree();
    for (auto it = map.tree().begin_tree(), end = map.tree().end_tree(); it != end; ++it, ++it_ref) {
      ASSERT_EQ(it.getKey(), it_ref.getKey());
      ASSERT_EQ(it.getDepth(), it_ref.getDepth());
      ASSERT_FLOAT_EQ(it->getLogOdds(), it_ref->getLogOdds());
    }
  }
  EXPECT_EQ(map.num_scans(), 8u);
}

INSTANTIATE_TEST_SUITE_P(Resolutions, ChangeSetOracle,
                         ::testing::Values(ScanCase{0.3, true}, ScanCase{0.5, true}, ScanCase{0.5, false},
                                           ScanCase{0.7, true}, ScanCase{0.9, true}, ScanCase{0.3, true, 2},
                                           ScanCase{0.5, true, 0}, ScanCase{0.5, true, 3}));

// A map that saturates (clamped, pruned into large leaves) still counts right.
TEST(ChangeSetOracle, PrunedLeavesCountedByVolumeAndDistance) {
  MapOptions o;
  o.resolution_m = 0.5;
  o.insert_range_m = 20.0;
  OccupancyMap map(o);
  const Aabb room{{-4.0, -4.0, -2.0}, {4.0, 4.0, 2.0}};  // on the grid: big aligned free blocks
  const auto dirs = analytic::RayDirections(Sphere());
  for (int i = 0; i < 6; ++i) {
    map.Integrate(analytic::ScanBox(room, At(0.25, 0.25, 0.25), dirs, 30.0));
    // Pruning removes child arrays: the counted memory still is octomap's walk's.
    EXPECT_EQ(map.MemoryBytes(), map.tree().memoryUsage()) << "scan " << i;
  }
  double largest = 0;
  for (auto it = map.tree().begin_leafs(), end = map.tree().end_leafs(); it != end; ++it)
    largest = std::max(largest, it.getSize());
  EXPECT_GE(largest, 2.0) << "expected pruned free blocks";
  const Aabb clip{{-1.1, -0.7, -0.3}, {2.9, 1.3, 0.9}};
  const auto fine = ExpandLeaves(map.tree());
  double want = 0;
  for (const auto& [k, st] : fine) {
    const OcTreeKey key(static_cast<uint16_t>(k >> 32), static_cast<uint16_t>(k >> 16), static_cast<uint16_t>(k));
    const Vec3 c = map.Center(key);
    double v = 1;
    for (int a = 0; a < 3; ++a)
      v *= std::max(0.0, std::min(c[a] + 0.25, clip.max[a]) - std::max(c[a] - 0.25, clip.min[a]));
    want += v;
  }
  EXPECT_NEAR(map.VolumesByTreeWalk(clip).explored_volume_m3, want, 1e-6);
  map.SetTrackedBounds(clip);
  EXPECT_NEAR(map.TrackedVolumes().explored_volume_m3, want, 1e-6);
}

// ------------------------------------------------------------------------------------------------
// OctoMap's stock update as the oracle: insertPointCloud(cloud, origin, insert_range,
// lazy_eval = false, discretize = false) over the same scans.

// A tunnel flight with an obstacle, misses (12 m sensor range, 6 m insertion range) and far returns.
std::vector<PointScan> TunnelFlight(int scans, int azimuth_steps) {
  analytic::LidarPattern vlp;
  vlp.azimuth_steps = azimuth_steps;
  vlp.max_range_m = 12.0;
  const auto dirs = analytic::RayDirections(vlp);
  const Aabb obstacle{{5.1, 1.0, -0.5}, {5.9, 2.0, 0.8}};  // beside the path
  std::vector<PointScan> out;
  for (int i = 0; i < scans; ++i) {
    Pose pose;
    pose.x = 0.9 * i;
    pose.y = 0.4 * std::sin(0.7 * i);
    pose.z = 0.3 * std::cos(1.1 * i);
    pose.roll = 0.2 * std::sin(i);
    pose.pitch = 0.15 * std::cos(0.5 * i);
    pose.yaw = i % 5 == 4 ? kPi : 0.2 * i;
    out.push_back(analytic::MakeScan(pose.ToIsometry(), dirs, vlp.max_range_m, [&](const Vec3& p, const Vec3& d) {
      double t = analytic::RayTunnelInside(p, d, 0.0, 0.0, 2.7);
      t = std::min(t, RayBoxEntry(p, d, obstacle));
      return t;
    }));
  }
  return out;
}

octomap::OcTree StockMap(const std::vector<PointScan>& scans, const MapOptions& o) {
  octomap::OcTree tree(o.resolution_m);
  tree.setProbHit(o.prob_hit);
  tree.setProbMiss(o.prob_miss);
  tree.setClampingThresMin(o.clamp_min);
  tree.setClampingThresMax(o.clamp_max);
  for (const PointScan& s : scans) {
    octomap::Pointcloud cloud;
    for (const Vec3f& p : s.points_world) cloud.push_back(p.x(), p.y(), p.z());
    const Vec3 org = s.origin_world();
    tree.insertPointCloud(cloud, octomap::point3d(org.x(), org.y(), org.z()), o.insert_range_m, false, false);
  }
  return tree;
}

class StockOracle : public ::testing::TestWithParam<double> {};

// Without the voxel filter every ray is cast: the tree must be OctoMap's node for node (same
// structure after pruning, same log-odds), although the leaves are updated lazily through the
// dense scan marks and the inner nodes once per scan.
TEST_P(StockOracle, WithoutFilterTreeEqualsInsertPointCloud) {
  MapOptions o;
  o.resolution_m = GetParam();
  o.insert_range_m = 6.0;
  o.voxel_filter = false;
  const auto scans = TunnelFlight(10, 900);
  OccupancyMap map(o);
  for (const PointScan& s : scans) map.Integrate(s);
  const octomap::OcTree stock = StockMap(scans, o);
  ASSERT_EQ(map.tree().size(), stock.size());
  auto it_stock = stock.begin_tree();
  for (auto it = map.tree().begin_tree(), end = map.tree().end_tree(); it != end; ++it, ++it_stock) {
    ASSERT_EQ(it.getKey(), it_stock.getKey());
    ASSERT_EQ(it.getDepth(), it_stock.getDepth());
    ASSERT_FLOAT_EQ(it->getLogOdds(), it_stock->getLogOdds());
  }
}

// With the filter (one whole ray per VoxelGrid leaf plus every ray's tail) the map must stay within
// 1 % of the stock one (MapOptions::ray_tail_voxels), counted over every fine voxel known in either
// map; the occupied voxels of one scan (every return's voxel) must be exactly OctoMap's.
TEST_P(StockOracle, FilteredUpdateAgreesWithInsertPointCloud) {
  MapOptions o;
  o.resolution_m = GetParam();
  o.insert_range_m = 6.0;
  const auto scans = TunnelFlight(10, 1800);
  {
    OccupancyMap one(o);
    one.Integrate(scans[0]);
    const auto ours = ExpandLeaves(one.tree());
    const auto stock = ExpandLeaves(StockMap({scans[0]}, o));
    std::set<uint64_t> occ_ours, occ_stock;
    for (const auto& [k, st] : ours)
      if (st == VoxelState::kOccupied) occ_ours.insert(k);
    for (const auto& [k, st] : stock)
      if (st == VoxelState::kOccupied) occ_stock.insert(k);
    EXPECT_EQ(occ_ours, occ_stock);
  }
  OccupancyMap map(o);
  for (const PointScan& s : scans) map.Integrate(s);
  const auto ours = ExpandLeaves(map.tree());
  const auto stock = ExpandLeaves(StockMap(scans, o));
  size_t same = 0, total = ours.size();
  for (const auto& [k, st] : stock) {
    auto it = ours.find(k);
    if (it == ours.end())
      ++total;
    else
      same += it->second == st;
  }
  const double agreement = static_cast<double>(same) / static_cast<double>(total);
  EXPECT_GE(agreement, 0.99) << same << " of " << total << " voxels in the same state";
  // Without the tails (one ray per leaf) the agreement is lower: the tails are what closes the gap.
  o.ray_tail_voxels = 0.0;
  OccupancyMap plain(o);
  for (const PointScan& s : scans) plain.Integrate(s);
  const auto plain_map = ExpandLeaves(plain.tree());
  size_t plain_same = 0, plain_total = plain_map.size();
  for (const auto& [k, st] : stock) {
    auto it = plain_map.find(k);
    if (it == plain_map.end())
      ++plain_total;
    else
      plain_same += it->second == st;
  }
  EXPECT_LT(static_cast<double>(plain_same) / static_cast<double>(plain_total), agreement);
}

INSTANTIATE_TEST_SUITE_P(PaperResolutions, StockOracle, ::testing::Values(0.3, 0.5, 0.7, 0.9));

// ------------------------------------------------------------------------------------------------
// The tail walk (mapping/voxel_walk.h) against brute force: every voxel of the segment's box
// clipped against the segment (slab test in double). A voxel the segment crosses over a positive
// length must be walked; one it only touches (an edge or corner, within 1e-9 of the segment's
// parameter) may be; no other may.

struct SegmentVoxels {
  std::set<uint64_t> crossed;  // positive-length overlap
  std::set<uint64_t> touched;  // crossed, or overlap within the tolerance
};

SegmentVoxels BruteForceSegment(const double a[3], const double b[3], double res) {
  SegmentVoxels out;
  int lo[3], hi[3];
  for (int i = 0; i < 3; ++i) {
    lo[i] = static_cast<int>(std::floor(std::min(a[i], b[i]) / res)) - 1;
    hi[i] = static_cast<int>(std::floor(std::max(a[i], b[i]) / res)) + 1;
  }
  for (int x = lo[0]; x <= hi[0]; ++x)
    for (int y = lo[1]; y <= hi[1]; ++y)
      for (int z = lo[2]; z <= hi[2]; ++z) {
        const int c[3] = {x, y, z};
        double s0 = 0.0, s1 = 1.0;
        for (int i = 0; i < 3; ++i) {
          const double d = b[i] - a[i], vlo = c[i] * res, vhi = (c[i] + 1) * res;
          if (d == 0.0) {
            if (a[i] < vlo || a[i] > vhi) s0 = 2.0;  // outside the slab
            continue;
          }
          double t0 = (vlo - a[i]) / d, t1 = (vhi - a[i]) / d;
          if (t0 > t1) std::swap(t0, t1);
          s0 = std::max(s0, t0);
          s1 = std::min(s1, t1);
        }
        const OcTreeKey key(static_cast<uint16_t>(x + voxel::kMaxVal), static_cast<uint16_t>(y + voxel::kMaxVal),
                            static_cast<uint16_t>(z + voxel::kMaxVal));
        if (s1 - s0 > 1e-9) out.crossed.insert(Pack(key));
        if (s1 - s0 >= -1e-9) out.touched.insert(Pack(key));
      }
  return out;
}

// The filter's own path (VoxelGridCentroids) against two oracles:
//  - brute force: the points grouped by their leaf (floor(p * (1 / leaf)) per axis, in float, as
//    PCL computes it) in a std::map ordered as PCL orders leaves (z, then y, then x), each leaf's
//    exact mean from long double sums: the centroid must be within one float ulp of it;
//  - pcl::VoxelGrid itself (PclVoxelGrid): the same number of leaves in the same order, each
//    centroid within a quarter leaf of PCL's (PCL's float sums over a crowded leaf far from the
//    origin are off by millimetres, so its output is no closer an oracle than that).
// Cases: clouds from 2 to 30000 points, many points per leaf, negative and far-off coordinates,
// leaves that are not powers of two, a box too large for the dense table (the sorted path),
// non-finite points (skipped, as PCL skips them), and the scans of a flight.
std::vector<Vec3f> BruteForceCentroids(const std::vector<Vec3f>& pts, float leaf) {
  const float inv = 1.0f / leaf;
  struct Acc {
    long double x = 0, y = 0, z = 0;
    long n = 0;
  };
  std::map<std::array<long, 3>, Acc> leaves;  // key (i2, i1, i0): PCL's output order
  for (const Vec3f& p : pts) {
    if (!p.allFinite()) continue;
    Acc& a = leaves[{std::lround(std::floor(p.z() * inv)), std::lround(std::floor(p.y() * inv)),
                     std::lround(std::floor(p.x() * inv))}];
    a.x += p.x(), a.y += p.y(), a.z += p.z(), ++a.n;
  }
  std::vector<Vec3f> out;
  for (const auto& [key, a] : leaves)
    out.emplace_back(static_cast<float>(a.x / a.n), static_cast<float>(a.y / a.n), static_cast<float>(a.z / a.n));
  return out;
}

// Each coordinate of `got` within one ulp of `want`'s.
::testing::AssertionResult WithinAnUlp(const std::vector<Vec3f>& got, const std::vector<Vec3f>& want) {
  if (got.size() != want.size())
    return ::testing::AssertionFailure() << got.size() << " centroids, want " << want.size();
  for (size_t i = 0; i < got.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const float g = got[i][k], w = want[i][k];
      if (g != w && g != std::nextafter(w, -INFINITY) && g != std::nextafter(w, INFINITY))
        return ::testing::AssertionFailure() << "centroid " << i << " axis " << k << ": " << g << ", want " << w;
    }
  return ::testing::AssertionSuccess();
}

::testing::AssertionResult MatchesPcl(const std::vector<Vec3f>& got, const std::vector<Vec3f>& pcl, float leaf) {
  if (got.size() != pcl.size()) return ::testing::AssertionFailure() << got.size() << " centroids, PCL " << pcl.size();
  for (size_t i = 0; i < got.size(); ++i)
    if ((got[i] - pcl[i]).cwiseAbs().maxCoeff() > 0.25f * leaf)
      return ::testing::AssertionFailure()
             << "centroid " << i << ": (" << got[i].transpose() << "), PCL (" << pcl[i].transpose() << ")";
  return ::testing::AssertionSuccess();
}

TEST(VoxelGridCentroids, ExactMeansOfPclsLeavesInPclsOrder) {
  std::mt19937 rng(5);
  VoxelGridScratch scratch;
  size_t cases = 0, merged = 0;
  for (const float leaf : {0.05f, 0.3f, 0.5f, 0.7f, 0.9f}) {
    for (const size_t n : {2, 3, 17, 999, 1000, 1001, 4000, 30000}) {
      for (const float offset : {0.0f, -37.3f, 1234.5f}) {
        for (const float spread : {12.0f, 400.0f}) {  // 400: (800 leaves)^3, past kDenseLeaves
          // Points in a box `spread` leaves wide either side, half of them bunched into a few leaves.
          std::uniform_real_distribution<float> u(-spread * leaf, spread * leaf), bunch(-0.6f * leaf, 0.6f * leaf);
          std::vector<Vec3f> pts;
          for (size_t i = 0; i < n; ++i) {
            if (i % 2)
              pts.emplace_back(offset + u(rng), offset + u(rng), u(rng));
            else
              pts.emplace_back(offset + bunch(rng), offset + 2 * leaf + bunch(rng), bunch(rng));
          }
          std::vector<Vec3f> ours = pts, pcl = pts;
          VoxelGridCentroids(&ours, leaf, &scratch);
          PclVoxelGrid(&pcl, leaf);
          const std::string what = "leaf " + std::to_string(leaf) + ", " + std::to_string(n) + " points, offset " +
                                   std::to_string(offset) + ", spread " + std::to_string(spread);
          ASSERT_TRUE(WithinAnUlp(ours, BruteForceCentroids(pts, leaf))) << what;
          ASSERT_TRUE(MatchesPcl(ours, pcl, leaf)) << what;
          ++cases;
          merged += pts.size() - pcl.size();
        }
      }
    }
  }
  EXPECT_EQ(cases, 5u * 8u * 3u * 2u);
  EXPECT_GT(merged, 100000u);  // the leaves do merge points
  // Non-finite points are skipped; the box and leaves are those of the finite ones.
  std::vector<Vec3f> pts = {
      {0.1f, 0.1f, 0.1f}, {NAN, 0.0f, 0.0f}, {0.2f, 0.3f, 0.1f}, {0.0f, INFINITY, 0.0f}, {3.1f, -2.0f, 0.4f}};
  std::vector<Vec3f> ours = pts;
  VoxelGridCentroids(&ours, 0.5f, &scratch);
  EXPECT_TRUE(WithinAnUlp(ours, BruteForceCentroids(pts, 0.5f)));
  EXPECT_EQ(ours.size(), 2u);
  for (const double res : {0.3, 0.5, 0.9}) {
    MapOptions o;
    o.resolution_m = res;
    o.insert_range_m = 6.0;
    for (const PointScan& scan : TunnelFlight(5, 1800)) {
      FilteredScan f;
      FilterScan(scan, o, &f);
      std::vector<Vec3f> ends = f.raw_endpoints, clears = f.raw_clear_ends;
      ASSERT_TRUE(WithinAnUlp(f.endpoints, BruteForceCentroids(ends, static_cast<float>(res)))) << res;
      ASSERT_TRUE(WithinAnUlp(f.clear_ends, BruteForceCentroids(clears, static_cast<float>(res)))) << res;
      PclVoxelGrid(&ends, static_cast<float>(res));
      PclVoxelGrid(&clears, static_cast<float>(res));
      ASSERT_TRUE(MatchesPcl(f.endpoints, ends, static_cast<float>(res))) << res;
      ASSERT_TRUE(MatchesPcl(f.clear_ends, clears, static_cast<float>(res))) << res;
      ASSERT_LT(f.endpoints.size(), f.raw_endpoints.size());
    }
  }
}

TEST(VoxelWalk, KeyOfIsOctomapsCoordToKeyChecked) {
  octomap::OcTree tree(0.3);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-50.0f, 50.0f);
  std::vector<float> xs = {0.0f,    -0.0f,   0.3f,     -0.3f,    0.6f, -0.6f, 1e-30f,
                           -1e-30f, 9830.0f, -9830.4f, 9830.39f, 1e9f, -1e9f};
  for (int i = 0; i < 20000; ++i) xs.push_back(u(rng));
  for (int i = -100; i <= 100; ++i) xs.push_back(static_cast<float>(0.3 * i));  // on voxel borders
  for (const float x : xs) {
    octomap::key_type want = 0;
    int got = -1;
    const bool ok_want = tree.coordToKeyChecked(static_cast<double>(x), want);
    const bool ok_got = voxel::KeyOf(1.0 / 0.3, x, &got);
    ASSERT_EQ(ok_got, ok_want) << x;
    if (ok_want) {
      ASSERT_EQ(got, static_cast<int>(want)) << x;
    }
  }
}

TEST(VoxelWalk, SegmentVoxelsAreBruteForceSegmentVoxels) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> pos(-20.0f, 20.0f), len(0.0f, 4.0f), dir(-1.0f, 1.0f);
  std::uniform_int_distribution<int> flat(0, 5);
  size_t walked_total = 0, ambiguous = 0;
  for (const double res : {0.3, 0.5, 0.9}) {
    for (int n = 0; n < 20000; ++n) {
      float af[3], bf[3];
      Vec3f d(dir(rng), dir(rng), dir(rng));
      if (flat(rng) == 0) d[flat(rng) % 3] = 0.0f;  // some axis-parallel segments
      d = d.normalized() * len(rng);
      for (int i = 0; i < 3; ++i) {
        af[i] = pos(rng);
        bf[i] = af[i] + d[i];
      }
      double a[3], b[3];
      int ka[3], kb[3];
      for (int i = 0; i < 3; ++i) {
        a[i] = af[i];
        b[i] = bf[i];
        ASSERT_TRUE(voxel::KeyOf(1.0 / res, af[i], &ka[i]));
        ASSERT_TRUE(voxel::KeyOf(1.0 / res, bf[i], &kb[i]));
      }
      // The walk: ka's voxel, then the voxel after each step but the last (which enters kb's).
      std::set<uint64_t> walked;
      int k[3] = {ka[0], ka[1], ka[2]};
      auto pack = [](const int* v) {
        return Pack(OcTreeKey(static_cast<uint16_t>(v[0]), static_cast<uint16_t>(v[1]), static_cast<uint16_t>(v[2])));
      };
      std::vector<uint64_t> visits = {pack(k)};
      voxel::WalkSegment(a, b, ka, kb, res, [&](int axis, int sign) {
        ASSERT_TRUE(sign == 1 || sign == -1);
        k[axis] += sign;
        visits.push_back(pack(k));
      });
      ASSERT_EQ(visits.back(), pack(kb)) << "the walk ends in b's voxel";
      // WalkSegmentButLast: the same steps but the last.
      int kl[3] = {ka[0], ka[1], ka[2]};
      std::vector<uint64_t> but_last = {pack(kl)};
      voxel::WalkSegmentButLast(a, b, ka, kb, res, [&](int axis, int sign) {
        kl[axis] += sign;
        but_last.push_back(pack(kl));
      });
      if (visits.size() == 1) {
        ASSERT_EQ(but_last, visits) << "no step when a and b share a voxel";
      } else {
        ASSERT_EQ(but_last, std::vector<uint64_t>(visits.begin(), visits.end() - 1));
      }
      ASSERT_EQ(visits.size(), 1u + std::abs(kb[0] - ka[0]) + std::abs(kb[1] - ka[1]) + std::abs(kb[2] - ka[2]));
      visits.pop_back();
      walked.insert(visits.begin(), visits.end());
      ASSERT_EQ(walked.size(), visits.size()) << "no voxel twice";
      SegmentVoxels want = BruteForceSegment(a, b, res);
      want.crossed.erase(pack(kb));
      want.touched.erase(pack(kb));
      for (const uint64_t c : want.crossed) ASSERT_TRUE(walked.count(c)) << "a crossed voxel is missing, res " << res;
      for (const uint64_t w : walked) ASSERT_TRUE(want.touched.count(w)) << "a voxel off the segment, res " << res;
      ambiguous += want.touched.size() != want.crossed.size();
      walked_total += walked.size();
    }
  }
  EXPECT_GT(walked_total, 100000u);  // the cases are not all trivial
  EXPECT_LT(ambiguous, 100u);        // and almost none rests on the tolerance
}

// One filtered scan into an empty map: the free voxels are those of the whole filtered rays
// (OctoMap's computeRayKeys) and of every raw ray's last ray_tail_voxels voxel edges (brute force
// as above), minus the occupied ones (every return's voxel, OctoMap's coordToKey).
TEST_P(StockOracle, OneScanFreeSetIsFilteredRaysPlusBruteForceTails) {
  MapOptions o;
  o.resolution_m = GetParam();
  o.insert_range_m = 6.0;
  o.ray_tail_voxels = 2.5;
  const PointScan scan = TunnelFlight(2, 1800)[1];
  FilteredScan f;
  FilterScan(scan, o, &f);
  octomap::OcTree tree(o.resolution_m);
  const octomap::point3d origin(static_cast<float>(f.origin.x()), static_cast<float>(f.origin.y()),
                                static_cast<float>(f.origin.z()));
  std::set<uint64_t> occupied, strict, loose;
  for (const Vec3f& p : f.raw_endpoints) occupied.insert(Pack(tree.coordToKey(octomap::point3d(p.x(), p.y(), p.z()))));
  octomap::KeyRay ray;
  for (const auto* list : {&f.endpoints, &f.clear_ends})
    for (const Vec3f& p : *list) {
      ASSERT_TRUE(tree.computeRayKeys(origin, octomap::point3d(p.x(), p.y(), p.z()), ray));
      for (const OcTreeKey& k : ray) strict.insert(Pack(k)), loose.insert(Pack(k));
    }
  const double tail_m = o.ray_tail_voxels * o.resolution_m;
  const Vec3f of = f.origin.cast<float>();
  for (const auto* list : {&f.raw_endpoints, &f.raw_clear_ends})
    for (const Vec3f& p : *list) {
      const Vec3f d = p - of;
      const double r = d.norm();
      const Vec3f from = r > tail_m ? Vec3f(of + d * static_cast<float>(1.0 - tail_m / r)) : of;
      const double a[3] = {from.x(), from.y(), from.z()}, b[3] = {p.x(), p.y(), p.z()};
      SegmentVoxels v = BruteForceSegment(a, b, o.resolution_m);
      const uint64_t end = Pack(tree.coordToKey(octomap::point3d(p.x(), p.y(), p.z())));
      v.crossed.erase(end);
      v.touched.erase(end);
      strict.insert(v.crossed.begin(), v.crossed.end());
      loose.insert(v.touched.begin(), v.touched.end());
    }
  for (const int threads : {1, 2}) {  // the serial walk, and the blocks merged in ray order
    o.threads = threads;
    OccupancyMap map(o);
    map.Integrate(scan);
    std::set<uint64_t> free_ours, occ_ours;
    for (const auto& [k, st] : ExpandLeaves(map.tree())) (st == VoxelState::kFree ? free_ours : occ_ours).insert(k);
    EXPECT_EQ(occ_ours, occupied) << threads << " threads";
    size_t missing = 0, extra = 0;
    for (const uint64_t k : strict) missing += !occupied.count(k) && !free_ours.count(k);
    for (const uint64_t k : free_ours) extra += !loose.count(k);
    EXPECT_EQ(missing, 0u) << "of " << strict.size() << " voxels a ray crosses, " << threads << " threads";
    EXPECT_EQ(extra, 0u) << "of " << free_ours.size() << " free voxels, " << threads << " threads";
  }
  EXPECT_GT(loose.size(), strict.size() / 2);
}

// The scan update on 1, 2, 3 threads and TBB's default: the same change sets, key for key and in the
// same order, after every scan, and the same tree node for node (the tail walk runs in fixed
// blocks of rays whose cells are merged in ray order, so the schedule cannot show). 28800 rays
// per scan: 15 blocks.
TEST(Determinism, SameMapAndChangeSetsForAnyThreadCount) {
  const auto scans = TunnelFlight(8, 1800);
  for (const double res : {0.3, 0.5}) {
    MapOptions o;
    o.resolution_m = res;
    o.insert_range_m = 6.0;
    o.threads = 1;
    OccupancyMap serial(o);
    std::vector<OccupancyMap*> maps;
    std::vector<std::unique_ptr<OccupancyMap>> owned;
    for (const int threads : {2, 3, 0}) {
      o.threads = threads;
      owned.push_back(std::make_unique<OccupancyMap>(o));
      maps.push_back(owned.back().get());
    }
    size_t changes = 0;
    for (const PointScan& s : scans) {
      const ChangeSet want = serial.Integrate(s);
      changes += want.size();
      for (OccupancyMap* m : maps) {
        const ChangeSet& got = m->Integrate(s);
        ASSERT_EQ(got.newly_known, want.newly_known) << "res " << res << ", threads " << m->options().threads;
        ASSERT_EQ(got.state_changed, want.state_changed) << "res " << res << ", threads " << m->options().threads;
        ASSERT_EQ(got.free_updates, want.free_updates);
        ASSERT_EQ(got.occupied_updates, want.occupied_updates);
      }
    }
    EXPECT_GT(changes, 1000u);
    for (OccupancyMap* m : maps) {
      ASSERT_EQ(m->tree().size(), serial.tree().size());
      auto it_serial = serial.tree().begin_tree();
      for (auto it = m->tree().begin_tree(), end = m->tree().end_tree(); it != end; ++it, ++it_serial) {
        ASSERT_EQ(it.getKey(), it_serial.getKey());
        ASSERT_EQ(it.getDepth(), it_serial.getDepth());
        ASSERT_EQ(it->getLogOdds(), it_serial->getLogOdds());
      }
      const VolumeStats a = m->TrackedVolumes(), b = serial.TrackedVolumes();
      EXPECT_EQ(a.free_volume_m3, b.free_volume_m3);
      EXPECT_EQ(a.occupied_volume_m3, b.occupied_volume_m3);
    }
  }
}

// ------------------------------------------------------------------------------------------------

TEST(DistanceToObstacle, MatchesBruteForce) {
  MapOptions o;
  o.resolution_m = 0.5;
  o.insert_range_m = 20.0;
  OccupancyMap map(o);
  const Aabb room{{-4.0, -4.0, -2.0}, {4.0, 4.0, 2.0}};
  const auto dirs = analytic::RayDirections(Sphere());
  for (int i = 0; i < 6; ++i) map.Integrate(analytic::ScanBox(room, At(0.25, 0.25, 0.25), dirs, 30.0));
  std::vector<Vec3> occupied;
  for (const auto& [k, st] : ExpandLeaves(map.tree()))
    if (st == VoxelState::kOccupied)
      occupied.push_back(map.Center(
          OcTreeKey(static_cast<uint16_t>(k >> 32), static_cast<uint16_t>(k >> 16), static_cast<uint16_t>(k))));
  ASSERT_GT(occupied.size(), 100u);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  for (int q = 0; q < 300; ++q) {
    const Vec3 p(u(rng), u(rng), 0.5 * u(rng));
    const double radius = q % 2 ? 1.5 : 3.0;
    double want = radius;
    for (const Vec3& c : occupied) want = std::min(want, (c - p).norm());
    EXPECT_NEAR(map.DistanceToObstacle(p, radius), want, 1e-4) << p.transpose();
  }
  EXPECT_DOUBLE_EQ(map.DistanceToObstacle(Vec3(100, 100, 100), 2.0), 2.0);
}

// ------------------------------------------------------------------------------------------------

TEST(Save, BinaryAndFullFilesReadBackByOctoMap) {
  MapOptions o;
  o.resolution_m = 0.3;
  OccupancyMap map(o);
  analytic::LidarPattern vlp;
  map.Integrate(analytic::ScanTunnel(0.0, 0.0, 3.0, At(0.0, 0.2, 0.1, 0.3), analytic::RayDirections(vlp), 100.0));
  const std::filesystem::path dir = std::filesystem::path(CAVEBENCH_BINARY_DIR) / "mapping_test_save";
  std::filesystem::create_directories(dir);

  const std::string bt = (dir / "map.bt").string();
  map.Save(bt);
  octomap::OcTree read_bt(0.1);
  ASSERT_TRUE(read_bt.readBinary(bt));
  EXPECT_DOUBLE_EQ(read_bt.getResolution(), 0.3);
  EXPECT_EQ(ExpandLeaves(read_bt), ExpandLeaves(map.tree()));

  const std::string ot = (dir / "map.ot").string();
  map.Save(ot);
  std::unique_ptr<octomap::AbstractOcTree> abstract(octomap::AbstractOcTree::read(ot));
  ASSERT_NE(abstract, nullptr);
  auto* read_ot = dynamic_cast<octomap::OcTree*>(abstract.get());
  ASSERT_NE(read_ot, nullptr);
  ASSERT_EQ(read_ot->getNumLeafNodes(), map.tree().getNumLeafNodes());
  for (auto it = map.tree().begin_leafs(), end = map.tree().end_leafs(); it != end; ++it) {
    const octomap::OcTreeNode* n = read_ot->search(it.getKey(), it.getDepth());
    ASSERT_NE(n, nullptr);
    EXPECT_FLOAT_EQ(n->getLogOdds(), it->getLogOdds());
  }
  EXPECT_THROW(map.Save((dir / "map.txt").string()), InputError);
  for (const auto& e : std::filesystem::directory_iterator(dir))
    EXPECT_TRUE(e.path().extension() == ".bt" || e.path().extension() == ".ot") << "left behind: " << e.path();
}

// ------------------------------------------------------------------------------------------------

TEST(SurfaceVolume, HandCount) {
  SurfaceVolume sv(0.5);
  PointScan s;
  auto add = [&](double x, double y, double z, bool hit) {
    s.points_world.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
    s.points_sensor.push_back(s.points_world.back());
    s.hit.push_back(hit ? 1 : 0);
  };
  add(0.1, 0.1, 0.1, true);     // voxel (0, 0, 0)
  add(0.2, 0.4, 0.3, true);     // same voxel
  add(0.6, 0.0, 0.0, true);     // (1, 0, 0)
  add(-0.1, 0.0, 0.0, true);    // (-1, 0, 0): floor, not truncation
  add(-0.1, -0.4, 0.49, true);  // (-1, -1, 0)
  add(5.0, 5.0, 5.0, false);    // a miss: not a surface
  sv.Add(s);
  EXPECT_EQ(sv.num_voxels(), 4u);
  EXPECT_DOUBLE_EQ(sv.volume_m3(), 4 * 0.125);
  sv.Add(s);  // the same returns again: no new voxels
  EXPECT_EQ(sv.num_voxels(), 4u);
  EXPECT_THROW(SurfaceVolume(0.0), InputError);
}

// The blocks of bits count what a brute-force std::set of floor(p / voxel) counts, as does the
// plain hash set, over random returns on both sides of every axis' zero, many scans of which revisit
// the same voxels and blocks, and most of whose consecutive returns fall into different blocks.
TEST(SurfaceVolume, BlocksCountAsTheBruteForceSet) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-40.0, 40.0);
  std::set<std::array<int64_t, 3>> brute, brute_ranged;
  SurfaceVolume blocks(0.5), plain(0.5), ranged(0.5);
  plain.set_plain(true);
  auto voxel = [](const Vec3& p) {
    return std::array<int64_t, 3>{static_cast<int64_t>(std::floor(p.x() / 0.5)),
                                  static_cast<int64_t>(std::floor(p.y() / 0.5)),
                                  static_cast<int64_t>(std::floor(p.z() / 0.5))};
  };
  for (int scan = 0; scan < 30; ++scan) {
    PointScan s;
    s.T_world_sensor = Iso3::Identity();
    s.T_world_sensor.translation() = Vec3(0.7 * scan - 10.0, 0.3, -0.2);
    for (int i = 0; i < 2000; ++i) {
      // Half the returns in a small region every scan (revisits), half anywhere.
      const double k = i % 2 == 0 ? 0.1 : 1.0;
      s.points_world.emplace_back(static_cast<float>(k * u(rng)), static_cast<float>(k * u(rng)),
                                  static_cast<float>(k * u(rng)));
      s.points_sensor.push_back(s.points_world.back());
      s.hit.push_back(i % 7 == 0 ? 0 : 1);
      if (s.hit.back() == 1) {
        const Vec3 p = s.points_world.back().cast<double>();
        brute.insert(voxel(p));
        if ((p - s.T_world_sensor.translation()).norm() <= 20.0) brute_ranged.insert(voxel(p));
      }
    }
    // A return 600 km off (beyond the fast path's 2^20 voxels) and one that is not finite.
    s.points_world.emplace_back(6.0e5f, 1.0f, 1.0f);
    s.points_world.emplace_back(std::numeric_limits<float>::quiet_NaN(), 1.0f, 1.0f);
    for (int i = 0; i < 2; ++i) {
      s.points_sensor.push_back(s.points_world.back());
      s.hit.push_back(1);
    }
    brute.insert(voxel(Vec3(6.0e5, 1.0, 1.0)));
    blocks.Add(s);
    plain.Add(s);
    ranged.Add(s, 20.0);
    ASSERT_EQ(blocks.num_voxels(), brute.size()) << "scan " << scan;
    ASSERT_EQ(plain.num_voxels(), brute.size()) << "scan " << scan;
    ASSERT_EQ(ranged.num_voxels(), brute_ranged.size()) << "scan " << scan;
  }
  EXPECT_GT(brute.size(), 20000u);
  EXPECT_GT(brute.size(), brute_ranged.size() + 1000);
}

// A voxel edge that is not a power of two divides instead of multiplying: the same count as the
// brute-force set of floor(p / voxel), and returns beyond max_range_m are left out.
TEST(SurfaceVolume, OddVoxelEdgeAndRangeLimitCountAsTheBruteForceSet) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-12.0, 12.0);
  std::set<std::array<int64_t, 3>> brute;
  SurfaceVolume sv(0.3);
  for (int scan = 0; scan < 10; ++scan) {
    PointScan s;
    s.T_world_sensor = Iso3::Identity();
    s.T_world_sensor.translation() = Vec3(0.5 * scan, -0.2 * scan, 0.1);
    for (int i = 0; i < 3000; ++i) {
      s.points_world.emplace_back(static_cast<float>(u(rng)), static_cast<float>(u(rng)), static_cast<float>(u(rng)));
      s.points_sensor.push_back(s.points_world.back());
      s.hit.push_back(1);
      const Vec3 p = s.points_world.back().cast<double>();
      if ((p - s.T_world_sensor.translation()).norm() <= 10.0)
        brute.insert({static_cast<int64_t>(std::floor(p.x() / 0.3)), static_cast<int64_t>(std::floor(p.y() / 0.3)),
                      static_cast<int64_t>(std::floor(p.z() / 0.3))});
    }
    sv.Add(s, 10.0);
    ASSERT_EQ(sv.num_voxels(), brute.size()) << "scan " << scan;
  }
}

TEST(SurfaceVolume, BoxRoomWallArea) {
  // Every return of a dense scan of a box room lies on its walls: the voxel count is between the
  // wall area over the voxel face (a lower bound for a plane through a grid) and 3x that.
  const Aabb room{{-3.1, -2.2, -1.3}, {3.3, 2.4, 1.9}};
  SurfaceVolume sv(0.5);
  sv.Add(analytic::ScanBox(room, At(0.1, 0.1, 0.1), analytic::RayDirections(Sphere()), 30.0));
  const Vec3 s = room.Size();
  const double area = 2 * (s.x() * s.y() + s.y() * s.z() + s.x() * s.z());
  const double faces = area / 0.25;
  EXPECT_GE(sv.num_voxels(), 0.95 * faces);
  EXPECT_LE(sv.num_voxels(), 1.5 * faces);
}

}  // namespace
}  // namespace cb::mapping
