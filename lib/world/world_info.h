// What a user checks in a world before flying it (`cavebench world-info`): the mesh's open
// (boundary) edges grouped into holes, and whether a DAE file's <up_axis> tag agrees with its
// geometry. The start's free space and clearance and the ground-truth volume come from
// ground_truth.h and embree_scene.h; the command puts them together. This module only measures:
// it does not repair meshes.
#pragma once

#include <string>
#include <vector>

#include "core/geometry.h"
#include "world/mesh.h"

namespace cb::world {

/// One hole of the mesh: boundary edges (used by one triangle) connected through shared vertices.
struct OpenEdgeGroup {
  int64_t edges = 0;
  double length_m = 0.0;
  Aabb box = Aabb::Empty();
  Vec3 sample = Vec3::Zero();  // midpoint of one of its edges
};

struct EdgeReport {
  int64_t edges = 0;                  // distinct undirected edges, vertices joined by exact position
  int64_t open_edges = 0;             // used by one triangle
  int64_t nonmanifold_edges = 0;      // used by more than two triangles (overlaps, duplicate faces)
  int64_t degenerate_triangles = 0;   // two or more corners at the same position (ignored)
  std::vector<OpenEdgeGroup> groups;  // largest (by edge count) first
};

/// Edge topology of a mesh. Vertices at the same position are one vertex (an instance's copy of a
/// neighbour's seam vertex joins it), so open edges are those only one triangle uses.
EdgeReport AnalyseEdges(const TriangleMesh& mesh);

/// A DAE file's <up_axis> tag against its geometry.
struct UpAxisCheck {
  bool is_dae = false;
  std::string tag;             // "Y_UP", "Z_UP", "X_UP", or empty when the file has none
  int shortest_axis = -1;      // of the file's raw coordinates (0 x, 1 y, 2 z)
  Vec3 extent = Vec3::Zero();  // raw coordinates' extent
  bool disagrees = false;      // the tag names an axis other than the shortest extent's
};

/// Reads the tag from the file's text and the extent from the mesh loaded without any axis
/// conversion. Not DAE: is_dae false and nothing else set. Throws InputError when it cannot load.
UpAxisCheck CheckDaeUpAxis(const std::string& path);

}  // namespace cb::world
