#include "mapping/occupancy_map.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <unordered_map>
#include <type_traits>
#include <unordered_set>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/timer.h"
#include "mapping/scan_filter.h"
#include "mapping/voxel_walk.h"

namespace cb::mapping {

using octomap::OcTreeKey;
using octomap::OcTreeNode;

const char* ToString(VoxelState s) {
  switch (s) {
    case VoxelState::kUnknown:
      return "unknown";
    case VoxelState::kFree:
      return "free";
    case VoxelState::kOccupied:
      return "occupied";
  }
  return "?";
}

void ChangeSet::Clear() {
  newly_known.clear();
  state_changed.clear();
  points_in = points_cropped = endpoints = clear_rays = free_updates = occupied_updates = 0;
  filter_s = 0.0;
}

// ------------------------------------------------------------------------------------------------
// The tree, with the two things the stock OcTree does not offer publicly: a lazy leaf update
// that learns the voxel's state before on its way down (octomap's updateNode searches first, then
// descends again), and a bottom-up inner-node update (prune or recompute) restricted to
// the paths of the keys a scan touched. octomap's own updateInnerOccupancy() walks the whole tree,
// which grows with the map; this costs O(keys * depth) per scan and leaves the tree exactly as
// eager updates (lazy_eval = false) would: pruned where possible, inner values the max of children.
class OccupancyMap::Tree : public octomap::OcTree {
 public:
  using octomap::OcTree::OcTree;

  /// A lazy leaf update (octomap's updateNodeRecurs with lazy_eval = true) with the search
  /// OctoMap's updateNode starts with folded into the same descent: `*before` gets the voxel's
  /// state before, from the node that held it (the leaf, or the pruned inner leaf that covered it;
  /// unknown when there was none); when that node is already clamped in the direction of the
  /// update (OctoMap's early abort) nothing changes and nullptr is returned. Otherwise as
  /// updateNodeRecurs(lazy_eval = true): a pruned node on the way is expanded, missing children
  /// created, and the leaf's log-odds updated and clamped; the leaf is returned.
  OcTreeNode* UpdateLeafLazyChecked(const OcTreeKey& key, float log_odds_update, float clamp_lo, float clamp_hi,
                                    VoxelState* before) {
    *before = VoxelState::kUnknown;
    auto aborted = [&](const OcTreeNode* n) {
      *before = isNodeOccupied(n) ? VoxelState::kOccupied : VoxelState::kFree;
      return (log_odds_update >= 0 && n->getLogOdds() >= clamp_hi) ||
             (log_odds_update <= 0 && n->getLogOdds() <= clamp_lo);
    };
    bool just_created = false;
    if (root == nullptr) {
      root = new OcTreeNode();
      ++tree_size;
      just_created = true;
    }
    OcTreeNode* node = root;
    for (int level = static_cast<int>(tree_depth) - 1; level >= 0; --level) {
      const unsigned pos = octomap::computeChildIdx(key, level);
      bool created = false;
      if (!nodeChildExists(node, pos)) {
        const bool was_leaf = !nodeHasChildren(node);
        if (was_leaf && !just_created) {  // a pruned leaf covering the voxel
          if (aborted(node)) return nullptr;
          expandNode(node);
        } else {
          createNodeChild(node, pos);
          created = true;
        }
        inner_nodes_ += was_leaf;  // it has a child now
      }
      node = getNodeChild(node, pos);
      just_created = created;
    }
    if (!just_created && *before == VoxelState::kUnknown && aborted(node)) return nullptr;
    updateNodeLogOdds(node, log_odds_update);
    return node;
  }

  /// `codes` are the Morton codes (see MortonCode) of the updated leaves, sorted ascending.
  void UpdateInnerAlong(const std::vector<uint64_t>& codes) {
    if (root == nullptr || codes.empty()) return;
    UpdateInnerRecurs(root, static_cast<int>(tree_depth) - 1, codes.data(), codes.data() + codes.size());
  }

  /// Interleaves the key bits so that, level by level from the root, the three bits are the
  /// child index octomap uses (computeChildIdx): bit 0 from k[0], bit 1 from k[1], bit 2 from k[2].
  static uint64_t MortonCode(const OcTreeKey& key) {
    uint64_t code = 0;
    for (int level = 15; level >= 0; --level) {
      const uint64_t idx =
          ((key.k[0] >> level) & 1u) | (((key.k[1] >> level) & 1u) << 1) | (((key.k[2] >> level) & 1u) << 2);
      code |= idx << (3 * level);
    }
    return code;
  }

 private:
  // `level` is the bit level that selects the children of `node` (tree_depth - 1 at the root).
  void UpdateInnerRecurs(OcTreeNode* node, int level, const uint64_t* begin, const uint64_t* end) {
    if (level > 0) {
      const uint64_t* it = begin;
      while (it != end) {
        const unsigned idx = static_cast<unsigned>((*it >> (3 * level)) & 7u);
        const uint64_t* run_end = it;
        while (run_end != end && ((*run_end >> (3 * level)) & 7u) == idx) ++run_end;
        if (nodeChildExists(node, idx)) {
          OcTreeNode* child = getNodeChild(node, idx);
          if (nodeHasChildren(child)) UpdateInnerRecurs(child, level - 1, it, run_end);
        }
        it = run_end;
      }
    }
    if (nodeHasChildren(node)) {
      if (pruneNode(node))
        --inner_nodes_;  // its children (all leaves) are gone
      else
        node->updateOccupancyChildren();
    }
  }

 public:
  /// octomap's memoryUsage() without its walk over the whole tree to count the leaves: the
  /// nodes with children are counted as the two functions above create and prune them (the only
  /// changes the map makes to its tree). Equal to memoryUsage() (tests/mapping).
  size_t MemoryUsageCounted() const {
    return sizeof(octomap::OcTreeBaseImpl<OcTreeNode, octomap::AbstractOccupancyOcTree>) +
           memoryUsageNode() * tree_size + inner_nodes_ * sizeof(OcTreeNode* [8]);
  }

