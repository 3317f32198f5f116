// The frontier set: REF Algorithm 1, safe frontier generation, kept incrementally from the voxels
// each scan changed (mapping::ChangeSet), with a whole-map pass beside it as the oracle.
//
// Definitions (the paper's Algorithm 1 is garbled: it iterates nodes with P < Pn, i.e. free ones,
// and resets its neighbour count on an occupied neighbour; we implement the conventional reading,
// which is also the one of the authors' public code):
//   - a frontier is a known-free leaf voxel with at least k unknown voxels among its 26 neighbours
//     (k = min_unknown_neighbors). For reference: a free voxel on a flat known/unknown boundary has
//     exactly 9 unknown neighbours, on an edge 15, on a convex corner 19; so k = 10 (the authors'
//     launch file) keeps only rough or convex boundary voxels, k = 18 (their code default) only
//     edges and corners;
//   - a frontier is safe when no occupied voxel lies in the cube of half-edge m voxels around it
//     (m = risk_margin_voxels; "N_adj + m * v_res" of the paper; m = 1 is the authors' code, "no
//     occupied neighbour"; m = 0 makes every frontier safe). A cube rather than a ball, as a
//     voxel neighbourhood is normally iterated.
// The cleaning radius r (frontiers within r of the MAV are "seen") depends on the vehicle's path,
// not on the map alone, so it is not applied here but by the planner (ref_planner.h); this set is
// a pure function of the map, which is what lets the whole-map pass be its oracle.
//
// Incremental update: a voxel's frontier status depends on its own state and on its 26 neighbours
// (unknown count), its safety on the occupied voxels within m. So after a scan only the changed
// voxels and their 26-neighbourhoods (frontier test), and the m-cubes around voxels whose occupancy
// changed (safety test of the frontiers there), are re-evaluated; cost O(changed voxels), never a
// whole-map scan. Neighbour states come from a blocked voxel-state cache (8^3 voxels per block,
// hashed by block) that mirrors the map from the same change sets, so a lookup is an array access
// rather than an octree descent. It is not a map: it holds one byte of state per known voxel.
//
// This is not a planner: it does not know the vehicle, the cleaning radius or any cost. The
// baselines (nearest-frontier, rapid-frontier) reuse it; keep its API stable.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <type_traits>
#include <vector>
// After the standard headers: OcTreeKey.h uses uint16_t, size_t and std::vector without including them.
#include <octomap/OcTreeKey.h>

#include "core/options.h"
#include "mapping/voxel_key.h"

namespace cb::mapping {
class OccupancyMap;
struct ChangeSet;
}  // namespace cb::mapping

namespace cb::exploration {

/// How voxels qualify as (safe) frontiers. Both REF presets fill these from planner.ref.
struct FrontierOptions {
  /// k: minimum unknown voxels among the 26 neighbours of a free voxel for it to be a frontier;
  /// 10 by default (the authors' launch file; 9 would admit flat boundaries).
  int min_unknown_neighbors = 10;
  /// m: a frontier is safe when no occupied voxel lies within this many voxels (Chebyshev, cube of
  /// half-edge m); 2 by default (1 m at 0.5 m, above the 0.4 m vehicle radius). 0: no safety test.
  int risk_margin_voxels = 2;

  template <class V>
  void Visit(V& v) {
    v("min_unknown_neighbors", min_unknown_neighbors, "k: unknown voxels among 26 neighbours", Check::Range(1, 26));
    v("risk_margin_voxels", risk_margin_voxels, "m: no occupied voxel within this many voxels", Check::Range(0, 16));
  }
};

/// Packed leaf keys (mapping/voxel_key.h); the order of packed keys is the tie-break order
/// everywhere in REF.
using mapping::PackKey;
using mapping::UnpackKey;

/// The frontier set F and its safe subset SF, kept from the map's change sets.
class FrontierSet {
 public:
  explicit FrontierSet(const FrontierOptions& options = {});
  ~FrontierSet();
  FrontierSet(FrontierSet&&) noexcept;
  FrontierSet& operator=(FrontierSet&&) noexcept;

  /// Applies one scan's changes. Contract: the set has seen every change set of `map` since the
  /// map was empty (or since the last Rebuild); then F and SF equal WholeMap(map) exactly.
  /// Cost O(|changes| * (26 + (2m+1)^3)), independent of the map size.
  void Update(const mapping::OccupancyMap& map, const mapping::ChangeSet& changes);
  /// Discards everything and recomputes from the whole tree (for a map built elsewhere).
  void Rebuild(const mapping::OccupancyMap& map);

  size_t num_frontiers() const { return num_frontiers_; }  // |F|
  size_t num_safe() const { return num_safe_; }            // |SF|
  bool IsFrontier(const octomap::OcTreeKey& key) const;
  bool IsSafe(const octomap::OcTreeKey& key) const;  // a safe frontier
  /// The safe frontiers (or all frontiers), as packed keys sorted ascending.
  std::vector<uint64_t> SafeFrontiers() const;
  std::vector<uint64_t> AllFrontiers() const;
  /// Calls fn(const octomap::OcTreeKey&) for each safe frontier, in an unspecified order (callers
  /// that select must break ties by key).
  template <class Fn>
  void ForEachSafe(Fn&& fn) const {
    using F = std::remove_reference_t<Fn>;
    ForEachSafeImpl([](void* ctx, const octomap::OcTreeKey& k) { (*static_cast<F*>(ctx))(k); },
                    const_cast<void*>(static_cast<const void*>(&fn)));
  }

  /// Same, restricted to the keys in [lo, hi] per axis (visits only the blocks there).
  template <class Fn>
  void ForEachSafeInBox(const octomap::OcTreeKey& lo, const octomap::OcTreeKey& hi, Fn&& fn) const {
    using F = std::remove_reference_t<Fn>;
    ForEachSafeInBoxImpl(
        lo, hi, [](void* ctx, const octomap::OcTreeKey& k) { (*static_cast<F*>(ctx))(k); },
        const_cast<void*>(static_cast<const void*>(&fn)));
  }

  const FrontierOptions& options() const { return options_; }

  /// The oracle: the whole-map pass. Iterates every leaf of the tree (pruned free leaves expanded
  /// to their boundary voxels: interior ones have no unknown neighbour) and tests each free voxel
  /// against the map's own State() lookups; shares no state with the incremental path. Returns the
  /// frontiers (safe_only: the safe ones) as sorted packed keys. Cost grows with the map.
  static std::vector<uint64_t> WholeMap(const mapping::OccupancyMap& map, const FrontierOptions& options,
                                        bool safe_only);

 private:
  struct Cache;
  void ForEachSafeImpl(void (*fn)(void*, const octomap::OcTreeKey&), void* ctx) const;
  void ForEachSafeInBoxImpl(const octomap::OcTreeKey& lo, const octomap::OcTreeKey& hi,
                            void (*fn)(void*, const octomap::OcTreeKey&), void* ctx) const;

  FrontierOptions options_;
  std::unique_ptr<Cache> cache_;
  size_t num_frontiers_ = 0;
  size_t num_safe_ = 0;
};

}  // namespace cb::exploration
