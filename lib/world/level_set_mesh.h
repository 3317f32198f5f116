// The zero crossing of an OpenVDB level set as a triangle mesh, for the world generators (the cave
// and the mine): OpenVDB's volumeToMesh, its quads split along the shorter diagonal (better-shaped
// triangles, the quad's winding kept), wound so the normals face the free space (the enclosed free
// region has negative signed volume). Internal to the world module.
#pragma once

#include <openvdb/openvdb.h>

#include "world/mesh_io.h"

namespace cb::world {

/// `what` names the generator in the error thrown for an empty mesh.
TriangleMesh LevelSetMesh(const openvdb::FloatGrid& grid, double adaptivity, const char* what);

}  // namespace cb::world
