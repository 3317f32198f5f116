#include "world/level_set_mesh.h"

#include <openvdb/tools/VolumeToMesh.h>

#include <string>
#include <utility>
#include <vector>

#include "core/error.h"

namespace cb::world {

TriangleMesh LevelSetMesh(const openvdb::FloatGrid& grid, double adaptivity, const char* what) {
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> tris;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(grid, points, tris, quads, 0.0, adaptivity);
  TriangleMesh mesh;
  mesh.vertices.reserve(points.size());
  for (const auto& p : points) mesh.vertices.emplace_back(p.x(), p.y(), p.z());
  mesh.triangles.reserve(tris.size() + 2 * quads.size());
  for (const auto& t : tris)
    mesh.triangles.emplace_back(static_cast<int>(t[0]), static_cast<int>(t[1]), static_cast<int>(t[2]));
  for (const auto& q : quads) {
    const int v0 = static_cast<int>(q[0]), v1 = static_cast<int>(q[1]), v2 = static_cast<int>(q[2]),
              v3 = static_cast<int>(q[3]);
    const auto& V = mesh.vertices;
    if ((V[v0] - V[v2]).squaredNorm() <= (V[v1] - V[v3]).squaredNorm()) {
      mesh.triangles.emplace_back(v0, v1, v2);
      mesh.triangles.emplace_back(v0, v2, v3);
    } else {
      mesh.triangles.emplace_back(v0, v1, v3);
      mesh.triangles.emplace_back(v1, v2, v3);
    }
  }
  if (mesh.empty()) throw InputError("", "", std::string(what) + " produced an empty mesh (check the options)");
  if (SignedVolume(mesh) > 0)
    for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
  return mesh;
}

}  // namespace cb::world