 private:
  size_t inner_nodes_ = 0;  // nodes with at least one child (nodeHasChildren)
};

// ------------------------------------------------------------------------------------------------

// The voxels one scan touches, each once, with what it saw (free, occupied or both). Every key of a
// scan lies within the insertion range of its origin, so the marks live in a dense byte grid around
// the origin's key (no hashing, unlike octomap::KeySet, and cleared through the list of touched
// keys); keys outside it (or every key, when the grid would be too large) go to a hash map.
class ScanMarks {
 public:
  static constexpr uint8_t kFree = 1, kOccupied = 2;

  void Reset(const OcTreeKey& center, int half_extent) {
    for (const OcTreeKey& k : touched_) {
      const ptrdiff_t i = DenseIndex(k);
      if (i >= 0) dense_[i] = 0;
    }
    touched_.clear();
    sparse_.clear();
    const size_t side = 2 * static_cast<size_t>(half_extent) + 1;
    if (side * side * side > (size_t{1} << 25)) {  // over 32 MB: hash everything
      side_ = 0;
      return;
    }
    if (side != side_) {
      side_ = side;
      dense_.assign(side * side * side, 0);
      stride_[0] = 1;
      stride_[1] = static_cast<ptrdiff_t>(side);
      stride_[2] = static_cast<ptrdiff_t>(side * side);
    }
    for (int i = 0; i < 3; ++i) lo_[i] = static_cast<int>(center[i]) - half_extent;
  }

  void Mark(const OcTreeKey& k, uint8_t what) {
    const ptrdiff_t i = DenseIndex(k);
    uint8_t& m = i >= 0 ? dense_[i] : sparse_[k];
    if (m == 0) touched_.push_back(k);
    m |= what;
  }

  uint8_t Get(const OcTreeKey& k) const {
    const ptrdiff_t i = DenseIndex(k);
    if (i >= 0) return dense_[i];
    auto it = sparse_.find(k);
    return it == sparse_.end() ? 0 : it->second;
  }

  /// Every key marked since Reset, once, in the order first marked.
  const std::vector<OcTreeKey>& touched() const { return touched_; }

  /// Marks as free the voxels the segment from a (key ka) to b (key kb) crosses, b's voxel
  /// excepted (voxel::WalkSegment), every key through Mark: the path for segments that leave the
  /// dense grid (or when there is none).
  void MarkSegmentFree(const double a[3], const double b[3], const int ka[3], const int kb[3], double res) {
    OcTreeKey key(static_cast<uint16_t>(ka[0]), static_cast<uint16_t>(ka[1]), static_cast<uint16_t>(ka[2]));
    const OcTreeKey end(static_cast<uint16_t>(kb[0]), static_cast<uint16_t>(kb[1]), static_cast<uint16_t>(kb[2]));
    if (key == end) return;
    Mark(key, kFree);
    voxel::WalkSegmentButLast(a, b, ka, kb, res, [&](int axis, int sign) {
      key[axis] = static_cast<uint16_t>(key[axis] + sign);
      Mark(key, kFree);
    });
  }

  // The dense grid, for the tail walks (which read it, and write it through MarkDenseFree).
  bool has_dense() const { return side_ != 0; }
  size_t dense_size() const { return dense_.size(); }
  const uint8_t* dense() const { return dense_.data(); }
  const ptrdiff_t* strides() const { return stride_; }
  /// Index of the key (k0, k1, k2) in the dense grid, -1 outside it (or without one).
  ptrdiff_t DenseIndex(int k0, int k1, int k2) const {
    const int d0 = k0 - lo_[0], d1 = k1 - lo_[1], d2 = k2 - lo_[2];
    const int side = static_cast<int>(side_);
    // One unsigned comparison per axis tests 0 <= d < side (and fails without a grid: side 0).
    if (static_cast<unsigned>(d0) >= static_cast<unsigned>(side) ||
        static_cast<unsigned>(d1) >= static_cast<unsigned>(side) ||
        static_cast<unsigned>(d2) >= static_cast<unsigned>(side))
      return -1;
    return d0 + stride_[1] * d1 + stride_[2] * d2;
  }
  /// Marks dense cell `index` free (a no-op when it already holds a mark: only "seen as
  /// occupied" matters once a voxel is marked).
  void MarkDenseFree(ptrdiff_t index) {
    uint8_t& m = dense_[index];
    if (m != 0) return;
    m = kFree;
    touched_.push_back(KeyOfIndex(index));
  }
  /// The same, for a caller that has tested the cell (dense_mutable()[index] == 0) itself.
  void MarkUnmarkedDenseFree(ptrdiff_t index) { MarkUnmarkedDense(index, kFree); }
  void MarkUnmarkedDense(ptrdiff_t index, uint8_t what) {
    dense_[index] = what;
    touched_.push_back(KeyOfIndex(index));
  }
  uint8_t* dense_mutable() { return dense_.data(); }

 private:
  ptrdiff_t DenseIndex(const OcTreeKey& k) const { return DenseIndex(k[0], k[1], k[2]); }

  OcTreeKey KeyOfIndex(ptrdiff_t index) const {
    const ptrdiff_t side = static_cast<ptrdiff_t>(side_);
    const ptrdiff_t d0 = index % side, d12 = index / side;
    return OcTreeKey(static_cast<uint16_t>(lo_[0] + d0), static_cast<uint16_t>(lo_[1] + d12 % side),
                     static_cast<uint16_t>(lo_[2] + d12 / side));
  }

