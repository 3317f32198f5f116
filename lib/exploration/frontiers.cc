#include "exploration/frontiers.h"

#include <algorithm>
#include <array>
#include <bit>
#include <unordered_map>

#include "mapping/occupancy_map.h"

namespace cb::exploration {

using mapping::VoxelState;
using octomap::OcTreeKey;

namespace {

constexpr int kBlockBits = 3;  // 8^3 voxels per block
constexpr int kBlockEdge = 1 << kBlockBits;
constexpr int kBlockVoxels = kBlockEdge * kBlockEdge * kBlockEdge;  // 512
constexpr int kWords = kBlockVoxels / 64;

struct SplitMix {
  size_t operator()(uint64_t x) const {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return static_cast<size_t>(x ^ (x >> 31));
  }
};

inline uint64_t BlockId(int x, int y, int z) {
  return uint64_t(unsigned(x) >> kBlockBits) | (uint64_t(unsigned(y) >> kBlockBits) << 13) |
         (uint64_t(unsigned(z) >> kBlockBits) << 26);
}
inline int VoxelIndex(int x, int y, int z) {
  return (x & (kBlockEdge - 1)) | ((y & (kBlockEdge - 1)) << kBlockBits) | ((z & (kBlockEdge - 1)) << (2 * kBlockBits));
}
inline bool InRange(int x, int y, int z) {
  return x >= 0 && y >= 0 && z >= 0 && x <= 0xFFFF && y <= 0xFFFF && z <= 0xFFFF;
}

}  // namespace

struct FrontierSet::Cache {
  struct Block {
    int x0 = 0, y0 = 0, z0 = 0;                 // key of voxel index 0
    std::array<uint8_t, kBlockVoxels> state{};  // VoxelState
    std::array<uint64_t, kWords> frontier{}, safe{}, dirty_frontier{}, dirty_safety{};
    bool touched = false;
  };
  std::unordered_map<uint64_t, std::unique_ptr<Block>, SplitMix> blocks;
  std::vector<Block*> touched;
  mutable uint64_t last_id = ~0ull;
  mutable Block* last_block = nullptr;

  Block* Find(int x, int y, int z) const {
    const uint64_t id = BlockId(x, y, z);
    if (id == last_id) return last_block;
    auto it = blocks.find(id);
    Block* b = it == blocks.end() ? nullptr : it->second.get();
    if (b != nullptr) {
      last_id = id;
      last_block = b;
    }
    return b;
  }
  Block* Get(int x, int y, int z) {
    if (Block* b = Find(x, y, z)) return b;
    auto blk = std::make_unique<Block>();
    blk->x0 = x & ~(kBlockEdge - 1);
    blk->y0 = y & ~(kBlockEdge - 1);
    blk->z0 = z & ~(kBlockEdge - 1);
    Block* b = blk.get();
    blocks.emplace(BlockId(x, y, z), std::move(blk));
    last_id = BlockId(x, y, z);
    last_block = b;
    return b;
  }
  VoxelState State(int x, int y, int z) const {
    if (!InRange(x, y, z)) return VoxelState::kUnknown;
    const Block* b = Find(x, y, z);
    return b == nullptr ? VoxelState::kUnknown : static_cast<VoxelState>(b->state[VoxelIndex(x, y, z)]);
  }
  void MarkDirty(int x, int y, int z, bool frontier_test) {
    if (!InRange(x, y, z)) return;
    Block* b = Get(x, y, z);
    const int i = VoxelIndex(x, y, z);
    (frontier_test ? b->dirty_frontier : b->dirty_safety)[i >> 6] |= uint64_t{1} << (i & 63);
    if (!b->touched) {
      b->touched = true;
      touched.push_back(b);
    }
  }
  void Clear() {
    blocks.clear();
    touched.clear();
    last_id = ~0ull;
    last_block = nullptr;
  }
};

namespace {

// The two tests, written once over any state lookup (the cache, or the map in the oracle).
template <class StateFn>
bool IsFrontierAt(const StateFn& state, int x, int y, int z, int k) {
  if (state(x, y, z) != VoxelState::kFree) return false;
  int unknown = 0, known = 0;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if ((dx | dy | dz) == 0) continue;
        if (state(x + dx, y + dy, z + dz) == VoxelState::kUnknown) {
          if (++unknown >= k) return true;
        } else if (26 - ++known < k) {
          return false;
        }
      }
  return unknown >= k;
}

template <class StateFn>
bool IsSafeAt(const StateFn& state, int x, int y, int z, int m) {
  for (int dz = -m; dz <= m; ++dz)
    for (int dy = -m; dy <= m; ++dy)
      for (int dx = -m; dx <= m; ++dx)
        if (state(x + dx, y + dy, z + dz) == VoxelState::kOccupied) return false;
  return true;
}

}  // namespace

