// The mbplanner baseline (planner.name = mbplanner): a motion-primitive-tree exploration planner
// after Dharmadhikari et al. 2020, "Motion primitives-based path planning for fast and agile
// exploration using aerial robots" (ntnu-arl/mbplanner_ros, its cave configuration), the planner
// the REF paper compares against.
//
// What it reproduces (MBTree::buildTree / evaluateGraph of the public code):
//   - a tree of motion primitives from the root (the vehicle's position and velocity): each edge
//     applies one sampled acceleration for `primitive_time_s` at `dt_s`, the velocity clamped to
//     `max_speed_mps` (ṗ integrated exactly per step). Level 1 samples `samples` accelerations
//     (a quarter around the current flight direction at full magnitude, one straight ahead, the
//     rest with a uniform direction in the horizontal plane, magnitude in [0, a_max] and a small
//     vertical part in ±max_vertical_accel_mps2), later levels `later_samples` per vertex (the
//     parent's acceleration first, then directions within ±accel_cone_rad of it) up to level
//     `branch_limit`, one per vertex beyond, for `iterations` levels;
//   - each integration step checked against the map: the voxel must be known free (unknown is
//     rejected, as the code requires free space, unless allow_unknown) and no occupied voxel
//     closer than `safety_distance_m`. A primitive blocked before `min_edge_steps` steps is
//     rejected and resampled (up to max_attempts_per_vertex); one blocked later is cut at its last
//     valid step. Note: the cave config's `min_edge_length: 3` is compared with the step index in
//     the code (3 steps of 0.25 s), not metres; we keep that meaning. With v_max 1.5 m/s and 1.5 s
//     primitives a 3 m edge is not even reachable, which is another reason to read it as steps;
//   - vertices closer than min_vertex_separation_m to an existing vertex are rejected;
//   - each vertex's volumetric gain: a deterministic LiDAR ray set from the vertex (horizontal
//     360° at gain_horizontal_step_deg, vertical ±gain_vertical_fov_deg/2 at gain_vertical_step_deg,
//     by default the cave config's VLP16 gain model: 20 m, 10 deg, 5 x 3 deg steps) marched voxel by voxel up to
//     gain_range_m, or the map's insertion range when that is shorter (gain_within_insert_range, ours, on by
//     default: voxels beyond it stay unknown whatever the view), stopping at the first occupied voxel; each
//     distinct voxel inside the exploration bounds counts once
//     per vertex, unknown × 50, free × 1, occupied × 0 (the published weights);
//   - path score of each leaf: Σ over its root path's vertices of gain × exp(−λ·path length to
//     the vertex) (λ = path_length_penalty_per_m; 0 in the cave config); the best leaf wins.
//
// Our choices (the public code's global planner and ROS plumbing are not reproduced as such):
//   - receding horizon: the goal is the first vertex of the best path at least min_goal_distance_m
//     (straight line) from the root, so that a goal is not "reached" inside the goal tolerance at
//     once; or, with max_traverse_length_m > 0, the code's rule: the state of the best branch
//     (integration step by step) at which its path length reaches max_traverse_length_m, or the
//     leaf. The planner answers kKeep until the goal is reached or reported unreachable. The
//     code's extension of the path until its end has a safety path (predict_hit) is not
//     reproduced;
//   - a tree with zero gain (no traversable leaf, or a best score of 0): zero_gain = reposition
//     (ours) repositions (below) or goes home; zero_gain = safety_path (the code) flies back along
//     the previous best path, one of its vertices further back at each zero-gain tree;
//   - repositioning (mbplanner's global planner; `reposition`, which mbplanner_ros's automatic mode
//     does not run): "gain" here is a vertex's unknown-voxel part
//     (unknown count × unknown_voxel_gain), so that a large known room does not count as
//     promising. Every tree's vertices with it above low_gain_threshold enter an archive (one per
//     cell of archive_spacing_m). When the best vertex's unknown gain of the local tree stays below
//     low_gain_threshold for low_gain_iterations consecutive trees,
//     the planner flies to the archived place maximising gain × exp(−reposition_penalty_per_m ·
//     straight-line distance). Gains only fall as the map fills, so a stored gain is an upper bound:
//     candidates are re-evaluated lazily, best bound first, until the best re-evaluated score beats
//     every remaining bound (exact argmax with few evaluations). Places the path planner reports
//     unreachable are dropped;
//   - kHome when the time left is below the estimated time home (straight-line distance ×
//     home_path_factor / max_speed_mps + home_margin_s), or when neither the tree nor the archive
//     has any place with gain above the threshold.
//
// What it is not: not the full mbplanner stack (no safety-path "predict_hit" emergency paths, no
// similar-path clustering, no voxblox ESDF: distances come from OccupancyMap::DistanceToObstacle).
// It does not fly the primitives: the goal goes to D*+ and the NMPC like every planner's goal,
// which keeps the comparison with REF about the choice of goals.
#pragma once

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>
// After the standard headers: OcTreeKey.h uses uint16_t and size_t without including them.
#include <octomap/OcTreeKey.h>

