// Mesh files in and out (OBJ, PLY, STL, DAE; Y-up or Z-up; composed with Gazebo-style tile poses
// by world.h). LoadMesh reads any format assimp reads — OBJ, PLY, STL and COLLADA
// (DAE) are the ones tested — triangulates, joins identical vertices, flattens the node hierarchy
// and converts to the world convention: metres, Z up. SaveMeshPly writes the generator's output as
// binary PLY. This is not a scene importer: materials, textures, cameras and animations are dropped,
// and points and lines are ignored. Poses of mesh instances are applied by world.h, not here.
#pragma once

#include <string>

#include "core/options.h"
#include "world/mesh.h"

namespace cb::world {

/// How to interpret a mesh file's coordinates.
struct MeshLoadOptions {
  /// Uniform factor from file units to metres (applied before the up-axis conversion); 1.0 by
  /// default. Gazebo models in centimetres need 0.01.
  double scale = 1.0;
  /// Which file axis points up: "z" (the world convention; nothing is done) or "y" (Gazebo and
  /// most modelling tools' exports): a Y-up point (x, y, z) becomes (x, -z, y), a +90 degree
  /// rotation about X. For DAE the file's own <up_axis> tag is ignored: this option is the only
  /// source, so a world file states what it means.
  std::string up_axis = "z";

  template <class V>
  void Visit(V& v) {
    v("scale", scale, "uniform factor from file units to metres", Check::Positive());
    v("up_axis", up_axis, "file axis that points up: z (world) or y (converted to Z-up)", Check::OneOf({"z", "y"}));
  }
};

/// Loads all triangles of a mesh file (every mesh in it, node transforms applied). A missing file,
/// an unreadable or malformed one (assimp's error string is wrapped) or one without triangles
/// throws InputError naming the file.
TriangleMesh LoadMesh(const std::string& path, const MeshLoadOptions& options = {});

/// Writes a binary little-endian PLY (float x, y, z; uchar-int vertex_indices), atomically
/// (temporary file, rename). Throws InputError naming the path when it cannot be written.
void SaveMeshPly(const TriangleMesh& mesh, const std::string& path);

/// Signed volume enclosed by a closed mesh (divergence theorem, m^3): positive when triangles wind
/// counter-clockwise seen from outside, negative when the normals face the enclosed space (a cave).
double SignedVolume(const TriangleMesh& mesh);

}  // namespace cb::world
