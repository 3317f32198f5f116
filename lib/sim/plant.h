// The plant: the simulated vehicle and what is measured on it at every dynamics step: its
// distance flown, its yaw rate, its clearance to the true rock (through ClearanceMonitor's
// Lipschitz bound, a closest-point query only where the minimum or a collision could change), its
// contacts with the rock, and whether it is stuck (no progress of 0.5 m for mission.stuck_timeout_s).
//
// A contact is a run of consecutive dynamics steps that end with the body closer than its radius
// to the rock; each is recorded once (Contact: where it began, the nearest rock point, the surface
// normal there, floor, ceiling or wall, and how deep and how long it went). When the mission does
// not end at the first contact (mission.stop_on_collision=false), the body is pushed back out of
// the rock at every contact step: moved along the surface normal to a clearance of exactly its
// radius, and the part of its velocity into the surface removed (an inelastic touch). So a run that
// counts contacts never passes through rock; what follows a contact is a flight along the surface.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "core/geometry.h"
#include "vehicle/collision.h"
#include "vehicle/quadrotor.h"

namespace cb::world {
class EmbreeScene;
}

namespace cb::sim {

/// One contact with the rock (see the header).
struct Contact {
  double t_s = 0;              // the end of the first contact step
  Vec3 p = Vec3::Zero();       // the vehicle's centre then (before the push-out)
  Vec3 v = Vec3::Zero();       // its velocity then
  double clearance_m = 0;      // its clearance then
  Vec3 rock = Vec3::Zero();    // the nearest rock point
  Vec3 normal = Vec3::Zero();  // the surface normal there, from the rock towards the vehicle
  std::string surface;         // "floor" (normal within 45 deg of up), "ceiling" (of down) or "wall"
  double min_clearance_m = 0;  // the least clearance over the contact's steps
  double duration_s = 0;       // how long it lasted (steps x dt)
};

/// "floor", "ceiling" or "wall" for a surface normal pointing from the rock to the vehicle.
const char* SurfaceKind(const Vec3& normal);

class Plant {
 public:
  // Logged clearance saturates here (m): beyond it the exact value does not matter to anyone.
  static constexpr double kClearanceCapM = 10.0;
  // Progress is a move of more than this from the last point of progress (m).
  static constexpr double kProgressM = 0.5;

  /// `scene` must outlive the plant.
  /// `push_out`: at a contact, push the body back out of the rock (mission.stop_on_collision=false).
  Plant(const vehicle::VehicleOptions& vehicle, const vehicle::State& initial, const world::EmbreeScene& scene,
        double stuck_timeout_s, bool push_out = false);

  struct StepResult {
    bool collision = false;                                         // the body touches rock after the step
    bool contact_began = false;                                     // and did not after the previous one
    double clearance_m = std::numeric_limits<double>::quiet_NaN();  // at a collision: the exact clearance
    bool stuck = false;                                             // no progress for stuck_timeout_s
  };
  /// One dynamics step of dt from simulated time t.
  StepResult Step(const vehicle::Command& command, double t, double dt);

  const vehicle::State& state() const { return quad_.state(); }
  const vehicle::EffortIntegrals& effort() const { return quad_.effort(); }
  double distance_m() const { return distance_m_; }
  /// Dynamics steps that ended in contact.
  int collisions() const { return collisions_; }
  /// Every contact, in order.
  const std::vector<Contact>& contacts() const { return contacts_; }
  /// The exact clearance at the last step's position (a closest-point query if it is not known).
  double Clearance() { return clearance_.Clearance(); }
  double min_clearance() const { return clearance_.min_clearance(); }
  /// The mean |yaw rate| over the steps since the last call (0 without steps), and a new mean.
  double TakeMeanYawRate();

 private:
  void PushOut(const Vec3& rock, const Vec3& normal);

  vehicle::Quadrotor quad_;
  const world::EmbreeScene& scene_;
  double radius_m_;
  bool push_out_;
  bool in_contact_ = false;
  std::vector<Contact> contacts_;
  vehicle::CollisionChecker collision_;
  vehicle::ClearanceMonitor clearance_;
  double stuck_timeout_s_;
  double distance_m_ = 0.0;
  int collisions_ = 0;
  double yaw_rate_abs_acc_ = 0.0;
  int yaw_rate_samples_ = 0;
  double prev_yaw_;
  double last_progress_s_ = 0.0;
  Vec3 last_progress_p_;
};

}  // namespace cb::sim
