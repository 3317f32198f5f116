// Procedural cave generator: the cave meshes of worlds/ are the project's own, generated here. The
// REF paper's cave has "multiple junctions, obstructed walls, narrow openings, steep slopes,
// tunnels with dead ends, large voids" and measures about 150 x 100 x 30 m.
//
// A cave is a graph: nodes sampled in the box (Poisson-disc, per level), joined by a Euclidean
// minimum spanning tree plus a few loop edges; the MST's leaves are dead ends, nodes of degree >= 3
// junctions. Every edge becomes a tube along a wiggling polyline with a varying radius; some edges
// get a constriction (a narrow opening under 2 m wide) or a steep ramp; some nodes become large
// voids (unions of ellipsoids); multi-level caves join levels by vertical shafts. The free space is
// the union of these primitives as a signed distance field (negative in free space), sampled on a
// voxel grid, displaced by fractal value noise (rough walls), stored in an OpenVDB level set and
// meshed with openvdb::tools::volumeToMesh (quads split into triangles). The mesh is closed and
// watertight, and its triangles are wound so that their normals face the free space.
//
// Deterministic for a seed: all randomness comes from cb::Rng / cb::CounterRng seeded from
// `seed`, parallel work writes disjoint cells. This is not a geological model: no erosion, no
// stalactites, no floor flattening.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry.h"
#include "core/options.h"
#include "world/mesh.h"

namespace cb::world {

struct CaveGeneratorOptions {
  uint64_t seed = 1;                 // everything random derives from it
  Vec3 size_m = Vec3(40, 30, 10);    // the cave fits in [0, size_m] (m)
  int levels = 1;                    // > 1: stacked levels joined by vertical shafts
  int nodes_per_level = 7;           // tunnel-graph nodes per level
  double min_node_spacing_m = 8.0;   // Poisson-disc radius between nodes (m)
  double node_z_jitter_m = 1.0;      // node height spread around its level (m)
  int loop_edges = 1;                // edges added to the spanning tree (loops, junctions)
  int shafts_per_level_pair = 2;     // vertical shafts between consecutive levels
  double tunnel_radius_min_m = 1.4;  // tube radius range (m)
  double tunnel_radius_max_m = 2.2;
  int voids = 1;                   // large chambers placed at nodes
  double void_radius_min_m = 4.0;  // horizontal semi-axis range of a chamber (m)
  double void_radius_max_m = 6.0;
  int narrow_openings = 1;        // edges with a constriction
  double narrow_radius_m = 0.85;  // constriction radius (m): width 2r < 2 m
  // Ours: constrictions only on the loop edges, so every part of the cave stays reachable around
  // them (the spanning tree alone joins all nodes) when a planner cannot pass one.
  bool narrow_on_loops_only = false;
  double narrow_taper_m = 2.5;  // length over which a constriction widens back to the tunnel (m)
  // Ours: > 0, a constriction's edge midpoint keeps this distance from every other edge's axis (the
  // straight line between its nodes) and from every chamber's largest semi-axis, so no neighbouring
  // tunnel or chamber widens it; 0: no such check.
  double narrow_clear_m = 0.0;
  int steep_ramps = 1;                  // edges with a steep up/down ramp
  double steep_slope_deg = 45.0;        // ramp slope (deg)
  double steep_rise_m = 3.0;            // ramp height (m)
  double wiggle_m = 1.5;                // lateral meander amplitude of tunnels (m)
  double wall_roughness_m = 0.3;        // noise displacement amplitude of walls (m)
  double roughness_wavelength_m = 1.6;  // finest noise wavelength (m)
  double voxel_size_m = 0.25;           // SDF voxel size; sets mesh resolution and triangle count
  // Passage height (ours, not the paper's): > 0 caps every tunnel's floor and roof at half a height
  // drawn per node in [tunnel_height_min_m, tunnel_height_max_m] below and above its axis, so a
  // tunnel wider than that is a flat gallery; 0 leaves the tubes round. Shafts stay round.
  double tunnel_height_min_m = 0.0;
  double tunnel_height_max_m = 0.0;
  double void_height_max_m = 0.0;  // > 0: a chamber's height is at most this (m); 0: no cap
  double adaptivity = 0.0;         // volumeToMesh adaptivity (0: a quad per voxel face)

