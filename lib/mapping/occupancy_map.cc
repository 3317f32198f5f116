#include "mapping/occupancy_map.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <unordered_map>
#include <unordered_set>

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
    case VoxelState::kUnknown: return "unknown";
    case VoxelState::kFree: return "free";
    case VoxelState::kOccupied: return "occupied";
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
        if (!nodeHasChildren(node) && !just_created) {  // a pruned leaf covering the voxel
          if (aborted(node)) return nullptr;
          expandNode(node);
        } else {
          createNodeChild(node, pos);
          created = true;
        }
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
      const uint64_t idx = ((key.k[0] >> level) & 1u) | (((key.k[1] >> level) & 1u) << 1) |
                           (((key.k[2] >> level) & 1u) << 2);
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
    if (nodeHasChildren(node) && !pruneNode(node)) node->updateOccupancyChildren();
  }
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
  /// excepted (voxel::WalkSegment). Inside the dense grid the walk moves the grid index by a
  /// stride per step; elsewhere every key goes through Mark.
  void MarkSegmentFree(const double a[3], const double b[3], const int ka[3], const int kb[3], double res) {
    OcTreeKey key(static_cast<uint16_t>(ka[0]), static_cast<uint16_t>(ka[1]), static_cast<uint16_t>(ka[2]));
    const OcTreeKey end(static_cast<uint16_t>(kb[0]), static_cast<uint16_t>(kb[1]), static_cast<uint16_t>(kb[2]));
    if (key == end) return;
    ptrdiff_t index = DenseIndex(key);
    if (index < 0 || DenseIndex(end) < 0) {  // the walk stays in the box of its end keys
      Mark(key, kFree);
      voxel::WalkSegment(a, b, ka, kb, res, [&](int axis, int sign) {
        key[axis] = static_cast<uint16_t>(key[axis] + sign);
        if (key != end) Mark(key, kFree);
      });
      return;
    }
    auto mark = [&] {
      uint8_t& m = dense_[index];
      if (m == 0) touched_.push_back(key);
      m |= kFree;
    };
    mark();
    int left = std::abs(kb[0] - ka[0]) + std::abs(kb[1] - ka[1]) + std::abs(kb[2] - ka[2]);
    voxel::WalkSegment(a, b, ka, kb, res, [&](int axis, int sign) {
      key[axis] = static_cast<uint16_t>(key[axis] + sign);
      index += sign * stride_[axis];
      if (--left > 0) mark();  // the last step enters b's voxel
    });
  }

 private:
  // Index of k in the dense grid, -1 outside it (or without one).
  ptrdiff_t DenseIndex(const OcTreeKey& k) const {
    if (side_ == 0) return -1;
    ptrdiff_t index = 0;
    for (int i = 2; i >= 0; --i) {
      const int d = static_cast<int>(k[i]) - lo_[i];
      if (d < 0 || d >= static_cast<int>(side_)) return -1;
      index = index * static_cast<ptrdiff_t>(side_) + d;
    }
    return index;
  }

  size_t side_ = 0;
  ptrdiff_t stride_[3] = {0, 0, 0};  // of each key axis in the dense index
  int lo_[3] = {0, 0, 0};
  std::vector<uint8_t> dense_;
  std::unordered_map<OcTreeKey, uint8_t, OcTreeKey::KeyHash> sparse_;
  std::vector<OcTreeKey> touched_;
};