#include "core/geometry.h"
#include "core/options.h"
#include "core/rng.h"
#include "exploration/baseline_options.h"
#include "exploration/planner.h"

namespace cb::mapping {
class OccupancyMap;
}

namespace cb::exploration {

/// Volumetric gain of a view point (counts of distinct voxels a ray set reaches, and the weighted
/// sum). Exposed for the tests' brute-force oracle.
struct ViewGain {
  size_t unknown = 0, free = 0, occupied = 0;
  /// Of `unknown`, the voxels whose centre lies beyond the map's insertion range from the view:
  /// no scan from there fills them (a diagnostic; the gain counts them unless the rays are cut
  /// there, MbplannerOptions::gain_within_insert_range).
  size_t unknown_beyond_insert = 0;
  double gain = 0.0;
};

/// One tree vertex (exposed for tests).
struct MbVertex {
  Vec3 p = Vec3::Zero();
  Vec3 v = Vec3::Zero();
  Vec3 a = Vec3::Zero();  // acceleration of the edge into this vertex
  int parent = -1;
  int level = 0;
  double path_length_m = 0.0;        // along the primitives from the root
  double gain = 0.0;                 // weighted sum of the voxels seen
  size_t unknown_voxels = 0;         // ViewGain::unknown of its view (its gain's unknown part: UnknownGain)
  size_t unknown_beyond_insert = 0;  // ViewGain::unknown_beyond_insert of its view
  int children = 0;
};

class MbPlanner final : public ExplorationPlanner {
 public:
  MbPlanner(const MbplannerOptions& options, double goal_tolerance_m, uint64_t seed);
  Decision Plan(const PlannerInput& input) override;
  std::string name() const override { return "mbplanner"; }

  /// Builds the motion primitive tree from (p, v) over `map` within `bounds` and computes every
  /// vertex's gain. Vertex 0 is the root. Used by Plan(); public for the tests.
  std::vector<MbVertex> BuildTree(const mapping::OccupancyMap& map, const Aabb& bounds, const Vec3& p, const Vec3& v,
                                  double heading_rad);
  /// Index of the best leaf of a tree (max path score), -1 if the tree has no edge.
  int BestLeaf(const std::vector<MbVertex>& tree) const;
  /// Path score of vertex i: Σ over its root path of gain × exp(−λ·path length).
  double PathScore(const std::vector<MbVertex>& tree, int i) const;
  /// The unknown-voxel part of a vertex's gain: its unknown count × unknown_voxel_gain.
  double UnknownGain(const MbVertex& v) const {
    return opt_.unknown_voxel_gain * static_cast<double>(v.unknown_voxels);
  }
  /// Gain of a view point with the option's ray set (voxels inside `bounds` only).
  ViewGain Gain(const mapping::OccupancyMap& map, const Aabb& bounds, const Vec3& p);
  /// The deterministic unit ray directions of the gain model.
  const std::vector<Vec3>& gain_rays() const { return rays_; }
  /// Whether a primitive may pass through p (known free unless allow_unknown, clear of obstacles).
  bool Traversable(const mapping::OccupancyMap& map, const Aabb& bounds, const Vec3& p) const;

  struct ArchivedPlace {
    Vec3 p;
    double gain;  // last evaluated unknown-voxel gain (an upper bound of the current one)
  };
  const std::vector<ArchivedPlace>& archive() const { return archive_; }

 private:
  uint8_t CachedState(const mapping::OccupancyMap& map, uint64_t packed_key, const octomap::OcTreeKey& k);
  void Archive(const std::vector<MbVertex>& tree);
  bool Reposition(const PlannerInput& in, Decision* d);
  // zero_gain = safety_path: back along prev_path_ (see MbplannerOptions::zero_gain).
  Decision SafetyPath(const PlannerInput& in);
  /// The goal on the best path root..leaf (`path`, vertex indices without the root): the first
  /// vertex min_goal_distance_m from the root, or with max_traverse_length_m > 0 the integration
  /// step at which the branch's path length reaches it. *through receives the vertices passed
  /// before the goal.
  Vec3 GoalOnPath(const std::vector<MbVertex>& tree, const std::vector<int>& path, const Vec3& root, int* goal_vertex,
                  std::vector<Vec3>* through) const;

  MbplannerOptions opt_;
  double goal_tolerance_m_;
  Rng rng_;
  std::vector<Vec3> rays_;
  std::vector<ArchivedPlace> archive_;
  std::unordered_map<uint64_t, uint8_t> state_cache_;  // voxel states during one Plan() call
  size_t cache_scan_ = static_cast<size_t>(-1);        // map.num_scans() the cache belongs to
  std::vector<uint64_t> scratch_keys_;

  bool have_goal_ = false;
  bool homing_ = false;
  bool repositioning_ = false;
  bool safety_path_ = false;  // flying back along prev_path_ (zero_gain = safety_path)
  // The last best path flown: the tree's root, the vertices passed, the goal (zero_gain = safety_path).
  std::vector<Vec3> prev_path_;
  Vec3 goal_ = Vec3::Zero();
  int low_gain_count_ = 0;
  size_t trees_built_ = 0;
};

}  // namespace cb::exploration
