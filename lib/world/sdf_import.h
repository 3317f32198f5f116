// Gazebo classic SDF worlds into cavebench world files (`cavebench import-sdf`). ParseSdfWorld reads
// a world file's XML (tinyxml2), resolves `<include><uri>model://NAME</uri>` through model paths
// (NAME/model.sdf, or the file NAME/model.config names) and inline `<model>`s, nested models
// included, and composes each geometry's world pose as world * model * ... * link * collision
// (SDF poses are "x y z roll pitch yaw", rotation Rz(yaw) Ry(pitch) Rx(roll), each relative to its
// parent element). A world's `<state>` block holds the world poses Gazebo applies on load; they
// replace the models' `<pose>` (top-level and nested models alike, as Gazebo's ModelState stores
// world poses). `<include><pose>` and `<include><name>` replace the included model's own pose and
// name. A link's collision geometry is used; its visuals only when it has no collision.
//
// Geometry: `<mesh>` (any format mesh_io reads; DAE, OBJ and STL are the ones Gazebo tiles use)
// with its `<scale>` and `<uri>` (model://, file:// or relative to the SDF file), and box, cylinder
// and sphere primitives, which are meshed. Everything else is skipped and reported with the model's
// name: lights, plugins, actors, plane geometry (ground planes, unless asked to mesh them),
// heightmaps and other geometry kinds. A mesh whose model cannot be found is an error naming the model unless
// skip_missing.
//
// This is not an SDF implementation: no frames other than the parent (`relative_to`/`frame`
// naming another frame is refused), no joints, physics, sensors or materials; `<submesh>` is
// ignored (the whole mesh is used, and the report says so).
#pragma once

#include <string>
#include <vector>

#include "core/geometry.h"
#include "world/mesh.h"
#include "world/world.h"

namespace cb::world {

struct SdfImportOptions {
  std::vector<std::string> model_paths;  // directories holding NAME/model.sdf
  bool skip_missing = false;             // a model that cannot be found is reported, not an error
  /// Plane geometry (ground planes) is meshed as a square instead of skipped. Gazebo's planes are
  /// infinite for collision; the square covers the footprint of the world's other geometry plus
  /// a margin. Tile worlds whose tiles have no floor of their own stand on it.
  bool ground_planes = false;
};

/// One piece of geometry of the world, placed in the world frame.
struct SdfGeometry {
  enum class Kind { kMesh, kBox, kCylinder, kSphere, kPlane };
  Kind kind = Kind::kMesh;
  std::string model;            // scoped model name ("outer::inner")
  std::string link;             // link name
  std::string element;          // "collision 'NAME'" or "visual 'NAME'"
  std::string mesh_file;        // kMesh: the resolved file (absolute or as the model paths give it)
  std::string mesh_uri;         // kMesh: the URI as written
  Vec3 scale = Vec3::Ones();    // kMesh: <mesh><scale>
  Vec3 size = Vec3::Zero();     // kBox: edge lengths; kCylinder: (radius, radius, length); kSphere: (r, r, r)
  Vec3 normal = Vec3::UnitZ();  // kPlane: the plane's normal in the geometry frame
  Iso3 T_world_geometry = Iso3::Identity();
};

struct SdfWorld {
  std::string file;                     // the SDF file parsed
  std::string name;                     // <world name=...>
  std::vector<SdfGeometry> geometries;  // in document order
  std::vector<std::string> skipped;     // one human-readable line per skipped thing
};

/// Parses and resolves an SDF world. Throws InputError naming the file, the element and its line on
/// malformed XML, a file without <world>, a malformed <pose>, <scale> or primitive size, a pose
/// relative to a named frame, and (unless options.skip_missing) a model that cannot be found.
SdfWorld ParseSdfWorld(const std::string& sdf_path, const SdfImportOptions& options);

/// Triangles of a primitive in its geometry frame: box centred on the origin, cylinder along z
/// centred on the origin (64 segments), sphere an icosphere of level 3 (its vertices on the sphere).
/// A plane: a square of side `plane_side_m` through the origin, normal to geometry.normal, centred
/// on the projection of `plane_centre` (geometry frame) onto it.
TriangleMesh PrimitiveMesh(const SdfGeometry& geometry, double plane_side_m = 0.0,
                           const Vec3& plane_centre = Vec3::Zero());

/// What WriteImportedWorld did.
struct SdfWriteReport {
  WorldFile world;                 // as written
  std::vector<std::string> files;  // mesh files written, relative to the world file
};

/// Writes `out_yaml` and, in a folder named after its stem beside it, every mesh the world uses:
/// mesh files are copied (with an OBJ's material library when it is there), meshes with a
/// non-uniform or mirroring scale and meshed primitives are written as binary PLY; planes are
/// squares covering the other geometry's bounding box (its diagonal plus 2 m, centred on it). Every mesh is
/// loaded first (a mesh that fails to load throws InputError naming it before anything is
/// written); the world file is written last, atomically. `start` is the vehicle start (null: the
/// centre of the bounds, which the user must then check with world-info); the bounds
/// are the composed meshes' bounding box, planes left out. `header` is written as a comment block at the top.
SdfWriteReport WriteImportedWorld(const SdfWorld& world, const std::string& out_yaml, const Pose* start,
                                  const std::string& header);

}  // namespace cb::world