struct OccupancyMap::Scratch {
  FilteredScan filtered;
  octomap::KeyRay ray;
  ScanMarks marks;
  std::vector<uint64_t> codes;
  std::vector<float> tail_from;  // x, y, z of each ray's tail start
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
    FilterScan(scan, options_, &s.filtered);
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
  const octomap::point3d origin(static_cast<float>(s.filtered.origin.x()),
                                static_cast<float>(s.filtered.origin.y()),
                                static_cast<float>(s.filtered.origin.z()));
  OcTreeKey key;
  if (!tree.coordToKeyChecked(origin, key)) return changes_;  // outside the tree: nothing to cast
  const double res = options_.resolution_m;
  s.marks.Reset(key, static_cast<int>(std::ceil(options_.insert_range_m / res)) + 2);
  for (const Vec3f& p : s.filtered.raw_endpoints) {
    if (tree.coordToKeyChecked(octomap::point3d(p.x(), p.y(), p.z()), key)) s.marks.Mark(key, ScanMarks::kOccupied);
  }
  auto cast = [&](const octomap::point3d& from, const octomap::point3d& to) {
    if (!tree.computeRayKeys(from, to, s.ray)) return;
    for (const OcTreeKey& k : s.ray) s.marks.Mark(k, ScanMarks::kFree);
  };
  // The filtered rays, whole: one per VoxelGrid leaf.
  for (const Vec3f& p : s.filtered.endpoints) cast(origin, octomap::point3d(p.x(), p.y(), p.z()));
  for (const Vec3f& p : s.filtered.clear_ends) cast(origin, octomap::point3d(p.x(), p.y(), p.z()));
  // The tails of every ray, where the rays into one leaf have fanned out.
  const double tail_m = options_.ray_tail_voxels * res;
  if (options_.voxel_filter && tail_m > 0.0) {
    // Two passes: the tails' start points for all rays first (a short loop whose square roots and
    // divisions overlap from one ray to the next instead of waiting behind each walk's branches),
    // then the walks. The arithmetic is the one-pass o + d (1 - tail / |d|), unchanged.
    const float ox = static_cast<float>(s.filtered.origin.x()), oy = static_cast<float>(s.filtered.origin.y()),
                oz = static_cast<float>(s.filtered.origin.z());
    const double inv = 1.0 / res;
    for (const std::vector<Vec3f>* list : {&s.filtered.raw_endpoints, &s.filtered.raw_clear_ends}) {
      const size_t n = list->size();
      const float* p = list->data()->data();
      s.tail_from.resize(3 * n);
      float* from = s.tail_from.data();
      for (size_t j = 0; j < n; ++j) {
        const float dx = p[3 * j] - ox, dy = p[3 * j + 1] - oy, dz = p[3 * j + 2] - oz;
        const double r = std::sqrt(dx * dx + dy * dy + dz * dz);  // Vec3f::norm(), in float
        // o + d (1 - tail / r) beyond the tail's length, the origin within it.
        const float f = r > tail_m ? static_cast<float>(1.0 - tail_m / r) : 0.0f;
        from[3 * j] = r > tail_m ? ox + dx * f : ox;
        from[3 * j + 1] = r > tail_m ? oy + dy * f : oy;
        from[3 * j + 2] = r > tail_m ? oz + dz * f : oz;
      }
      for (size_t j = 0; j < n; ++j) {
        int ka[3], kb[3];
        double a[3], b[3];
        bool inside = true;
        for (int i = 0; i < 3; ++i) {
          inside = inside && voxel::KeyOf(inv, from[3 * j + i], &ka[i]) && voxel::KeyOf(inv, p[3 * j + i], &kb[i]);
          a[i] = from[3 * j + i];
          b[i] = p[3 * j + i];
        }
        if (inside) s.marks.MarkSegmentFree(a, b, ka, kb, res);
      }
    }
  }

  // Lazy leaf updates (free first, then occupied, as insertPointCloud), recording the state
  // before and after.
  s.codes.clear();
  s.codes.reserve(s.marks.touched().size());
  const float hit = tree.getProbHitLog(), miss = tree.getProbMissLog();
  const float clamp_lo = tree.getClampingThresMinLog(), clamp_hi = tree.getClampingThresMaxLog();
  auto state_of = [&](const OcTreeNode* n) {
    return n == nullptr ? VoxelState::kUnknown
                        : (tree.isNodeOccupied(n) ? VoxelState::kOccupied : VoxelState::kFree);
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
  const bool full = tracked_everything_ ||
                    ((c.array() - 0.5 * res >= tracked_bounds_.min.array()).all() &&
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
  const bool same = tracked_everything_
                        ? (bounds.min.array() == -std::numeric_limits<double>::infinity()).all() &&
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

size_t OccupancyMap::MemoryBytes() const { return tree_->memoryUsage(); }

// ------------------------------------------------------------------------------------------------

struct SurfaceVolume::Set {
  std::unordered_set<uint64_t> keys;
};

SurfaceVolume::SurfaceVolume(double voxel_m) : voxel_m_(voxel_m), set_(std::make_unique<Set>()) {
  if (!(voxel_m > 0.0)) throw InputError("", "surface_voxel_m", "expected a number > 0");
}

SurfaceVolume::~SurfaceVolume() = default;

void SurfaceVolume::Add(const PointScan& scan, double max_range_m) {
  const Vec3 o = scan.origin_world();
  const size_t n = std::min(scan.points_world.size(), scan.hit.size());
  // Neighbouring returns of a ring mostly fall into the same 0.5 m voxel: skip the hash set for
  // a repeat of the last code (the set is the same either way).
  uint64_t last_code = ~uint64_t{0};
  for (size_t i = 0; i < n; ++i) {
    if (scan.hit[i] != PointScan::kReturn) continue;
    const Vec3 p = scan.points_world[i].cast<double>();
    if (!p.allFinite()) continue;
    if (max_range_m > 0.0 && (p - o).norm() > max_range_m) continue;
    // 21 bits per axis around an offset: +-2^20 voxels (+-524 km at 0.5 m).
    uint64_t code = 0;
    for (int a = 0; a < 3; ++a) {
      const int64_t idx = static_cast<int64_t>(std::floor(p[a] / voxel_m_)) + (int64_t{1} << 20);
      code |= (static_cast<uint64_t>(idx) & ((uint64_t{1} << 21) - 1)) << (21 * a);
    }
    if (code == last_code) continue;
    last_code = code;
    set_->keys.insert(code);
  }
}

size_t SurfaceVolume::num_voxels() const { return set_->keys.size(); }

}  // namespace cb::mapping
