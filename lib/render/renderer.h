// Off-screen snapshots of a mission at the times of outputs.snapshots_s: the map and the trajectory
// drawn as in the REF paper's figures of REF against mbplanner in the cave. OSMesa with Mesa's
// llvmpipe rasteriser: no display, no GPU, and the same build renders the same pixels for the same
// input. Drawn: the cave mesh (grey, shaded by face normal), occupied voxels of the map coloured by
// height, frontier points, the trajectory coloured by time, start and current position; from above
// with the ceiling cut away (orthographic) or in a three-quarter perspective.
//
// This is not a viewer: no window, no text or legends, no anti-aliasing. A Renderer owns one
// OSMesa context and must be used from one thread at a time.
#pragma once

#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "core/geometry.h"
#include "render/camera.h"
#include "render/image.h"
#include "render/render_options.h"
#include "world/mesh.h"
#include "world/world.h"

namespace octomap {
class OcTree;
}

namespace cb::render {

/// An occupied voxel: centre and edge length (pruned octree leaves are larger than the resolution).
struct Voxel {
  Vec3 centre;
  double size_m;
};

/// Occupied leaves of an octree, in the tree's iteration order (deterministic for a tree).
std::vector<Voxel> OccupiedVoxels(const octomap::OcTree& tree);

/// What changes from one snapshot to the next (the mesh is uploaded once, see Renderer::SetWorld).
struct Scene {
  std::vector<Vec3> trajectory;  // positions flown (m, world frame), oldest first
  std::vector<double> times_s;   // same length as trajectory (or empty: coloured by index)
  std::vector<Voxel> occupied;   // occupied map voxels
  std::vector<Vec3> frontiers;   // frontier points (m)
  bool has_start = false;        // mark `start` (else the trajectory's first point is the start)
  Vec3 start = Vec3::Zero();
  /// Clip height (m); NaN: the trajectory's highest point (or the start) + ceiling_margin_m.
  double cut_z_m = std::numeric_limits<double>::quiet_NaN();
  /// Time at the end of the colour ramp (s); NaN: the last entry of times_s. Two runs drawn side
  /// by side share it so that equal colours mean equal times.
  double colour_end_s = std::numeric_limits<double>::quiet_NaN();
};

/// The height everything above is cut away at, for a scene under given options (+inf when the
/// options do not cut).
double CutHeight(const Scene& scene, const RenderOptions& options);

class Renderer {
 public:
  /// Creates the OSMesa context (RGBA, 24-bit depth, compatibility profile). Throws
  /// std::runtime_error when OSMesa cannot create one.
  Renderer();
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// Uploads the world's mesh (once; a cave mesh of a few hundred thousand triangles takes
  /// megabytes of vertex buffer) and keeps its bounds for the cameras. Calling it again replaces
  /// the mesh.
  void SetWorld(const world::World& world);
  void SetMesh(const world::TriangleMesh& mesh, const Aabb& bounds);

  /// Renders one view of the scene at options.width_px x options.height_px.
  Image Render(const Scene& scene, View view, const RenderOptions& options);

  /// Renders options.view: one view, or "both" (top | perspective, side by side).
  Image RenderViews(const Scene& scene, const RenderOptions& options);

  /// A snapshot during a run: the map's occupied voxels (map may be null), the trajectory so far,
  /// the current frontiers; writes options.view to png_path. The world must have been set.
  void Snapshot(const octomap::OcTree* map, const std::vector<Vec3>& trajectory, const std::vector<double>& times_s,
                const std::vector<Vec3>& frontiers, const RenderOptions& options, const std::string& png_path);

  /// The camera of the last Render() call (its matrices are those loaded into OpenGL).
  const Camera& last_camera() const { return last_camera_; }
  const Aabb& bounds() const { return bounds_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  Aabb bounds_ = Aabb::Empty();
  bool has_start_ = false;  // SetWorld keeps the world's start for Snapshot's marker
  Vec3 start_ = Vec3::Zero();
  Camera last_camera_;
};

/// One-shot snapshot: creates a Renderer, uploads the world's mesh and writes options.view to
/// png_path. For repeated snapshots keep a Renderer instead (the upload is the expensive part).
void RenderSnapshot(const world::World& world, const octomap::OcTree* map, const std::vector<Vec3>& trajectory,
                    const std::vector<double>& times_s, const std::vector<Vec3>& frontiers,
                    const RenderOptions& options, const std::string& png_path);

}  // namespace cb::render
