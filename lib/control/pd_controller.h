// The `pd` controller: a cascaded position controller, simple and robust, that the first mission
// loop flies with and that serves as the NMPC's baseline. A carrot rides the path lookahead_m ahead
// of the vehicle's projection on it; the desired velocity is position_gain × (carrot − p), capped
// at the speed limit (this is where the speed limit is enforced); the desired acceleration is
// velocity_gain × (v_des − v) plus drag compensation, capped; the thrust vector a_des + g·e_z is
// inverted into mass-normalised thrust and roll/pitch references in the yaw frame (divided by the
// attitude gains K), with thrust corrected for the current tilt so altitude holds while the
// attitude lags. Obstacles are ignored: it follows the planner's (already safe) path. Not the
// paper's controller — that is the NMPC (nmpc.h).
#pragma once

#include "control/controller.h"

namespace cb::control {

class PdController : public Controller {
 public:
  PdController(const ControllerOptions& options, const vehicle::VehicleOptions& vehicle);
  std::string name() const override { return "pd"; }

 protected:
  vehicle::Command DoCompute(const vehicle::State& state, const Reference& reference,
                             const std::vector<Vec3>& obstacles, double t_s) override;

 private:
  ControllerOptions options_;
};

/// Inverts a desired world-frame acceleration (m/s², gravity not included) at heading yaw into a
/// command (thrust, roll and pitch references; yaw rate left 0), using the tilt the vehicle has
/// now (roll, pitch) for the thrust so the vertical component is right while the attitude lags.
vehicle::Command InvertAcceleration(const vehicle::VehicleOptions& vehicle, const Vec3& accel_mps2, double yaw,
                                    double roll, double pitch);

}  // namespace cb::control