FrontierSet::FrontierSet(const FrontierOptions& options) : options_(options), cache_(std::make_unique<Cache>()) {}
FrontierSet::~FrontierSet() = default;
FrontierSet::FrontierSet(FrontierSet&&) noexcept = default;
FrontierSet& FrontierSet::operator=(FrontierSet&&) noexcept = default;

void FrontierSet::Update(const mapping::OccupancyMap& map, const mapping::ChangeSet& changes) {
  Cache& c = *cache_;
  const int m = options_.risk_margin_voxels;
  // 1. Mirror the new states; mark what must be re-tested.
  auto apply = [&](const OcTreeKey& key, bool was_unknown) {
    const VoxelState st = map.State(key);
    const int x = key[0], y = key[1], z = key[2];
    Cache::Block* b = c.Get(x, y, z);
    b->state[VoxelIndex(x, y, z)] = static_cast<uint8_t>(st);
    if (was_unknown) {
      // Unknown -> known: the unknown counts of all 26 neighbours change, and its own status.
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) c.MarkDirty(x + dx, y + dy, z + dz, true);
    } else {
      c.MarkDirty(x, y, z, true);  // free <-> occupied: only its own freeness changed
    }
    // Occupancy changed (a new occupied voxel, or free <-> occupied): safety around it.
    if (m > 0 && (!was_unknown || st == VoxelState::kOccupied))
      for (int dz = -m; dz <= m; ++dz)
        for (int dy = -m; dy <= m; ++dy)
          for (int dx = -m; dx <= m; ++dx) c.MarkDirty(x + dx, y + dy, z + dz, false);
  };
  for (const OcTreeKey& k : changes.newly_known) apply(k, true);
  for (const OcTreeKey& k : changes.state_changed) apply(k, false);

  // 2. Re-evaluate the marked voxels, block by block.
  const auto state = [&c](int x, int y, int z) { return c.State(x, y, z); };
  const int kk = options_.min_unknown_neighbors;
  for (Cache::Block* b : c.touched) {
    b->touched = false;
    for (int w = 0; w < kWords; ++w) {
      uint64_t bits = b->dirty_frontier[w] | b->dirty_safety[w];
      const uint64_t full = b->dirty_frontier[w];
      b->dirty_frontier[w] = b->dirty_safety[w] = 0;
      while (bits != 0) {
        const int bit = std::countr_zero(bits);
        bits &= bits - 1;
        const uint64_t mask = uint64_t{1} << bit;
        const int i = w * 64 + bit;
        const int x = b->x0 + (i & (kBlockEdge - 1));
        const int y = b->y0 + ((i >> kBlockBits) & (kBlockEdge - 1));
        const int z = b->z0 + (i >> (2 * kBlockBits));
        const bool was_f = (b->frontier[w] & mask) != 0;
        const bool was_s = (b->safe[w] & mask) != 0;
        bool is_f = was_f;
        if (full & mask) is_f = IsFrontierAt(state, x, y, z, kk);
        const bool is_s = is_f && (m == 0 || IsSafeAt(state, x, y, z, m));
        if (is_f != was_f) {
          b->frontier[w] ^= mask;
          is_f ? ++num_frontiers_ : --num_frontiers_;
        }
        if (is_s != was_s) {
          b->safe[w] ^= mask;
          is_s ? ++num_safe_ : --num_safe_;
        }
      }
    }
  }
  c.touched.clear();
}

void FrontierSet::Rebuild(const mapping::OccupancyMap& map) {
  cache_->Clear();
  num_frontiers_ = num_safe_ = 0;
  // Feed every known fine voxel through the incremental path as if it had just become known.
  mapping::ChangeSet all;
  const auto& tree = map.tree();
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    const int diff = 16 - static_cast<int>(it.getDepth());
    const OcTreeKey k = it.getKey();
    const int mask = ~((1 << diff) - 1);
    const int x0 = k[0] & mask, y0 = k[1] & mask, z0 = k[2] & mask, n = 1 << diff;
    for (int z = z0; z < z0 + n; ++z)
      for (int y = y0; y < y0 + n; ++y)
        for (int x = x0; x < x0 + n; ++x)
          all.newly_known.emplace_back(static_cast<uint16_t>(x), static_cast<uint16_t>(y), static_cast<uint16_t>(z));
  }
  Update(map, all);
}

bool FrontierSet::IsFrontier(const OcTreeKey& key) const {
  const Cache::Block* b = cache_->Find(key[0], key[1], key[2]);
  if (b == nullptr) return false;
  const int i = VoxelIndex(key[0], key[1], key[2]);
  return (b->frontier[i >> 6] >> (i & 63)) & 1u;
}

