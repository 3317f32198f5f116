// Procedural mine generator: a drift network of the size of a real mine (worlds/large_mine.yaml),
// the world the scaling benchmarks compare with the paper-scale cave.
//
// A mine is stacked levels of straight drifts with a rectangular profile: on each level, main
// drifts along x (some end short of the far side: dead ends) and cross-cuts along y between
// neighbouring main drifts (some left out, so the pillars between them differ in length), every
// drift with its own width and height. Ramps join consecutive levels: each runs along x in the
// middle of a pillar row, from a cross-cut of the lower level to a cross-cut of the upper one, its
// floor rising at a constant grade (the cross-cuts of that row it passes over are left out on both
// levels). The free space is the union of these boxes and sloped prisms as a signed distance field,
// sampled only in the 8^3-voxel tiles a primitive reaches, stored in an OpenVDB level set and
// meshed with openvdb::tools::volumeToMesh, whose adaptivity merges the flat walls into large
// polygons (the mesh stays closed). Walls are smooth: no noise, so the mesh stays small.
//
// Deterministic for a seed: every random draw comes from one cb::Rng in a fixed order and the
// parallel sampling writes disjoint tiles that are inserted in tile order.
#pragma once

#include <cstdint>
#include <string>

#include "core/geometry.h"
#include "core/options.h"
#include "world/cave_generator.h"

namespace cb::world {

struct MineGeneratorOptions {
  uint64_t seed = 1;                  // everything random derives from it
  Vec3 size_m = Vec3(530, 270, 30);   // the mine fits in [0, size_m] (m)
  int levels = 2;                     // stacked levels, joined by ramps
  double first_floor_m = 3.0;         // floor height of the lowest level (m)
  double level_spacing_m = 15.0;      // floor-to-floor height between levels (m)
  int main_drifts = 5;                // drifts along x per level
  double cross_cut_spacing_m = 40.0;  // spacing of the cross-cuts along x (m)
  double cross_cut_keep = 0.75;       // probability that a cross-cut is driven
  double short_drift_fraction = 0.3;  // probability that a main drift ends short (a dead end)
  double edge_margin_m = 10.0;        // distance of the outermost drift axes from the box's sides (m)
  double width_min_m = 4.0;           // drift width range (m)
  double width_max_m = 6.0;
  double height_min_m = 3.0;  // drift height range (m)
  double height_max_m = 5.0;
  int ramps_per_level_pair = 3;  // ramps between consecutive levels
  double ramp_grade = 0.14;      // rise over run of a ramp
  double voxel_size_m = 0.4;     // SDF voxel size (m)
  double adaptivity = 0.5;       // volumeToMesh adaptivity (0: a quad per voxel face)

  template <class V>
  void Visit(V& v) {
    v("seed", seed, "random seed");
    v("size_m", size_m, "mine box [x, y, z] (m)", Check::Positive());
    v("levels", levels, "number of stacked levels", Check::Range(1, 5));
    v("first_floor_m", first_floor_m, "floor height of the lowest level (m)", Check::Positive());
    v("level_spacing_m", level_spacing_m, "floor-to-floor height between levels (m)", Check::Positive());
    v("main_drifts", main_drifts, "drifts along x per level", Check::Range(2, 50));
    v("cross_cut_spacing_m", cross_cut_spacing_m, "spacing of the cross-cuts (m)", Check::Positive());
    v("cross_cut_keep", cross_cut_keep, "probability that a cross-cut is driven", Check::Range(0.0, 1.0));
    v("short_drift_fraction", short_drift_fraction, "probability that a main drift ends short", Check::Range(0.0, 1.0));
    v("edge_margin_m", edge_margin_m, "distance of the outermost drift axes from the box's sides (m)",
      Check::Positive());
    v("width_min_m", width_min_m, "smallest drift width (m)", Check::Positive());
    v("width_max_m", width_max_m, "largest drift width (m)", Check::Positive());
    v("height_min_m", height_min_m, "smallest drift height (m)", Check::Positive());
    v("height_max_m", height_max_m, "largest drift height (m)", Check::Positive());
    v("ramps_per_level_pair", ramps_per_level_pair, "ramps between consecutive levels", Check::Range(1, 20));
    v("ramp_grade", ramp_grade, "rise over run of a ramp", Check::Range(0.02, 0.5));
    v("voxel_size_m", voxel_size_m, "SDF voxel size (m)", Check::Range(0.05, 2.0));
    v("adaptivity", adaptivity, "mesh adaptivity (0 to 1)", Check::Range(0.0, 1.0));
  }
};

/// The "large" mine: 530 x 270 x 30 m (drifts over about 515 x 255 m), two levels, five main drifts a level, three
/// ramps.
MineGeneratorOptions MinePreset(uint64_t seed = 1);

/// Generates a mine. Deterministic: the same options give a bit-identical mesh. Of the features,
/// it fills nodes (drift junctions), edges (drifts and ramps), dead_ends (the open ends of short
/// main drifts), shafts (the ramps), max_slope_deg (the ramps' grade), tunnel_length_m (drift axes),
/// sdf_free_volume_m3 and start_clearance_m. The start is on the first level's first main drift,
/// 6 m from its closed end, facing along it.
GeneratedCave GenerateMine(const MineGeneratorOptions& options);

}  // namespace cb::world
