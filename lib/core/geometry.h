// Geometry vocabulary shared by every module: Eigen vector types and a 6-DoF pose with
// roll-pitch-yaw (ZYX, intrinsic yaw then pitch then roll, as ROS and Gazebo use). Frames are
// carried in names (T_world_body maps body coordinates to world coordinates).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <limits>

namespace cb {

using Vec3 = Eigen::Vector3d;
using Vec3f = Eigen::Vector3f;
using Vec3i = Eigen::Vector3i;
using Mat3 = Eigen::Matrix3d;
using Iso3 = Eigen::Isometry3d;

constexpr double kPi = 3.14159265358979323846;
constexpr double kGravity = 9.81;  // m/s^2

inline double DegToRad(double deg) { return deg * kPi / 180.0; }
inline double RadToDeg(double rad) { return rad * 180.0 / kPi; }

/// Wraps an angle to [-pi, pi).
inline double WrapAngle(double a) {
  a = std::fmod(a + kPi, 2.0 * kPi);
  if (a < 0) a += 2.0 * kPi;
  return a - kPi;
}

/// R = Rz(yaw) * Ry(pitch) * Rx(roll).
inline Mat3 RotationRPY(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
          Eigen::AngleAxisd(roll, Vec3::UnitX()))
      .toRotationMatrix();
}

/// A pose as written in world and scenario files: position (m) and roll, pitch, yaw (rad).
struct Pose {
  double x = 0, y = 0, z = 0;
  double roll = 0, pitch = 0, yaw = 0;

  Vec3 position() const { return {x, y, z}; }
  Iso3 ToIsometry() const {
    Iso3 T = Iso3::Identity();
    T.linear() = RotationRPY(roll, pitch, yaw);
    T.translation() = position();
    return T;
  }

  template <class V>
  void Visit(V& v) {
    v("x", x, "position x (m)");
    v("y", y, "position y (m)");
    v("z", z, "position z (m)");
    v("roll", roll, "roll (rad)");
    v("pitch", pitch, "pitch (rad)");
    v("yaw", yaw, "yaw (rad)");
  }
};

/// An axis-aligned box.
struct Aabb {
  Vec3 min = Vec3::Constant(0.0);
  Vec3 max = Vec3::Constant(0.0);

  bool Contains(const Vec3& p) const { return (p.array() >= min.array()).all() && (p.array() <= max.array()).all(); }
  Vec3 Size() const { return max - min; }
  double Volume() const {
    const Vec3 s = Size().cwiseMax(0.0);
    return s.x() * s.y() * s.z();
  }
  void Extend(const Vec3& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  static Aabb Empty() {
    return {Vec3::Constant(std::numeric_limits<double>::infinity()),
            Vec3::Constant(-std::numeric_limits<double>::infinity())};
  }
  bool IsEmpty() const { return (max.array() < min.array()).any(); }

  template <class V>
  void Visit(V& v) {
    v("min", min, "lower corner [x, y, z] (m)");
    v("max", max, "upper corner [x, y, z] (m)");
  }
};

}  // namespace cb
