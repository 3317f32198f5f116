// Test helpers for the sim module: a closed box room world written to a temporary directory.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>

#include "world/mesh.h"
#include "world/mesh_io.h"

namespace cb::sim::testing {

inline std::filesystem::path FreshDir(const std::string& name) {
  const auto dir = std::filesystem::path(CAVEBENCH_BINARY_DIR) / "test_tmp" / "sim" / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

/// A closed box [lo, hi], its normals facing outwards (positive signed volume): a room around a start
/// inside it, or a solid inside larger bounds.
inline world::TriangleMesh Room(const Vec3& lo, const Vec3& hi) {
  world::TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back(static_cast<float>((i & 1) ? hi.x() : lo.x()),
                            static_cast<float>((i & 2) ? hi.y() : lo.y()),
                            static_cast<float>((i & 4) ? hi.z() : lo.z()));
  // Faces as quads of corner indices, then split.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.triangles.emplace_back(q[0], q[1], q[2]);
    m.triangles.emplace_back(q[0], q[2], q[3]);
  }
  return m;
}

/// Writes room.ply and room.yaml (start inside) into dir and returns the world file path.
inline std::string WriteRoomWorld(const std::filesystem::path& dir, const Vec3& lo, const Vec3& hi, const Vec3& start) {
  world::SaveMeshPly(Room(lo, hi), (dir / "room.ply").string());
  std::ofstream w(dir / "room.yaml");
  w << "name: room\nmeshes:\n  - {file: room.ply}\n"
    << "start: {x: " << start.x() << ", y: " << start.y() << ", z: " << start.z() << ", yaw: 0}\n";
  return (dir / "room.yaml").string();
}

}  // namespace cb::sim::testing
