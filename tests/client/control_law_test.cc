// The control laws against the simulator's physics (sim/world.h stepped
// directly): from every starting heading the robot reaches its target, and
// the paper's law as printed turns a counter-clockwise robot away.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "client/control_law.h"
#include "client/law_trial.h"
#include "sim_adapter/sim/world.h"

namespace valet::car {
namespace {

constexpr double kPi = std::numbers::pi;

// Drives one robot from `start` toward `target` with `law` for up to
// `limit_s`; returns the closest distance reached and the time it took to
// get within `within`.
struct Approach {
  double closest = 1e9;
  double time_within_s = -1;
};

Approach DriveToPoint(const ControlLaw& law, Eigen::Vector2d start, double heading_rad,
                      Eigen::Vector2d target, double within, double limit_s = 30) {
  auto world = sim::World::Create({}, {sim::Pose2{{start.x(), start.y()}, heading_rad}});
  EXPECT_TRUE(world.ok());
  Approach a;
  for (double t = 0; t < limit_s; t += 0.1) {
    const sim::Pose2 p = world->robot(0).pose;
    const Eigen::Vector2d at(p.position.x, p.position.y);
    const double d = (target - at).norm();
    a.closest = std::min(a.closest, d);
    if (d <= within) {
      a.time_within_s = t;
      return a;
    }
    const WheelSpeeds w = law.Step(at, p.angle_rad, Steer{target, true});
    EXPECT_TRUE(world->Command({0, w.left_per_s, w.right_per_s, {}}).ok());
    world->Step(0.1);
  }
  return a;
}

class EveryHeading : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryHeading, ReachesTargetFromEveryHeadingEvery30Degrees) {
  auto law = MakeControlLaw(GetParam(), 10, 20);
  ASSERT_TRUE(law.ok()) << law.status().ToString();
  const Eigen::Vector2d start(50, 50);
  // Targets in four directions, so "left of" and "behind" both occur.
  for (const Eigen::Vector2d& target : {Eigen::Vector2d(75, 50), Eigen::Vector2d(50, 75),
                                       Eigen::Vector2d(30, 35), Eigen::Vector2d(65, 30)}) {
    for (int k = 0; k < 12; ++k) {
      const double heading = k * kPi / 6;
      const Approach a = DriveToPoint(**law, start, heading, target, 1.0);
      // 25 units at 10/s, plus at most a half turn: well within 6 s.
      EXPECT_GE(a.time_within_s, 0) << GetParam() << " from heading " << k * 30 << "° to ("
                                    << target.x() << ", " << target.y()
                                    << ") got no closer than " << a.closest;
      EXPECT_LT(a.time_within_s, 6.0) << GetParam() << " heading " << k * 30;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Laws, EveryHeading, ::testing::Values("paper", "heading"));

TEST(PaperLaw, AsPrintedTurnsAwayFromTheTargetWithCcwAngles) {
  auto printed = PaperLaw::Create({.speed_per_s = 10, .max_wheel_speed_per_s = 20,
                                   .sign = AngleSign::kAsPrinted});
  auto fixed = PaperLaw::Create({.speed_per_s = 10, .max_wheel_speed_per_s = 20,
                                 .sign = AngleSign::kFixedForCcw});
  ASSERT_TRUE(printed.ok() && fixed.ok());
  // Target straight ahead-left (bearing 90°), robot facing 30°: |δ| = 60°.
  const Eigen::Vector2d start(50, 50), target(50, 80);
  for (const auto* law : {&*printed, &*fixed}) {
    auto world = sim::World::Create({}, {sim::Pose2{{50, 50}, kPi / 6}});
    ASSERT_TRUE(world.ok());
    for (int i = 0; i < 3; ++i) {
      const sim::Pose2 p = world->robot(0).pose;
      const WheelSpeeds w = law->Step({p.position.x, p.position.y}, p.angle_rad, {target, true});
      ASSERT_TRUE(world->Command({0, w.left_per_s, w.right_per_s, {}}).ok());
      world->Step(0.1);
    }
    const sim::Pose2 p = world->robot(0).pose;
    const double bearing = std::atan2(target.y() - p.position.y, target.x() - p.position.x);
    const double off = std::abs(WrapAngle(bearing - p.angle_rad));
    if (law == &*printed) {
      EXPECT_GT(off, kPi / 3) << "as printed, the law should have turned away (|δ| grew)";
    } else {
      EXPECT_LT(off, kPi / 3) << "fixed, the law should have turned toward the target";
    }
  }
  (void)start;
}

TEST(HeadingLaw, TurnsInPlaceWhenFarOffAndNeverReverses) {
  auto law = HeadingLaw::Create({});
  ASSERT_TRUE(law.ok());
  // Target behind: no forward or backward motion, only a turn.
  const WheelSpeeds behind = law->Step({50, 50}, 0, {{30, 50}, true});
  EXPECT_NEAR(behind.left_per_s + behind.right_per_s, 0, 1e-9);
  EXPECT_GT(std::abs(behind.right_per_s - behind.left_per_s), 1);
  // Target ahead: straight at cruise speed.
  const WheelSpeeds ahead = law->Step({50, 50}, 0, {{80, 50}, true});
  EXPECT_NEAR(ahead.left_per_s, 10, 1e-9);
  EXPECT_NEAR(ahead.right_per_s, 10, 1e-9);
  // Slows near a target it stops at, not near one it drives through.
  const WheelSpeeds near_stop = law->Step({50, 50}, 0, {{51.5, 50}, true});
  const WheelSpeeds near_pass = law->Step({50, 50}, 0, {{51.5, 50}, false});
  EXPECT_LT(near_stop.left_per_s, 10);
  EXPECT_NEAR(near_pass.left_per_s, 10, 1e-9);
  for (int k = 0; k < 36; ++k) {
    const WheelSpeeds w = law->Step({50, 50}, k * kPi / 18, {{70, 60}, true});
    EXPECT_GE(w.left_per_s + w.right_per_s, -1e-9) << "heading " << k * 10;
    EXPECT_LE(std::max(std::abs(w.left_per_s), std::abs(w.right_per_s)), 20 + 1e-9);
  }
}

TEST(ControlLaw, GainsAreCheckedAtConstruction) {
  EXPECT_FALSE(PaperLaw::Create({.speed_per_s = 0}).ok());
  EXPECT_FALSE(PaperLaw::Create({.speed_per_s = 10, .max_wheel_speed_per_s = -1}).ok());
  EXPECT_FALSE(HeadingLaw::Create({.cruise_speed_per_s = std::nan("")}).ok());
  HeadingGains g;
  g.turn_in_place_above_rad = 4;
  auto bad = HeadingLaw::Create(g);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("turn_in_place_above_rad"), std::string::npos);
  g = {};
  g.min_speed_fraction = 1.5;
  EXPECT_FALSE(HeadingLaw::Create(g).ok());
  auto unknown = MakeControlLaw("pid", 10, 20);
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.status().message().find("heading"), std::string::npos);
}

TEST(WrapAngle, MapsIntoMinusPiToPi) {
  EXPECT_NEAR(WrapAngle(3 * kPi / 2), -kPi / 2, 1e-12);
  EXPECT_NEAR(WrapAngle(-3 * kPi / 2), kPi / 2, 1e-12);
  EXPECT_NEAR(WrapAngle(-kPi), kPi, 1e-12);
  EXPECT_NEAR(WrapAngle(0.25), 0.25, 1e-12);
}

class SeedRoute : public ::testing::TestWithParam<std::string> {};

// Navigator and law together on the physics: a leaf-to-leaf route across
// two intersections, from every heading; each vertex is released after it
// was arrived at, and in path order.
TEST_P(SeedRoute, FollowsRouteAcrossTwoIntersectionsFromEveryHeading) {
  auto law = MakeControlLaw(GetParam(), 10, 20);
  ASSERT_TRUE(law.ok());
  const LotMap lot = Seed16Map();
  const std::vector<VertexId> route = {5, 6, 10, 9};
  for (int k = 0; k < 12; ++k) {
    const TrialResult r = RunTrial(**law, lot, route, k * kPi / 6, 60);
    ASSERT_TRUE(r.reached) << GetParam() << " heading " << k * 30;
    EXPECT_LT(r.final_error, lot.policy.vertex_radius);
    EXPECT_EQ(r.reentries, 0) << GetParam() << " heading " << k * 30
                              << ": the robot crossed back into a vertex it had released";
    std::vector<NavEvent> expected = {{NavEvent::Kind::kDeparted, 5},
                                      {NavEvent::Kind::kArrived, 6},
                                      {NavEvent::Kind::kDeparted, 6},
                                      {NavEvent::Kind::kArrived, 10},
                                      {NavEvent::Kind::kDeparted, 10},
                                      {NavEvent::Kind::kArrived, 9},
                                      {NavEvent::Kind::kGrantDone, 9}};
    EXPECT_EQ(r.events, expected) << GetParam() << " heading " << k * 30;
  }
}

// The paper's law backs up while turning at 6 toward 5 (its target is
// behind): it must not poke out of 6's radius, release 6, and cross back in.
TEST_P(SeedRoute, NeverCrossesBackIntoAReleasedVertex) {
  auto law = MakeControlLaw(GetParam(), 10, 20);
  ASSERT_TRUE(law.ok());
  const LotMap lot = Seed16Map();
  for (const std::vector<VertexId>& route :
       {std::vector<VertexId>{1, 6, 5}, std::vector<VertexId>{2, 6, 7, 3}}) {
    for (int k = 0; k < 12; ++k) {
      const TrialResult r = RunTrial(**law, lot, route, k * kPi / 6, 60);
      ASSERT_TRUE(r.reached);
      EXPECT_EQ(r.reentries, 0) << GetParam() << " route from " << route.front() << " heading "
                                << k * 30;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Laws, SeedRoute, ::testing::Values("paper", "heading"));

}  // namespace
}  // namespace valet::car
