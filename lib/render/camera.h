// The two views of a snapshot as plain camera matrices (OpenGL conventions: right-handed eye frame
// looking down -z, clip space in [-1, 1]^3): an orthographic view from straight above fitted to the
// world's bounds (x to the right, y up the image), and a three-quarter perspective view of the
// bounds' centre. The matrices are what the renderer loads into OpenGL, so Project() tells where a
// world point lands in the image. This is not an interactive camera: no orbiting, no zoom state.
#pragma once

#include <Eigen/Core>
#include <string>

#include "core/geometry.h"

namespace cb::render {

enum class View { kTop, kPerspective };

/// "top" or "perspective"; throws InputError on anything else.
View ParseView(const std::string& name);
const char* ViewName(View view);

struct Camera {
  Eigen::Matrix4d view = Eigen::Matrix4d::Identity();        // T_eye_world
  Eigen::Matrix4d projection = Eigen::Matrix4d::Identity();  // eye -> clip
  int width_px = 0;
  int height_px = 0;

  /// Image position of a world point: column and row from the top-left corner, pixel (i, j)
  /// covering [i, i+1) x [j, j+1). Returns false when the point is outside the view volume.
  bool Project(const Vec3& p_world, Eigen::Vector2d* pixel) const;
};

/// Orthographic, looking down -z from above `bounds`, covering its x-y extent (plus a 3 % margin)
/// at equal scale on both axes; depth spans the bounds' z range.
Camera TopCamera(const Aabb& bounds, int width_px, int height_px);

/// Perspective of the bounds' centre from azimuth `azimuth_deg` (from +x, counter-clockwise) and
/// elevation `elevation_deg` above the horizon, vertical field of view `fov_deg`, at the smallest
/// distance at which the whole box is in view (plus a small margin).
Camera PerspectiveCamera(const Aabb& bounds, int width_px, int height_px, double azimuth_deg, double elevation_deg,
                         double fov_deg);

}  // namespace cb::render