bool FrontierSet::IsSafe(const OcTreeKey& key) const {
  const Cache::Block* b = cache_->Find(key[0], key[1], key[2]);
  if (b == nullptr) return false;
  const int i = VoxelIndex(key[0], key[1], key[2]);
  return (b->safe[i >> 6] >> (i & 63)) & 1u;
}

namespace {
template <class Fn>
void ForEachBit(const std::array<uint64_t, kWords>& words, int x0, int y0, int z0, Fn&& fn) {
  for (int w = 0; w < kWords; ++w) {
    uint64_t bits = words[w];
    while (bits != 0) {
      const int i = w * 64 + std::countr_zero(bits);
      bits &= bits - 1;
      fn(OcTreeKey(static_cast<uint16_t>(x0 + (i & (kBlockEdge - 1))),
                   static_cast<uint16_t>(y0 + ((i >> kBlockBits) & (kBlockEdge - 1))),
                   static_cast<uint16_t>(z0 + (i >> (2 * kBlockBits)))));
    }
  }
}
}  // namespace

void FrontierSet::ForEachSafeImpl(void (*fn)(void*, const OcTreeKey&), void* ctx) const {
  for (const auto& [id, b] : cache_->blocks)
    ForEachBit(b->safe, b->x0, b->y0, b->z0, [&](const OcTreeKey& k) { fn(ctx, k); });
}

void FrontierSet::ForEachSafeInBoxImpl(const OcTreeKey& lo, const OcTreeKey& hi, void (*fn)(void*, const OcTreeKey&),
                                       void* ctx) const {
  for (int bz = lo[2] >> kBlockBits; bz <= hi[2] >> kBlockBits; ++bz)
    for (int by = lo[1] >> kBlockBits; by <= hi[1] >> kBlockBits; ++by)
      for (int bx = lo[0] >> kBlockBits; bx <= hi[0] >> kBlockBits; ++bx) {
        const Cache::Block* b = cache_->Find(bx << kBlockBits, by << kBlockBits, bz << kBlockBits);
        if (b == nullptr) continue;
        ForEachBit(b->safe, b->x0, b->y0, b->z0, [&](const OcTreeKey& k) {
          if (k[0] >= lo[0] && k[0] <= hi[0] && k[1] >= lo[1] && k[1] <= hi[1] && k[2] >= lo[2] && k[2] <= hi[2])
            fn(ctx, k);
        });
      }
}

std::vector<uint64_t> FrontierSet::SafeFrontiers() const {
  std::vector<uint64_t> out;
  out.reserve(num_safe_);
  for (const auto& [id, b] : cache_->blocks)
    ForEachBit(b->safe, b->x0, b->y0, b->z0, [&](const OcTreeKey& k) { out.push_back(PackKey(k)); });
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<uint64_t> FrontierSet::AllFrontiers() const {
  std::vector<uint64_t> out;
  out.reserve(num_frontiers_);
  for (const auto& [id, b] : cache_->blocks)
    ForEachBit(b->frontier, b->x0, b->y0, b->z0, [&](const OcTreeKey& k) { out.push_back(PackKey(k)); });
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<uint64_t> FrontierSet::WholeMap(const mapping::OccupancyMap& map, const FrontierOptions& options,
                                            bool safe_only) {
  const auto state = [&map](int x, int y, int z) {
    if (!InRange(x, y, z)) return VoxelState::kUnknown;
    return map.State(OcTreeKey(static_cast<uint16_t>(x), static_cast<uint16_t>(y), static_cast<uint16_t>(z)));
  };
  const int k = options.min_unknown_neighbors, m = options.risk_margin_voxels;
  std::vector<uint64_t> out;
  const auto& tree = map.tree();
  auto test = [&](int x, int y, int z) {
    if (!IsFrontierAt(state, x, y, z, k)) return;
    if (safe_only && m > 0 && !IsSafeAt(state, x, y, z, m)) return;
    out.push_back(PackKey(OcTreeKey(static_cast<uint16_t>(x), static_cast<uint16_t>(y), static_cast<uint16_t>(z))));
  };
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    if (tree.isNodeOccupied(*it)) continue;
    const int diff = 16 - static_cast<int>(it.getDepth());
    const OcTreeKey key = it.getKey();
    if (diff == 0) {
      test(key[0], key[1], key[2]);
      continue;
    }
    // A pruned free leaf: only its boundary voxels can have an unknown neighbour (k >= 1).
    const int mask = ~((1 << diff) - 1);
    const int x0 = key[0] & mask, y0 = key[1] & mask, z0 = key[2] & mask, n = 1 << diff;
    for (int z = z0; z < z0 + n; ++z)
      for (int y = y0; y < y0 + n; ++y) {
        const bool face = z == z0 || z == z0 + n - 1 || y == y0 || y == y0 + n - 1;
        for (int x = x0; x < x0 + n; x += (face || x == x0 + n - 1) ? 1 : n - 1) test(x, y, z);
      }
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace cb::exploration