  template <class V>
  void Visit(V& v) {
    v("seed", seed, "random seed");
    v("size_m", size_m, "cave box [x, y, z] (m)", Check::Positive());
    v("levels", levels, "number of stacked levels", Check::Range(1, 5));
    v("nodes_per_level", nodes_per_level, "tunnel-graph nodes per level", Check::Range(2, 200));
    v("min_node_spacing_m", min_node_spacing_m, "Poisson-disc spacing of nodes (m)", Check::Positive());
    v("node_z_jitter_m", node_z_jitter_m, "node height spread (m)", Check::NonNegative());
    v("loop_edges", loop_edges, "extra edges closing loops", Check::Range(0, 100));
    v("shafts_per_level_pair", shafts_per_level_pair, "vertical shafts between levels", Check::Range(1, 10));
    v("tunnel_radius_min_m", tunnel_radius_min_m, "smallest tunnel radius (m)", Check::Positive());
    v("tunnel_radius_max_m", tunnel_radius_max_m, "largest tunnel radius (m)", Check::Positive());
    v("voids", voids, "number of large chambers", Check::Range(0, 50));
    v("void_radius_min_m", void_radius_min_m, "smallest chamber semi-axis (m)", Check::Positive());
    v("void_radius_max_m", void_radius_max_m, "largest chamber semi-axis (m)", Check::Positive());
    v("narrow_openings", narrow_openings, "edges with a constriction", Check::Range(0, 50));
    v("narrow_radius_m", narrow_radius_m, "constriction radius (m)", Check::Range(0.3, 2.0));
    v("narrow_on_loops_only", narrow_on_loops_only, "constrictions only on loop edges");
    v("narrow_taper_m", narrow_taper_m, "length of a constriction's taper (m)", Check::Positive());
    v("narrow_clear_m", narrow_clear_m, "distance of a constriction from other tunnels' axes (m), 0: any",
      Check::NonNegative());
    v("steep_ramps", steep_ramps, "edges with a steep ramp", Check::Range(0, 50));
    v("steep_slope_deg", steep_slope_deg, "ramp slope (deg)", Check::Range(5, 85));
    v("steep_rise_m", steep_rise_m, "ramp height (m)", Check::Positive());
    v("wiggle_m", wiggle_m, "lateral meander amplitude (m)", Check::NonNegative());
    v("wall_roughness_m", wall_roughness_m, "wall noise amplitude (m)", Check::NonNegative());
    v("roughness_wavelength_m", roughness_wavelength_m, "finest noise wavelength (m)", Check::Positive());
    v("voxel_size_m", voxel_size_m, "SDF voxel size (m)", Check::Range(0.05, 2.0));
    v("tunnel_height_min_m", tunnel_height_min_m, "smallest capped tunnel height (m), 0: round tubes",
      Check::NonNegative());
    v("tunnel_height_max_m", tunnel_height_max_m, "largest capped tunnel height (m), 0: round tubes",
      Check::NonNegative());
    v("void_height_max_m", void_height_max_m, "largest chamber height (m), 0: no cap", Check::NonNegative());
    v("adaptivity", adaptivity, "mesh adaptivity (0 to 1)", Check::Range(0.0, 1.0));
  }
};

/// Presets: "small" (about 40 x 30 x 10 m, a few tunnels, meshes in a few seconds; for tests),
/// "paper" (about 150 x 100 x 30 m like the paper's LTU cave), "multilevel" (three levels joined by
/// vertical shafts), "paper-large" (a larger cave of galleries 3-5 m tall whose floors and roofs a
/// VLP-16 flying mid-height maps within a 10 m insertion range, with flat chambers, sloping
/// tunnels and ramps, sized so a 1200 s mission does not run out of cave). Throws InputError on an
/// unknown name.
CaveGeneratorOptions CavePreset(const std::string& name, uint64_t seed = 1);
std::vector<std::string> CavePresetNames();

/// What the generator built, so tests and users can check the features are present. Points are
/// on tunnel axes / chamber centres (world frame, m).
struct CaveFeatures {
  int nodes = 0;
  int edges = 0;
  std::vector<Vec3> junctions;          // nodes of degree >= 3
  std::vector<Vec3> dead_ends;          // tunnel ends (degree-1 nodes that are not chambers)
  std::vector<Vec3> narrow_openings;    // centre of each constriction
  std::vector<double> narrow_widths_m;  // designed width 2r of each constriction (before noise)
  std::vector<Vec3> voids;              // chamber centres
  std::vector<Vec3> void_radii_m;       // chamber semi-axes
  int loops = 0;                        // independent cycles of the passage graph: edges - nodes + components
  int shafts = 0;                       // vertical shafts (multi-level)
  double max_slope_deg = 0.0;           // steepest tunnel-axis segment
  double tunnel_length_m = 0.0;         // total axis length
  double sdf_free_volume_m3 = 0.0;      // voxels with negative SDF times voxel volume
  double start_clearance_m = 0.0;       // distance from the start to the mesh (exact, Embree)
  // Tunnel axis samples (about every 0.75 m along every tube) with the tube's designed half-width
  // there (the constriction's radius, before the wall noise), so tests can check the openings.
  std::vector<Vec3> axis_points;
  std::vector<double> axis_radii_m;
};

struct GeneratedCave {
  TriangleMesh mesh;  // closed, watertight, normals facing the free space
  Pose start;         // on a tunnel axis near a dead end, yaw along the tunnel
  Aabb bounds;        // [0, size_m]
  CaveFeatures features;
};

/// Generates a cave. Deterministic: the same options give a bit-identical mesh.
GeneratedCave GenerateCave(const CaveGeneratorOptions& options);

}  // namespace cb::world
