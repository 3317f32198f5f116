// World files (scenario key `world:`): a YAML file composing one or more
// mesh instances with poses into one cave, as Gazebo tile worlds (the SubT tiles) do, plus the start
// pose of the vehicle and the exploration bounds:
//
//   name: paper_cave
//   meshes:
//     - {file: paper_cave.ply, scale: 1.0, up_axis: z, pose: {x: 0, y: 0, z: 0, roll: 0, pitch: 0, yaw: 0}}
//   start: {x: 5, y: 10, z: 4, yaw: 0}
//   bounds: {min: [0, 0, 0], max: [150, 100, 30]}   # optional: the meshes' bounding box if absent
//
// Mesh paths are relative to the world file's directory. This is not a simulator description: no
// lights, physics or models; only geometry, start and bounds.
#pragma once

#include <string>
#include <vector>

#include "core/geometry.h"
#include "core/options.h"
#include "world/mesh.h"
#include "world/mesh_io.h"

namespace cb::world {

/// One entry of `meshes:`: a mesh file placed in the world by a pose (T_world_mesh).
struct MeshInstance {
  std::string file;      // relative to the world file's directory (or absolute)
  MeshLoadOptions load;  // scale, up_axis (flattened into the entry, see Visit)
  Pose pose;             // T_world_mesh, applied after scale and up-axis conversion

  template <class V>
  void Visit(V& v) {
    v("file", file, "mesh file (OBJ, PLY, STL, DAE), relative to the world file");
    load.Visit(v);
    v("pose", pose, "T_world_mesh: x, y, z (m), roll, pitch, yaw (rad)");
  }
};

/// The default of `min_gap_m`: a crack narrower than 0.3 m admits no MAV, and the seams where
/// imported tiles meet (the LTU cave's) open narrower gaps onto the rock around the tiles, which a
/// 0.3 m flood would otherwise fill.
inline constexpr double kDefaultMinGapM = 0.3;

/// The world file as written (its schema).
struct WorldFile {
  std::string name;                    // defaults to the file's stem when empty
  std::vector<MeshInstance> meshes;    // at least one
  Pose start;                          // vehicle start, world frame
  Aabb bounds;                         // exploration bounds; derived from the meshes when absent
                                       // (they close an open mesh, and missions stay inside them)
  double min_gap_m = kDefaultMinGapM;  // see World::min_gap_m

  template <class V>
  void Visit(V& v) {
    v("name", name, "world name (the file stem by default)");
    v("meshes", meshes, "mesh instances composing the world", Check::NonEmpty());
    v("start", start, "vehicle start pose: x, y, z (m), roll, pitch, yaw (rad)");
    v("bounds", bounds, "exploration bounds {min: [x,y,z], max: [x,y,z]} (m); meshes' box if absent");
    v("min_gap_m", min_gap_m,
      "the ground truth's flood threads no gap narrower than this and than a voxel (m): cracks and tile "
      "seams no MAV flies through",
      Check::Range(0.0, 10.0));
  }
};

/// A loaded world: every mesh instance transformed and merged into one mesh (world frame, m, Z up).
struct World {
  std::string name;
  std::string file;  // the world YAML it was loaded from
  TriangleMesh mesh;
  Pose start;
  Aabb bounds;
  /// The ground truth's flood (ground_truth.h) threads no gap narrower than both this and one voxel.
  double min_gap_m = kDefaultMinGapM;
};

/// Largest coordinate magnitude (m) a world's bounds may reach: beyond it single-precision rays
/// (Embree) lose centimetres and no cave is that large.
inline constexpr double kMaxWorldCoordinateM = 1e6;

/// The exploration bounds of a world file, checked as LoadWorld checks them (given bounds are read
/// without loading the meshes; derived ones load them). InputError naming the file and key.
Aabb ReadWorldBounds(const std::string& world_yaml_path);

/// Loads and validates a world file. Throws InputError naming the file and the dotted key on an
/// unknown key, a wrong type, an empty `meshes`, a missing or malformed mesh file, empty or inverted
/// bounds, or a start outside the bounds.
World LoadWorld(const std::string& world_yaml_path);

/// Writes a world file (used by `cavebench worldgen` and `import-sdf`), atomically. A non-empty
/// `header` is written first as comment lines ("# " prepended to each of its lines).
void SaveWorldFile(const WorldFile& world, const std::string& path, const std::string& header = "");

}  // namespace cb::world