  size_t side_ = 0;
  ptrdiff_t stride_[3] = {0, 0, 0};  // of each key axis in the dense index
  int lo_[3] = {0, 0, 0};
  std::vector<uint8_t> dense_;
  std::unordered_map<OcTreeKey, uint8_t, OcTreeKey::KeyHash> sparse_;
  std::vector<OcTreeKey> touched_;
};

namespace {

// The rays' tails (MapOptions::ray_tail_voxels): rays [begin, end) of the raw returns followed by
// the raw clearing ends, each cleared over its last tail_m before its end. `visit(index)` gets the
// dense-grid index of each voxel a tail crosses, its end voxel excepted, in ray order; the index of
// a ray whose tail leaves the dense grid goes to `outside` (for ScanMarks::MarkSegmentFree). The
// arithmetic is the one of the free-set oracle (tests/mapping OneScanFreeSetIs...): the tail starts
// at o + d (1 - tail / |d|), |d| in float, or at the origin for a ray shorter than the tail.
// `marked(index)` tells whether a cell already holds a mark (from the scan so far, as the caller
// sees it); a ray whose whole key box (b's cell aside) is marked is not walked, since its visits
// could only repeat marks, nor is a ray whose end voxel's every possible tail is (EndVoxelCovered),
// so visit() may see fewer repeats but never misses a first visit.
struct TailRays {
  const float* points[2];  // x, y, z of the raw returns, then of the raw clearing ends
  size_t count[2];
  float origin[3];
  double tail_m, inv_res, res;
  size_t size() const { return count[0] + count[1]; }
};

// Whether every cell but b's that the tail of any ray ending in voxel kb could cross already holds
// a mark (`marked(index)`), so that no such ray would mark anything: the box of every tail start
// point o + d (1 - tail / |d|) for an end point in kb's voxel, bounded by interval arithmetic
// (|d| between the voxel's nearest and farthest points from o, widened by `margin` for the float
// rounding of the tail's own arithmetic), joined with kb. False when that box reaches outside the
// dense grid, holds more than kMaxCells cells, or the voxel comes within the tail of the origin
// (such tails start at the origin).
template <class Marked>
bool EndVoxelCovered(const TailRays& rays, const ScanMarks& marks, const int kb[3], Marked&& marked) {
  constexpr int kMaxCells = 64;
  const double res = rays.res;
  double lo[3], hi[3];
  double margin = 1e-3;
  for (int i = 0; i < 3; ++i) margin = std::max(margin, 4e-6 * std::abs(static_cast<double>(rays.origin[i])));
  double rmin2 = 0.0, rmax2 = 0.0;
  for (int i = 0; i < 3; ++i) {
    lo[i] = static_cast<double>(kb[i] - voxel::kMaxVal) * res - rays.origin[i] - margin;
    hi[i] = static_cast<double>(kb[i] - voxel::kMaxVal + 1) * res - rays.origin[i] + margin;
    const double nearest = std::clamp(0.0, lo[i], hi[i]);
    rmin2 += nearest * nearest;
    rmax2 += std::max(lo[i] * lo[i], hi[i] * hi[i]);
  }
  const double rmin = std::sqrt(rmin2), rmax = std::sqrt(rmax2);
  if (rmin <= rays.tail_m + margin) return false;
  const double fmin = 1.0 - rays.tail_m / rmin, fmax = 1.0 - rays.tail_m / rmax;  // both in (0, 1)
  int box_lo[3], box_hi[3];
  int cells = 1;
  for (int i = 0; i < 3; ++i) {
    const double s_lo = std::min(lo[i] * fmin, lo[i] * fmax) + rays.origin[i] - margin;
    const double s_hi = std::max(hi[i] * fmin, hi[i] * fmax) + rays.origin[i] + margin;
    const double y_lo = rays.inv_res * s_lo, y_hi = rays.inv_res * s_hi;
    if (!(y_lo >= -static_cast<double>(voxel::kMaxVal) && y_hi < static_cast<double>(voxel::kMaxVal))) return false;
    box_lo[i] = std::min(voxel::FloorToInt(y_lo) + voxel::kMaxVal, kb[i]);
    box_hi[i] = std::max(voxel::FloorToInt(y_hi) + voxel::kMaxVal, kb[i]);
    cells *= box_hi[i] - box_lo[i] + 1;
  }
  if (cells > kMaxCells) return false;
  const ptrdiff_t end_index = marks.DenseIndex(kb[0], kb[1], kb[2]);
  for (int z = box_lo[2]; z <= box_hi[2]; ++z)
    for (int y = box_lo[1]; y <= box_hi[1]; ++y)
      for (int x = box_lo[0]; x <= box_hi[0]; ++x) {
        const ptrdiff_t index = marks.DenseIndex(x, y, z);
        if (index < 0) return false;
        if (index != end_index && !marked(index)) return false;
      }
  return true;
}

template <class Marked, class Visit>
void WalkTails(const TailRays& rays, const ScanMarks& marks, size_t begin, size_t end, std::vector<uint32_t>* outside,
               Marked&& marked, Visit&& visit) {
  const ptrdiff_t* stride = marks.strides();
  // Boxes found covered, by (a's key, b's key); ~0 (no valid key: keys are 16 bits) when empty.
  constexpr int kCoveredBits = 8;
  uint64_t covered_a[1 << kCoveredBits], covered_b[1 << kCoveredBits];
  std::fill(std::begin(covered_a), std::end(covered_a), ~uint64_t{0});
  std::fill(std::begin(covered_b), std::end(covered_b), ~uint64_t{0});
  // End voxels, by b's key, and whether EndVoxelCovered held when first seen (marks only
  // accumulate, so a covered end voxel stays covered). Most rays end in a voxel whose every
  // possible tail is covered, and are skipped on their end key alone: no square root, no
  // division, no start key. Without it, those rays would be skipped only by the (start, end) box
  // cache below, after their start points were computed; with it, most of a cave scan's rays cost
  // one end-key lookup.
  constexpr int kEndBits = 9;
  uint64_t end_key[1 << kEndBits];
  bool end_covered[1 << kEndBits];
  std::fill(std::begin(end_key), std::end(end_key), ~uint64_t{0});
  for (size_t ray = begin; ray < end; ++ray) {
    const float* p = ray < rays.count[0] ? rays.points[0] + 3 * ray : rays.points[1] + 3 * (ray - rays.count[0]);
    int kb[3] = {0, 0, 0};
    // & rather than &&: no branch per key.
    const bool inside_b = voxel::KeyOf(rays.inv_res, p[0], &kb[0]) & voxel::KeyOf(rays.inv_res, p[1], &kb[1]) &
                          voxel::KeyOf(rays.inv_res, p[2], &kb[2]);
    if (!inside_b) continue;  // outside the tree: OctoMap's computeRayKeys fails on it too
    const uint64_t box_b = (uint64_t(kb[0]) << 32) | (uint64_t(kb[1]) << 16) | uint64_t(kb[2]);
    const size_t end_slot = (box_b * 0x9E3779B97F4A7C15ull) >> (64 - kEndBits);
    if (end_key[end_slot] != box_b) {
      end_key[end_slot] = box_b;
      end_covered[end_slot] = EndVoxelCovered(rays, marks, kb, marked);
    }
    if (end_covered[end_slot]) continue;  // its walk could only repeat marks
    // The tail's start point (the arithmetic of the free-set oracle, see TailRays).
    const float dx = p[0] - rays.origin[0], dy = p[1] - rays.origin[1], dz = p[2] - rays.origin[2];
    const double r = std::sqrt(dx * dx + dy * dy + dz * dz);  // Vec3f::norm(), in float
    const float f = r > rays.tail_m ? static_cast<float>(1.0 - rays.tail_m / r) : 0.0f;
    const float from[3] = {r > rays.tail_m ? rays.origin[0] + dx * f : rays.origin[0],
                           r > rays.tail_m ? rays.origin[1] + dy * f : rays.origin[1],
                           r > rays.tail_m ? rays.origin[2] + dz * f : rays.origin[2]};
    int ka[3] = {0, 0, 0};
    double a[3], b[3];
    bool inside = true;
    for (int i = 0; i < 3; ++i) {
      inside = inside & voxel::KeyOf(rays.inv_res, from[i], &ka[i]);
      a[i] = from[i];
      b[i] = p[i];
    }
    if (!inside) continue;
    if (((ka[0] ^ kb[0]) | (ka[1] ^ kb[1]) | (ka[2] ^ kb[2])) == 0) continue;
    ptrdiff_t index = marks.DenseIndex(ka[0], ka[1], ka[2]);
    const ptrdiff_t end_index = marks.DenseIndex(kb[0], kb[1], kb[2]);
    if ((index | end_index) < 0) {  // either end outside; the walk stays in the box of its end keys
      outside->push_back(static_cast<uint32_t>(ray));
      continue;
    }
    ptrdiff_t step[3];
    for (int i = 0; i < 3; ++i) step[i] = kb[i] >= ka[i] ? stride[i] : -stride[i];
    // The walk never leaves the box of its end keys (voxel::WalkSegment). When every cell of
    // that box but b's already holds a mark, it would mark nothing: skip it (and its divisions).
    // Rays of one channel at neighbouring azimuths mostly share both end keys: the boxes found
    // covered are remembered (marks only accumulate, so a covered box stays covered).
    const uint64_t box_a = (uint64_t(ka[0]) << 32) | (uint64_t(ka[1]) << 16) | uint64_t(ka[2]);
    const size_t slot = ((box_a * 0x9E3779B97F4A7C15ull) ^ (box_b * 0xC2B2AE3D27D4EB4Full)) >> (64 - kCoveredBits);
    if (covered_a[slot] == box_a && covered_b[slot] == box_b) continue;
    {
      const int e0 = std::abs(kb[0] - ka[0]), e1 = std::abs(kb[1] - ka[1]), e2 = std::abs(kb[2] - ka[2]);
      bool covered = true;
      ptrdiff_t c2 = index;
      for (int z = 0; z <= e2 && covered; ++z, c2 += step[2]) {
        ptrdiff_t c1 = c2;
        for (int y = 0; y <= e1 && covered; ++y, c1 += step[1]) {
          ptrdiff_t c0 = c1;
          for (int x = 0; x <= e0; ++x, c0 += step[0]) {
            if (c0 != end_index && !marked(c0)) {
              covered = false;
              break;
            }
          }
        }
      }
      if (covered) {
        covered_a[slot] = box_a;
        covered_b[slot] = box_b;
        continue;
      }
    }
    visit(index);
    voxel::WalkSegmentButLast(a, b, ka, kb, rays.res, [&](int axis, int) {
      index += step[axis];
      visit(index);
    });
  }
}

// The tail walk of a ray that leaves the dense grid, through the marks' generic path.
void MarkTailOutside(const TailRays& rays, uint32_t ray, ScanMarks* marks) {
  const float* p = ray < rays.count[0] ? rays.points[0] + 3 * ray : rays.points[1] + 3 * (ray - rays.count[0]);
  const float dx = p[0] - rays.origin[0], dy = p[1] - rays.origin[1], dz = p[2] - rays.origin[2];
  const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
  const float f = r > rays.tail_m ? static_cast<float>(1.0 - rays.tail_m / r) : 0.0f;
  const float from[3] = {r > rays.tail_m ? rays.origin[0] + dx * f : rays.origin[0],
                         r > rays.tail_m ? rays.origin[1] + dy * f : rays.origin[1],
                         r > rays.tail_m ? rays.origin[2] + dz * f : rays.origin[2]};
  int ka[3] = {0, 0, 0}, kb[3] = {0, 0, 0};  // the ray was inside the tree (WalkTails)
  double a[3], b[3];
  for (int i = 0; i < 3; ++i) {
    voxel::KeyOf(rays.inv_res, from[i], &ka[i]);
    voxel::KeyOf(rays.inv_res, p[i], &kb[i]);
    a[i] = from[i];
    b[i] = p[i];
  }
  marks->MarkSegmentFree(a, b, ka, kb, rays.res);
}

// Rays per block of the parallel tail walk: fixed, so the blocks (and the merge) do not depend on
// the number of threads.
constexpr size_t kTailBlock = 2048;

}  // namespace

struct OccupancyMap::Scratch {
  FilteredScan filtered;
  octomap::KeyRay ray;
  ScanMarks marks;
  std::vector<uint64_t> codes;
  std::vector<uint32_t> outside;  // rays whose tail leaves the dense grid
  // The parallel tail walk: per block, the dense cells it newly marks (in first-visit order) and
  // its rays that leave the grid; per thread, a grid of the cells its current block has visited.
  std::vector<std::vector<int32_t>> block_cells;
  std::vector<std::vector<uint32_t>> block_outside;
  tbb::enumerable_thread_specific<std::vector<uint8_t>> visited;
  std::unique_ptr<tbb::task_arena> arena;  // threads > 1: at most that many workers
};

OccupancyMap::OccupancyMap(const MapOptions& options) : options_(options) {
  options_.Validate();
  tree_ = std::make_unique<Tree>(options_.resolution_m);
  tree_->setProbHit(options_.prob_hit);
  tree_->setProbMiss(options_.prob_miss);
  tree_->setClampingThresMin(options_.clamp_min);
  tree_->setClampingThresMax(options_.clamp_max);
  tree_->setOccupancyThres(options_.occupancy_threshold);
  scratch_ = std::make_unique<Scratch>();
  if (options_.threads > 1) scratch_->arena = std::make_unique<tbb::task_arena>(options_.threads);
  tracked_bounds_ = Aabb{Vec3::Constant(-std::numeric_limits<double>::infinity()),
                         Vec3::Constant(std::numeric_limits<double>::infinity())};
}

OccupancyMap::~OccupancyMap() = default;

const octomap::OcTree& OccupancyMap::tree() const { return *tree_; }

const ChangeSet& OccupancyMap::Integrate(const PointScan& scan) {
  changes_.Clear();
  ++num_scans_;
  Scratch& s = *scratch_;
  Tree& tree = *tree_;
  {
    const Stopwatch filter_watch;
    const bool parallel = options_.threads != 1;
    if (s.arena)
      s.arena->execute([&] { FilterScan(scan, options_, &s.filtered, parallel); });
    else
      FilterScan(scan, options_, &s.filtered, parallel);
    changes_.filter_s = filter_watch.ElapsedSeconds();
  }
  changes_.points_in = scan.size();
  changes_.points_cropped = s.filtered.cropped;
  changes_.endpoints = s.filtered.endpoints.size();
  changes_.clear_rays = s.filtered.clear_ends.size();

  // Key sets for the whole scan, each voxel once, as OctoMap's computeUpdate builds them:
  // occupied = the voxel of every return within the insertion range (of the raw returns, not of
  // the filter's centroids, which lie in the same leaves but may round across a leaf border);
  // free = every voxel a ray crosses before its end voxel, minus the occupied ones.
  const octomap::point3d origin(static_cast<float>(s.filtered.origin.x()), static_cast<float>(s.filtered.origin.y()),
                                static_cast<float>(s.filtered.origin.z()));
  OcTreeKey key;
  if (!tree.coordToKeyChecked(origin, key)) return changes_;  // outside the tree: nothing to cast
  const double res = options_.resolution_m;
  const double inv_res = 1.0 / res;  // octomap's resolution_factor
  s.marks.Reset(key, static_cast<int>(std::ceil(options_.insert_range_m / res)) + 2);
  {
    // coordToKeyChecked(point3d) of every return, inline (voxel::KeyOf; tests/mapping
    // VoxelWalk.KeyOfIsOctomapsCoordToKeyChecked). Neighbouring returns of a ring mostly share a
    // voxel: a repeat of the last key is already marked.
    int last[3] = {-1, -1, -1};
    uint8_t* grid = s.marks.has_dense() ? s.marks.dense_mutable() : nullptr;
    for (const Vec3f& p : s.filtered.raw_endpoints) {
      int k[3];
      if (!voxel::KeyOf(inv_res, p.x(), &k[0]) || !voxel::KeyOf(inv_res, p.y(), &k[1]) ||
          !voxel::KeyOf(inv_res, p.z(), &k[2]))
        continue;
      if (k[0] == last[0] && k[1] == last[1] && k[2] == last[2]) continue;
      last[0] = k[0], last[1] = k[1], last[2] = k[2];
      const OcTreeKey kk(static_cast<uint16_t>(k[0]), static_cast<uint16_t>(k[1]), static_cast<uint16_t>(k[2]));
      const ptrdiff_t index = grid ? s.marks.DenseIndex(k[0], k[1], k[2]) : -1;
      if (index < 0) {
        s.marks.Mark(kk, ScanMarks::kOccupied);
      } else if (grid[index] == 0) {
        s.marks.MarkUnmarkedDense(index, ScanMarks::kOccupied);
      } else {
        grid[index] |= ScanMarks::kOccupied;
      }
    }
  }
  auto cast = [&](const octomap::point3d& from, const octomap::point3d& to) {
    if (!tree.computeRayKeys(from, to, s.ray)) return;
    uint8_t* grid = s.marks.has_dense() ? s.marks.dense_mutable() : nullptr;
    for (const OcTreeKey& k : s.ray) {
      const ptrdiff_t index = grid ? s.marks.DenseIndex(k[0], k[1], k[2]) : -1;
      if (index < 0)
        s.marks.Mark(k, ScanMarks::kFree);
      else if (grid[index] == 0)
        s.marks.MarkUnmarkedDenseFree(index);
    }
  };
  // The filtered rays, whole: one per VoxelGrid leaf.
  for (const Vec3f& p : s.filtered.endpoints) cast(origin, octomap::point3d(p.x(), p.y(), p.z()));
  for (const Vec3f& p : s.filtered.clear_ends) cast(origin, octomap::point3d(p.x(), p.y(), p.z()));
  // The tails of every ray, where the rays into one leaf have fanned out.
  const double tail_m = options_.ray_tail_voxels * res;
  if (options_.voxel_filter && tail_m > 0.0) {
    static_assert(sizeof(Vec3f) == 3 * sizeof(float), "Vec3f must be three packed floats");
    TailRays rays;
    rays.points[0] = reinterpret_cast<const float*>(s.filtered.raw_endpoints.data());
    rays.points[1] = reinterpret_cast<const float*>(s.filtered.raw_clear_ends.data());
    rays.count[0] = s.filtered.raw_endpoints.size();
    rays.count[1] = s.filtered.raw_clear_ends.size();
    for (int i = 0; i < 3; ++i) rays.origin[i] = static_cast<float>(s.filtered.origin[i]);
    rays.tail_m = tail_m;
    rays.inv_res = inv_res;
    rays.res = res;
    s.outside.clear();
    const size_t blocks = (rays.size() + kTailBlock - 1) / kTailBlock;
    if (!s.marks.has_dense()) {
      // No dense grid (a very fine map for its insertion range): every ray through the hash map.
      for (size_t r = 0; r < rays.size(); ++r) s.outside.push_back(static_cast<uint32_t>(r));
    } else if (options_.threads == 1 || blocks < 2) {
      // The grid's address in a local: a byte store could alias the vector's own pointer, which
      // would otherwise be reloaded at every step.
      const uint8_t* grid = s.marks.dense_mutable();
      WalkTails(
          rays, s.marks, 0, rays.size(), &s.outside, [grid](ptrdiff_t index) { return grid[index] != 0; },
          [grid, &s](ptrdiff_t index) {
            if (grid[index] == 0) s.marks.MarkUnmarkedDenseFree(index);
          });
    } else {
      // In parallel, by fixed blocks of rays. A block reads the grid as it was before the tails
      // (written only by the merge below) and lists the cells it is first to visit, unmarked
      // there; the merge marks them block by block. A cell is thus marked at its first visit in
      // ray order, as the serial walk above marks it: the same touched() order, for any number
      // of threads and any schedule.
      s.block_cells.resize(std::max(s.block_cells.size(), blocks));
      s.block_outside.resize(std::max(s.block_outside.size(), blocks));
      const uint8_t* grid = s.marks.dense();
      const size_t grid_size = s.marks.dense_size();
      auto walk_blocks = [&] {
        tbb::parallel_for(
            tbb::blocked_range<size_t>(0, blocks, 1),
            [&](const tbb::blocked_range<size_t>& range) {
              std::vector<uint8_t>& visited = s.visited.local();
              if (visited.size() != grid_size) visited.assign(grid_size, 0);
              for (size_t blk = range.begin(); blk != range.end(); ++blk) {
                std::vector<int32_t>& cells = s.block_cells[blk];
                cells.clear();
                s.block_outside[blk].clear();
                WalkTails(
                    rays, s.marks, blk * kTailBlock, std::min(rays.size(), (blk + 1) * kTailBlock),
                    &s.block_outside[blk], [&](ptrdiff_t index) { return grid[index] != 0 || visited[index] != 0; },
                    [&](ptrdiff_t index) {
                      if (grid[index] != 0 || visited[index] != 0) return;
                      visited[index] = 1;
                      cells.push_back(static_cast<int32_t>(index));
                    });
                for (const int32_t c : cells) visited[c] = 0;
              }
            },
            tbb::simple_partitioner());
      };
      if (s.arena)
        s.arena->execute(walk_blocks);
      else
        walk_blocks();
      for (size_t blk = 0; blk < blocks; ++blk) {
        for (const int32_t c : s.block_cells[blk]) s.marks.MarkDenseFree(c);
        s.outside.insert(s.outside.end(), s.block_outside[blk].begin(), s.block_outside[blk].end());
      }
    }
    // Rays that leave the dense grid (none when the grid covers the insertion range, as it is
    // sized to), in ray order after all others.
    for (const uint32_t r : s.outside) MarkTailOutside(rays, r, &s.marks);
  }

  // Lazy leaf updates (free first, then occupied, as insertPointCloud), recording the state
  // before and after.
  s.codes.clear();
  s.codes.reserve(s.marks.touched().size());
  const float hit = tree.getProbHitLog(), miss = tree.getProbMissLog();
  const float clamp_lo = tree.getClampingThresMinLog(), clamp_hi = tree.getClampingThresMaxLog();
  auto state_of = [&](const OcTreeNode* n) {
    return n == nullptr ? VoxelState::kUnknown : (tree.isNodeOccupied(n) ? VoxelState::kOccupied : VoxelState::kFree);
  };
  auto update = [&](const OcTreeKey& k, float log_odds) {
    // OctoMap's early abort: a voxel already clamped in the direction of the update is left
    // alone (and a pruned node is not expanded for it).
    VoxelState before = VoxelState::kUnknown;
    const OcTreeNode* leaf = tree.UpdateLeafLazyChecked(k, log_odds, clamp_lo, clamp_hi, &before);
    if (leaf == nullptr) return;
    s.codes.push_back(Tree::MortonCode(k));
    const VoxelState after = state_of(leaf);
    if (before != after) ApplyChange(k, before, after);
  };
  for (const OcTreeKey& k : s.marks.touched()) {
    if (s.marks.Get(k) & ScanMarks::kOccupied) continue;
    ++changes_.free_updates;
    update(k, miss);
  }
  for (const OcTreeKey& k : s.marks.touched()) {
    if (!(s.marks.Get(k) & ScanMarks::kOccupied)) continue;
    ++changes_.occupied_updates;
    update(k, hit);
  }
  std::sort(s.codes.begin(), s.codes.end());
  tree.UpdateInnerAlong(s.codes);
  return changes_;
}

void OccupancyMap::ApplyChange(const OcTreeKey& key, VoxelState before, VoxelState after) {
  if (before == VoxelState::kUnknown)
    changes_.newly_known.push_back(key);
  else
    changes_.state_changed.push_back(key);
  // Incremental volumes, in the tracked bounds.
  const double res = options_.resolution_m;
  const Vec3 c = Center(key);
  const bool full = tracked_everything_ || ((c.array() - 0.5 * res >= tracked_bounds_.min.array()).all() &&
                                            (c.array() + 0.5 * res <= tracked_bounds_.max.array()).all());
  auto add = [&](VoxelState st, int sign) {
    if (st == VoxelState::kUnknown) return;
    if (full) {
      (st == VoxelState::kFree ? full_free_ : full_occupied_) += sign;
    } else {
      (st == VoxelState::kFree ? partial_free_m3_ : partial_occupied_m3_) += sign * ClippedLeafVolume(key);
    }
  };
  add(before, -1);
  add(after, +1);
}

namespace {
// Volume of the box [c - h, c + h] inside `b`.
double ClippedBoxVolume(const Vec3& c, double h, const Aabb& b) {
  double v = 1.0;
  for (int i = 0; i < 3; ++i) {
    const double lo = std::max(c[i] - h, b.min[i]);
    const double hi = std::min(c[i] + h, b.max[i]);
    if (hi <= lo) return 0.0;
    v *= hi - lo;
  }
  return v;
}

// Centre of a leaf at any depth, in double precision (the iterators' getCoordinate() is float).
Vec3 LeafCenter(const octomap::OcTree& tree, const OcTreeKey& key, unsigned depth) {
  return {tree.keyToCoord(key[0], depth), tree.keyToCoord(key[1], depth), tree.keyToCoord(key[2], depth)};
}
}  // namespace

double OccupancyMap::ClippedLeafVolume(const OcTreeKey& key) const {
  return ClippedBoxVolume(Center(key), 0.5 * options_.resolution_m, tracked_bounds_);
}

VoxelState OccupancyMap::State(const OcTreeKey& key) const {
  const OcTreeNode* n = tree_->search(key);
  if (n == nullptr) return VoxelState::kUnknown;
  return tree_->isNodeOccupied(n) ? VoxelState::kOccupied : VoxelState::kFree;
}

VoxelState OccupancyMap::State(const Vec3& p) const {
  OcTreeKey key;
  if (!Key(p, &key)) return VoxelState::kUnknown;
  return State(key);
}

bool OccupancyMap::Key(const Vec3& p, OcTreeKey* key) const {
  return tree_->coordToKeyChecked(p.x(), p.y(), p.z(), *key);
}

Vec3 OccupancyMap::Center(const OcTreeKey& key) const {
  return {tree_->keyToCoord(key[0]), tree_->keyToCoord(key[1]), tree_->keyToCoord(key[2])};
}

void OccupancyMap::SetTrackedBounds(const Aabb& bounds) {
  tracked_bounds_ = bounds;
  tracked_everything_ = false;
  // Recount by one walk over the leaves, in fine-voxel units.
  full_free_ = full_occupied_ = 0;
  partial_free_m3_ = partial_occupied_m3_ = 0.0;
  const double res = options_.resolution_m;
  for (auto it = tree_->begin_leafs(), end = tree_->end_leafs(); it != end; ++it) {
    const Vec3 c = LeafCenter(*tree_, it.getKey(), it.getDepth());
    const double h = 0.5 * it.getSize();
    const bool occ = tree_->isNodeOccupied(*it);
    if ((c.array() - h >= bounds.min.array()).all() && (c.array() + h <= bounds.max.array()).all()) {
      const long long n = std::llround(std::pow(it.getSize() / res, 3));
      (occ ? full_occupied_ : full_free_) += n;
    } else {
      (occ ? partial_occupied_m3_ : partial_free_m3_) += ClippedBoxVolume(c, h, bounds);
    }
  }
}

VolumeStats OccupancyMap::TrackedVolumes() const {
  const double res = options_.resolution_m;
  const double fine = res * res * res;
  VolumeStats v;
  v.free_volume_m3 = static_cast<double>(full_free_) * fine + partial_free_m3_;
  v.occupied_volume_m3 = static_cast<double>(full_occupied_) * fine + partial_occupied_m3_;
  v.explored_volume_m3 = v.free_volume_m3 + v.occupied_volume_m3;
  return v;
}

VolumeStats OccupancyMap::Volumes(const Aabb& bounds) const {
  const bool same = tracked_everything_ ? (bounds.min.array() == -std::numeric_limits<double>::infinity()).all() &&
                                              (bounds.max.array() == std::numeric_limits<double>::infinity()).all()
                                        : bounds.min == tracked_bounds_.min && bounds.max == tracked_bounds_.max;
  return same ? TrackedVolumes() : VolumesByTreeWalk(bounds);
}

VolumeStats OccupancyMap::VolumesByTreeWalk(const Aabb& bounds) const {
  VolumeStats v;
  for (auto it = tree_->begin_leafs(), end = tree_->end_leafs(); it != end; ++it) {
    const double vol = ClippedBoxVolume(LeafCenter(*tree_, it.getKey(), it.getDepth()), 0.5 * it.getSize(), bounds);
    (tree_->isNodeOccupied(*it) ? v.occupied_volume_m3 : v.free_volume_m3) += vol;
  }
  v.explored_volume_m3 = v.free_volume_m3 + v.occupied_volume_m3;
  return v;
}

double OccupancyMap::DistanceToObstacle(const Vec3& p, double radius_m) const {
  if (!(radius_m > 0.0) || tree_->getRoot() == nullptr) return std::max(radius_m, 0.0);
  const double res = options_.resolution_m;
  const octomap::point3d lo(static_cast<float>(p.x() - radius_m), static_cast<float>(p.y() - radius_m),
                            static_cast<float>(p.z() - radius_m));
  const octomap::point3d hi(static_cast<float>(p.x() + radius_m), static_cast<float>(p.y() + radius_m),
                            static_cast<float>(p.z() + radius_m));
  OcTreeKey klo, khi;
  if (!tree_->coordToKeyChecked(lo, klo) || !tree_->coordToKeyChecked(hi, khi)) return radius_m;
  double best_sq = radius_m * radius_m;
  for (auto it = tree_->begin_leafs_bbx(klo, khi), end = tree_->end_leafs_bbx(); it != end; ++it) {
    if (!tree_->isNodeOccupied(*it)) continue;
    const Vec3 c = LeafCenter(*tree_, it.getKey(), it.getDepth());
    Vec3 q = c;
    const double size = it.getSize();
    if (size > 1.5 * res) {
      // A pruned leaf: its nearest fine-voxel centre to p.
      const double half = 0.5 * (size - res);
      for (int i = 0; i < 3; ++i) {
        const double first = c[i] - half;
        const double steps = std::clamp(std::round((p[i] - first) / res), 0.0, std::round(2 * half / res));
        q[i] = first + steps * res;
      }
    }
    best_sq = std::min(best_sq, (q - p).squaredNorm());
  }
  return std::sqrt(best_sq);
}

void OccupancyMap::Save(const std::string& path) const {
  const std::string ext = std::filesystem::path(path).extension().string();
  std::ostringstream os(std::ios::out | std::ios::binary);
  bool ok = false;
  if (ext == ".bt") {
    ok = tree_->writeBinaryConst(os);
  } else if (ext == ".ot") {
    ok = tree_->write(os);
  } else {
    throw InputError("", path, "map file must end in .bt (binary) or .ot (full probabilities)");
  }
  if (!ok) throw InputError("", path, "OctoMap failed to serialise the map");
  WriteFileAtomic(path, os.str());
}

size_t OccupancyMap::MemoryBytes() const { return tree_->MemoryUsageCounted(); }

// ------------------------------------------------------------------------------------------------

struct SurfaceVolume::Set {
  // Default: the voxels in blocks of 8 x 8 x 8 (512 bits), keyed by the block's code; consecutive
  // returns (neighbouring channels of one azimuth) mostly fall into the same 4 m block, whose
  // entry is then found once. std::unordered_map keeps references to its values valid across
  // rehashing, so the last block found is kept as a pointer. Most of Add's time is the per-return
  // arithmetic, not the set: BM_CaveSurfaceVolume gave 301 us per scan against the plain set's 335.
  struct Block {
    uint64_t bits[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  };
  std::unordered_map<uint64_t, Block> blocks;
  size_t count = 0;
  // The plain alternative: every voxel's code in a hash set.
  std::unordered_set<uint64_t> keys;
};

SurfaceVolume::SurfaceVolume(double voxel_m) : voxel_m_(voxel_m), set_(std::make_unique<Set>()) {
  if (!(voxel_m > 0.0)) throw InputError("", "surface_voxel_m", "expected a number > 0");
}

SurfaceVolume::~SurfaceVolume() = default;

void SurfaceVolume::Add(const PointScan& scan, double max_range_m) {
  const Vec3 o = scan.origin_world();
  const size_t n = std::min(scan.points_world.size(), scan.hit.size());
  const double max_range2 = max_range_m * max_range_m;
  // For an edge that is a power of two (0.5 m, the default) multiplying by its inverse is exact
  // and gives the quotient bit for bit; otherwise divide.
  int exponent = 0;
  const bool power_of_two = std::frexp(voxel_m_, &exponent) == 0.5;
  const double inv_voxel = 1.0 / voxel_m_;
  Set& set = *set_;
  uint64_t last_block = ~uint64_t{0};  // no block code has all 54 bits of its axes set
  Set::Block* block = nullptr;
  // Voxel (x, y, z), each a 21-bit index around an offset of 2^20: +-2^20 voxels (+-524 km at 0.5 m).
  auto insert = [&](uint64_t x, uint64_t y, uint64_t z) {
    if (plain_) {
      set.keys.insert(x | (y << 21) | (z << 42));
      return;
    }
    const uint64_t code = (x >> 3) | ((y >> 3) << 18) | ((z >> 3) << 36);
    if (code != last_block) {
      block = &set.blocks[code];
      last_block = code;
    }
    const unsigned bit = static_cast<unsigned>((x & 7) | ((y & 7) << 3) | ((z & 7) << 6));
    uint64_t& word = block->bits[bit >> 6];
    const uint64_t mask = uint64_t{1} << (bit & 63);
    set.count += (word & mask) == 0;
    word |= mask;
  };
  // One return the general way, in double precision.
  auto add_one = [&](size_t i) {
    const Vec3 p = scan.points_world[i].cast<double>();
    if (!p.allFinite()) return;
    if (max_range_m > 0.0 && (p - o).squaredNorm() > max_range2) return;
    uint64_t idx[3];
    for (int a = 0; a < 3; ++a) {
      const double q = power_of_two ? p[a] * inv_voxel : p[a] / voxel_m_;
      // floor(q) without the libm call (no SSE4.1 round in a portable build), for q well inside
      // int64's range (a return farther than 1e15 voxels is not a surface anyone maps).
      if (!(std::abs(q) < 1e15)) return;
      int64_t f = static_cast<int64_t>(q);
      f -= static_cast<double>(f) > q;
      idx[a] = static_cast<uint64_t>(f + (int64_t{1} << 20)) & ((uint64_t{1} << 21) - 1);
    }
    insert(idx[0], idx[1], idx[2]);
  };
  if (!power_of_two) {
    for (size_t i = 0; i < n; ++i)
      if (scan.hit[i] == PointScan::kReturn) add_one(i);
    return;
  }
  // A power-of-two edge: p * inv is exact in float as in double, so is its floor. The voxel
  // indices of a chunk of returns are computed first, in float and in a loop without calls or
  // branches (GCC at -O3 keeps it scalar, but it does not stall on a mispredicted branch per
  // return), then inserted in order; a return outside +-2^20 voxels (or not finite) is left to
  // add_one. The voxels are the same as add_one's (tests/mapping SurfaceVolume).
  static_assert(sizeof(Vec3f) == 3 * sizeof(float), "Vec3f must be three packed floats");
  const float* xyz = scan.points_world.data()->data();
  const uint8_t* hit = scan.hit.data();
  const float inv_f = static_cast<float>(inv_voxel);
  constexpr float kLimit = 1048576.0f;  // 2^20
  constexpr size_t kChunk = 256;
  alignas(64) uint32_t vx[kChunk], vy[kChunk], vz[kChunk];
  alignas(64) uint8_t kind[kChunk];  // 0 skip, 1 insert (vx, vy, vz), 2 add_one
  auto chunks = [&](auto ranged) {
    for (size_t base = 0; base < n; base += kChunk) {
      const size_t m = std::min(kChunk, n - base);
      for (size_t j = 0; j < m; ++j) {
        const float* w = xyz + 3 * (base + j);
        const float qx = w[0] * inv_f, qy = w[1] * inv_f, qz = w[2] * inv_f;
        // & rather than &&: no branches. NaN fails the comparisons.
        const bool in = (std::abs(qx) < kLimit) & (std::abs(qy) < kLimit) & (std::abs(qz) < kLimit);
        bool near = true;
        if constexpr (decltype(ranged)::value) {
          const double dx = static_cast<double>(w[0]) - o.x(), dy = static_cast<double>(w[1]) - o.y(),
                       dz = static_cast<double>(w[2]) - o.z();
          near = !(dx * dx + dy * dy + dz * dz > max_range2);
        }
        const bool ret = hit[base + j] == PointScan::kReturn;
        // Converted only when in range (no undefined float-to-int conversion).
        const float cx = in ? qx : 0.0f, cy = in ? qy : 0.0f, cz = in ? qz : 0.0f;
        const int tx = static_cast<int>(cx), ty = static_cast<int>(cy), tz = static_cast<int>(cz);
        vx[j] = static_cast<uint32_t>(tx - (static_cast<float>(tx) > cx ? 1 : 0) + (1 << 20));
        vy[j] = static_cast<uint32_t>(ty - (static_cast<float>(ty) > cy ? 1 : 0) + (1 << 20));
        vz[j] = static_cast<uint32_t>(tz - (static_cast<float>(tz) > cz ? 1 : 0) + (1 << 20));
        kind[j] = static_cast<uint8_t>(ret & in & near) | static_cast<uint8_t>((ret & !in) << 1);
      }
      for (size_t j = 0; j < m; ++j) {
        if (kind[j] == 1)
          insert(vx[j], vy[j], vz[j]);
        else if (kind[j] == 2)
          add_one(base + j);
      }
    }
  };
  if (max_range_m > 0.0)
    chunks(std::true_type{});
  else
    chunks(std::false_type{});
}

size_t SurfaceVolume::num_voxels() const { return plain_ ? set_->keys.size() : set_->count; }

}  // namespace cb::mapping
