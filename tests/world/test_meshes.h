// Test helpers: meshes with known geometry, written to disk in OBJ, PLY, STL and DAE by plain text
// writers that follow the formats' specifications (not through assimp, which is under test).
#pragma once

#include <filesystem>
#include <string>

#include "world/mesh.h"

namespace cb::world::testing {

/// A fresh, empty directory for the current test under the build tree.
std::filesystem::path TestDir();

void WriteText(const std::filesystem::path& path, const std::string& text);

/// Axis-aligned box, 8 vertices, 12 triangles wound counter-clockwise seen from outside.
TriangleMesh BoxMesh(const Vec3& lo, const Vec3& hi);
/// Icosphere of radius r (subdivided `levels` times), outward winding.
TriangleMesh IcoSphere(const Vec3& centre, double r, int levels);

std::string ToObj(const TriangleMesh& m);
std::string ToPlyAscii(const TriangleMesh& m);
std::string ToStlAscii(const TriangleMesh& m);
/// COLLADA 1.4.1 with the given <up_axis> tag ("Y_UP" or "Z_UP").
std::string ToDae(const TriangleMesh& m, const std::string& up_axis_tag);

}  // namespace cb::world::testing
