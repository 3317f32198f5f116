// The triangle mesh every world is made of, in world coordinates (metres, Z up). Loaders
// (mesh_io.h) and the procedural generator (cave_generator.h) produce it; the Embree scene
// (embree_scene.h) and the renderer consume it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry.h"

namespace cb::world {

struct TriangleMesh {
  std::vector<Vec3f> vertices;             // m, world frame
  std::vector<Eigen::Vector3i> triangles;  // indices into vertices, counter-clockwise outward

  size_t num_triangles() const { return triangles.size(); }
  bool empty() const { return triangles.empty(); }

  Aabb Bounds() const {
    Aabb b = Aabb::Empty();
    for (const auto& v : vertices) b.Extend(v.cast<double>());
    return b;
  }

  /// Appends another mesh, transformed by T_world_mesh.
  void Append(const TriangleMesh& other, const Iso3& T_world_mesh = Iso3::Identity()) {
    const int base = static_cast<int>(vertices.size());
    const Eigen::Isometry3f T = T_world_mesh.cast<float>();
    vertices.reserve(vertices.size() + other.vertices.size());
    for (const auto& v : other.vertices) vertices.push_back(T * v);
    triangles.reserve(triangles.size() + other.triangles.size());
    for (const auto& t : other.triangles) triangles.push_back(t.array() + base);
  }
};

}  // namespace cb::world
