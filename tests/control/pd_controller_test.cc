#include "control/pd_controller.h"

#include <gtest/gtest.h>

#include "closed_loop.h"

namespace cb::control {
namespace {

using testing::Fly;
using testing::Overshoot;

ControllerOptions Pd() {
  ControllerOptions o;
  o.name = "pd";
  return o;
}

TEST(PdController, ReachesGoalInFreeSpaceWithSmallOvershoot) {
  vehicle::VehicleOptions vo;
  auto c = MakeController(Pd(), vo);
  vehicle::State s;
  s.p = Vec3(0, 0, 1);
  const Vec3 goal(10, 0, 2);
  Reference ref;
  ref.path = {s.p, goal};
  const auto f = Fly(*c, vo, s, ref, {}, 25.0);
  EXPECT_LT((f.states.back().p - goal).norm(), 0.1);
  EXPECT_LT(f.states.back().v.norm(), 0.05);
  EXPECT_LT(Overshoot(f, s.p, goal), 0.15);
  EXPECT_LE(f.max_speed, vo.max_speed_mps * 1.05);
  EXPECT_EQ(c->fallbacks(), 0);
}

TEST(PdController, HoldsHover) {
  vehicle::VehicleOptions vo;
  auto c = MakeController(Pd(), vo);
  vehicle::State s;
  s.p = Vec3(2, 3, 1.5);
  Reference ref;
  ref.path = {s.p};
  const auto f = Fly(*c, vo, s, ref, {}, 10.0);
  for (const auto& st : f.states) ASSERT_LT((st.p - s.p).norm(), 1e-6);
  // An empty path holds where it became empty.
  Reference none;
  const auto g = Fly(*c, vo, s, none, {}, 5.0);
  EXPECT_LT((g.states.back().p - s.p).norm(), 1e-6);
}

TEST(PdController, FollowsAnLShapedPathAndTurnsTowardTravel) {
  vehicle::VehicleOptions vo;
  auto c = MakeController(Pd(), vo);
  vehicle::State s;
  s.p = Vec3(0, 0, 1);
  Reference ref;
  ref.path = {Vec3(0, 0, 1), Vec3(6, 0, 1), Vec3(6, 6, 1)};
  const auto f = Fly(*c, vo, s, ref, {}, 30.0);
  EXPECT_LT((f.states.back().p - Vec3(6, 6, 1)).norm(), 0.1);
  // Deviation from the path (distance to the polyline) stays below 0.5 m, corner included (the
  // carrot cuts the corner and the attitude lag carries the vehicle past it a little).
  for (const auto& st : f.states) {
    const double d = std::min(std::hypot(st.p.y(), st.p.z() - 1) + std::max(0.0, st.p.x() - 6),
                              std::hypot(st.p.x() - 6, st.p.z() - 1) + std::max(0.0, -st.p.y()));
    ASSERT_LT(d, 0.5) << st.p.transpose();
  }
  // On the second leg (past y = 4) the heading points along it (+y); it is then frozen near the
  // goal (no direction of travel), so it stays there. Yaw rate within the limit all along.
  for (const auto& st : f.states)
    if (st.p.y() > 4.0) {
      ASSERT_NEAR(WrapAngle(st.yaw - kPi / 2), 0.0, 0.2) << st.p.transpose();
    }
  for (const auto& cmd : f.commands) ASSERT_LE(std::abs(cmd.yaw_rate_ref_rad_s), vo.max_yaw_rate_rad_s);
}

TEST(PdController, NonFiniteStateFallsBackToHover) {
  vehicle::VehicleOptions vo;
  auto c = MakeController(Pd(), vo);
  vehicle::State s;
  s.p = Vec3(std::nan(""), 0, 0);
  Reference ref;
  ref.path = {Vec3(1, 0, 0)};
  const auto cmd = c->Compute(s, ref, {}, 0.0);
  EXPECT_EQ(cmd.thrust_mps2, kGravity);
  EXPECT_EQ(c->fallbacks(), 1);
}

TEST(PdController, EffortAccumulatesOnlyWhenMoving) {
  vehicle::VehicleOptions vo;
  auto c = MakeController(Pd(), vo);
  vehicle::State s;
  s.p = Vec3(0, 0, 1);
  Reference ref;
  ref.path = {s.p};
  Fly(*c, vo, s, ref, {}, 5.0);
  EXPECT_EQ(c->actuation_effort(), 0.0);
  EXPECT_EQ(c->yaw_effort(), 0.0);
  ref.path = {s.p, Vec3(0, 5, 1)};
  Fly(*c, vo, s, ref, {}, 5.0);
  EXPECT_GT(c->actuation_effort(), 0.0);
  EXPECT_GT(c->yaw_effort(), 0.0);  // turns toward +y
}

}  // namespace
}  // namespace cb::control
