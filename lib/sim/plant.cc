#include "sim/plant.h"

#include <cmath>

#include "world/embree_scene.h"

namespace cb::sim {

const char* SurfaceKind(const Vec3& normal) {
  const double c45 = std::sqrt(0.5);
  if (normal.z() >= c45) return "floor";
  if (normal.z() <= -c45) return "ceiling";
  return "wall";
}

Plant::Plant(const vehicle::VehicleOptions& vehicle, const vehicle::State& initial, const world::EmbreeScene& scene,
             double stuck_timeout_s, bool push_out)
    : quad_(vehicle, initial),
      scene_(scene),
      radius_m_(vehicle.radius_m),
      push_out_(push_out),
      collision_(scene, vehicle.radius_m),
      clearance_(collision_, kClearanceCapM),
      stuck_timeout_s_(stuck_timeout_s),
      prev_yaw_(initial.yaw),
      last_progress_p_(initial.p) {}

Plant::StepResult Plant::Step(const vehicle::Command& command, double t, double dt) {
  StepResult out;
  const Vec3 before = quad_.state().p;
  quad_.Step(command, dt);
  const vehicle::State& after = quad_.state();
  distance_m_ += (after.p - before).norm();
  yaw_rate_abs_acc_ += std::abs(WrapAngle(after.yaw - prev_yaw_)) / dt;
  ++yaw_rate_samples_;
  prev_yaw_ = after.yaw;
  if (clearance_.Step(after.p)) {
    out.collision = true;
    out.clearance_m = clearance_.Clearance();
    ++collisions_;
    Vec3 rock = after.p;
    scene_.ClosestDistance(after.p, 2.0 * radius_m_, &rock);
    const Vec3 away = after.p - rock;
    // The normal from the rock to the centre; a centre on the surface itself takes the reverse of
    // its velocity (the way it came), failing that up.
    Vec3 normal = away.norm() > 1e-9      ? Vec3(away.normalized())
                  : after.v.norm() > 1e-9 ? Vec3(-after.v.normalized())
                                          : Vec3(0.0, 0.0, 1.0);
    out.contact_began = !in_contact_;
    if (!in_contact_) {
      Contact c;
      c.t_s = t + dt;
      c.p = after.p;
      c.v = after.v;
      c.clearance_m = out.clearance_m;
      c.rock = rock;
      c.normal = normal;
      c.surface = SurfaceKind(normal);
      c.min_clearance_m = out.clearance_m;
      contacts_.push_back(c);
    }
    Contact& c = contacts_.back();
    c.min_clearance_m = std::min(c.min_clearance_m, out.clearance_m);
    c.duration_s += dt;
    in_contact_ = true;
    if (push_out_) PushOut(rock, normal);
  } else {
    in_contact_ = false;
  }
  if ((after.p - last_progress_p_).norm() > kProgressM) {
    last_progress_p_ = after.p;
    last_progress_s_ = t;
  } else if (t - last_progress_s_ > stuck_timeout_s_) {
    out.stuck = true;
  }
  return out;
}

// Moves the centre to a clearance of exactly the radius along the normal at the nearest rock
// point and removes the velocity's component into the surface. Another surface within the radius
// (a corner) is met at the next step's contact.
void Plant::PushOut(const Vec3& rock, const Vec3& normal) {
  vehicle::State s = quad_.state();
  s.p = rock + normal * radius_m_;
  const double into = s.v.dot(normal);
  if (into < 0.0) s.v -= into * normal;
  quad_.set_state(s);
}

double Plant::TakeMeanYawRate() {
  const double mean = yaw_rate_samples_ ? yaw_rate_abs_acc_ / yaw_rate_samples_ : 0.0;
  yaw_rate_abs_acc_ = 0.0;
  yaw_rate_samples_ = 0;
  return mean;
}

}  // namespace cb::sim
