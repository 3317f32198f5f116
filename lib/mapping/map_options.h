// The scenario's `map:` block: how scans become an occupancy map. These are OctoMap's own
// parameters (resolution, hit/miss probabilities, clamping), the insertion range of the REF
// authors' code (10 m), and the PCL filtering in front of OctoMap.
//
// This header is light on purpose (no OctoMap, no PCL): the CLI and the sim read and print it
// without pulling the map in. It is not the map; see mapping/occupancy_map.h.
#pragma once

#include <string>

#include "core/options.h"

namespace cb::mapping {

struct MapOptions {
  /// Edge of a leaf voxel (m). The paper runs 0.3, 0.5, 0.7 and 0.9; the authors' code 0.4.
  double resolution_m = 0.5;
  /// Returns closer than this mark their voxel occupied and clear the ray to it; misses and
  /// returns beyond it clear free space up to this range along their ray and mark nothing
  /// occupied (the REF authors' code: 10 m, a fraction of the VLP-16's 100 m).
  double insert_range_m = 10.0;
  /// Crop, before anything else: points closer than this are dropped (the vehicle's own frame,
  /// propellers) (m).
  double crop_min_range_m = 0.3;
  /// Crop: points farther than this are dropped, neither clearing nor marking (m). The default
  /// keeps everything a 100 m LiDAR returns.
  double crop_max_range_m = 200.0;
  /// Run PCL's VoxelGrid over the scan before ray casting (one point per leaf, their centroid).
  /// With the leaf equal to the resolution this is the discretised update: one ray per hit
  /// voxel instead of one per return.
  bool voxel_filter = true;
  /// VoxelGrid leaf edge (m); 0 uses resolution_m.
  double voxel_filter_leaf_m = 0.0;
  /// With the voxel filter on, every ray of the scan (not only one per filter leaf) still clears
  /// the last ray_tail_voxels * resolution_m of its length before its end (in voxel edges; 0: only
  /// the filtered rays clear). Near their ends the rays into one leaf fan out over more voxels
  /// than the one ray to the leaf's centroid crosses, and the clearing rays cut at the insertion
  /// range clear the shell there; casting the tails keeps the map within 1 % of OctoMap's stock
  /// (unfiltered) update (apps/bench/mapping_bench.cc, tests/mapping StockOracle).
  double ray_tail_voxels = 3.0;
  /// Worker threads of a scan update (the two VoxelGrid passes and the rays' tails, split into
  /// fixed blocks of rays whose results are merged in ray order): 1 (the default) runs it on the
  /// calling thread, 0 uses TBB's default (every core). The map and the change sets are the same
  /// for any value; only the wall time differs. Serial by default: the mission runs the map update
  /// beside other stages (timing.parallel_stages, timing.map_pipeline), which keep the other cores
  /// busy, so more threads here add CPU rather than speed (apps/bench/mapping_bench.cc,
  /// BM_CaveUpdate_Ours threads:1 vs threads:2, measures it).
  int threads = 1;
  /// OctoMap's sensor model: probability that a voxel holding a return is occupied.
  double prob_hit = 0.7;
  /// Probability that a voxel a ray passes through is occupied (below 0.5: evidence of free).
  double prob_miss = 0.4;
  /// Lower clamping bound of a voxel's occupancy probability (keeps the map able to change).
  double clamp_min = 0.12;
  /// Upper clamping bound of a voxel's occupancy probability.
  double clamp_max = 0.97;
  /// A known voxel is occupied when its probability is above this, free otherwise.
  double occupancy_threshold = 0.5;

  template <class V>
  void Visit(V& v) {
    v("resolution_m", resolution_m, "leaf voxel edge (m); the paper uses 0.3, 0.5, 0.7, 0.9",
      Check::OpenClosed(0.0, 10.0));
    v("insert_range_m", insert_range_m,
      "returns within it mark occupied; misses and farther returns clear up to it (m)", Check::Positive());
    v("crop_min_range_m", crop_min_range_m, "drop points closer than this (m)", Check::NonNegative());
    v("crop_max_range_m", crop_max_range_m, "drop points farther than this (m)", Check::Positive());
    v("voxel_filter", voxel_filter, "PCL VoxelGrid the scan before ray casting (discretised update)");
    v("voxel_filter_leaf_m", voxel_filter_leaf_m, "VoxelGrid leaf edge (m); 0 = resolution_m", Check::NonNegative());
    v("ray_tail_voxels", ray_tail_voxels,
      "with the voxel filter, every ray still clears this many voxel edges before its end", Check::NonNegative());
    v("threads", threads, "worker threads of a scan update (1 = serial, 0 = every core); same map for any value",
      Check::NonNegative());
    v("prob_hit", prob_hit, "occupancy probability of a voxel holding a return", Check::Interval(0.5, 1.0, true, true));
    v("prob_miss", prob_miss, "occupancy probability of a voxel a ray passes through",
      Check::Interval(0.0, 0.5, true, true));
    v("clamp_min", clamp_min, "lower clamping bound of the occupancy probability",
      Check::Interval(0.0, 0.5, true, false));
    v("clamp_max", clamp_max, "upper clamping bound of the occupancy probability",
      Check::Interval(0.5, 1.0, false, true));
    v("occupancy_threshold", occupancy_threshold, "probability above which a voxel is occupied",
      Check::Interval(0.0, 1.0, true, true));
  }

  /// Checks each field (as the YAML reader does) and the relations between them; throws
  /// cb::InputError naming `file` and the key `prefix.field`. The OccupancyMap constructor calls
  /// it, so a map is never built from bad options.
  void Validate(const std::string& file = "", const std::string& prefix = "map") const;

  /// The VoxelGrid leaf actually used (m).
  double voxel_leaf_m() const { return voxel_filter_leaf_m > 0.0 ? voxel_filter_leaf_m : resolution_m; }
};

}  // namespace cb::mapping
