#include "render/camera.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace cb::render {

View ParseView(const std::string& name) {
  if (name == "top") return View::kTop;
  if (name == "perspective") return View::kPerspective;
  throw InputError("", "view", "expected top or perspective (got " + name + ")");
}

const char* ViewName(View view) { return view == View::kTop ? "top" : "perspective"; }

bool Camera::Project(const Vec3& p_world, Eigen::Vector2d* pixel) const {
  const Eigen::Vector4d clip = projection * view * p_world.homogeneous();
  if (!(clip.w() > 0)) return false;
  const Eigen::Vector3d ndc = clip.head<3>() / clip.w();
  if ((ndc.array().abs() > 1.0).any()) return false;
  // OpenGL's viewport transform puts ndc y = -1 at the bottom row; images count rows from the top.
  *pixel = {(ndc.x() + 1.0) * 0.5 * width_px, (1.0 - ndc.y()) * 0.5 * height_px};
  return true;
}

namespace {

Eigen::Matrix4d LookAt(const Vec3& eye, const Vec3& target, const Vec3& up) {
  const Vec3 f = (target - eye).normalized();
  const Vec3 s = f.cross(up).normalized();
  const Vec3 u = s.cross(f);
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<1, 3>(0, 0) = s.transpose();
  m.block<1, 3>(1, 0) = u.transpose();
  m.block<1, 3>(2, 0) = -f.transpose();
  m(0, 3) = -s.dot(eye);
  m(1, 3) = -u.dot(eye);
  m(2, 3) = f.dot(eye);
  return m;
}

Eigen::Matrix4d Ortho(double l, double r, double b, double t, double n, double f) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m(0, 0) = 2.0 / (r - l);
  m(1, 1) = 2.0 / (t - b);
  m(2, 2) = -2.0 / (f - n);
  m(0, 3) = -(r + l) / (r - l);
  m(1, 3) = -(t + b) / (t - b);
  m(2, 3) = -(f + n) / (f - n);
  return m;
}

Eigen::Matrix4d Perspective(double fovy_rad, double aspect, double n, double f) {
  const double c = 1.0 / std::tan(fovy_rad / 2.0);
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  m(0, 0) = c / aspect;
  m(1, 1) = c;
  m(2, 2) = (f + n) / (n - f);
  m(2, 3) = 2.0 * f * n / (n - f);
  m(3, 2) = -1.0;
  return m;
}

}  // namespace

Camera TopCamera(const Aabb& bounds, int width_px, int height_px) {
  Camera cam;
  cam.width_px = width_px;
  cam.height_px = height_px;
  const Vec3 c = 0.5 * (bounds.min + bounds.max);
  const Vec3 size = bounds.Size().cwiseMax(1e-3);
  const double top = bounds.max.z() + 1.0;
  cam.view = LookAt(Vec3(c.x(), c.y(), top), Vec3(c.x(), c.y(), c.z()), Vec3::UnitY());
  // Equal metres per pixel on both axes: fit the tighter one, pad the other.
  const double aspect = static_cast<double>(width_px) / height_px;
  double half_w = 0.5 * size.x() * 1.03, half_h = 0.5 * size.y() * 1.03;
  if (half_w / half_h > aspect)
    half_h = half_w / aspect;
  else
    half_w = half_h * aspect;
  cam.projection = Ortho(-half_w, half_w, -half_h, half_h, 0.01, size.z() + 2.0);
  return cam;
}

Camera PerspectiveCamera(const Aabb& bounds, int width_px, int height_px, double azimuth_deg, double elevation_deg,
                         double fov_deg) {
  Camera cam;
  cam.width_px = width_px;
  cam.height_px = height_px;
  const Vec3 c = 0.5 * (bounds.min + bounds.max);
  const double aspect = static_cast<double>(width_px) / height_px;
  const double tan_v = std::tan(DegToRad(fov_deg) / 2.0), tan_h = tan_v * aspect;
  const double az = DegToRad(azimuth_deg), el = DegToRad(elevation_deg);
  const Vec3 dir(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  // Camera axes for this direction; the distance is the smallest at which all eight corners of
  // the bounds are inside both fields of view (plus a 4 % margin).
  const Eigen::Matrix4d axes = LookAt(c + dir, c, Vec3::UnitZ());
  double dist = 0.0, near_extent = 0.0, far_extent = 0.0;
  for (int k = 0; k < 8; ++k) {
    const Vec3 corner((k & 1) ? bounds.max.x() : bounds.min.x(), (k & 2) ? bounds.max.y() : bounds.min.y(),
                      (k & 4) ? bounds.max.z() : bounds.min.z());
    const Vec3 q = axes.block<3, 3>(0, 0) * (corner - c);  // camera-frame offset from the centre
    // Depth of the corner in front of an eye at distance d along dir is d - q.z().
    dist = std::max({dist, std::abs(q.x()) / tan_h + q.z(), std::abs(q.y()) / tan_v + q.z()});
    near_extent = std::max(near_extent, q.z());
    far_extent = std::max(far_extent, -q.z());
  }
  dist = std::max(dist * 1.04, 1e-3);
  cam.view = LookAt(c + dist * dir, c, Vec3::UnitZ());
  cam.projection =
      Perspective(2.0 * std::atan(tan_v), aspect, std::max(dist - near_extent - 1.0, 0.05), dist + far_extent + 1.0);
  return cam;
}

}  // namespace cb::render
