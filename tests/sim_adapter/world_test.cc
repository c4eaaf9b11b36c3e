#include "sim_adapter/sim/world.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "sim_adapter/sim/ray_cast.h"

namespace valet::sim {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kRadius = 3.7;

World MakeWorld(const std::vector<Pose2>& spawn, WorldConfig config = {}) {
  auto w = World::Create(config, spawn);
  EXPECT_TRUE(w.ok()) << w.status().ToString();
  return std::move(w).value();
}

void Drive(World& w, int id, double left, double right) {
  ASSERT_TRUE(w.Command({id, left, right, {}}).ok());
}

void RunTicks(World& w, int ticks) {
  for (int i = 0; i < ticks; ++i) w.Step(0.1);
}

double Distance(const World& w, int a, int b) {
  return Length(w.robot(a).pose.position - w.robot(b).pose.position);
}

TEST(WorldPhysics, StraightLineAtTheCommandedSpeed) {
  World w = MakeWorld({{{20, 50}, 0}});
  Drive(w, 0, 10, 10);
  RunTicks(w, 10);  // 1 s
  EXPECT_NEAR(w.robot(0).pose.position.x, 30, 1e-9);
  EXPECT_NEAR(w.robot(0).pose.position.y, 50, 1e-9);
  EXPECT_NEAR(w.robot(0).pose.angle_rad, 0, 1e-12);
  EXPECT_EQ(w.stats().ticks, 10);
}

TEST(WorldPhysics, HeadingUpDrivesAlongPlusY) {
  World w = MakeWorld({{{50, 20}, kPi / 2}});
  Drive(w, 0, 5, 5);
  RunTicks(w, 20);
  EXPECT_NEAR(w.robot(0).pose.position.x, 50, 1e-9);
  EXPECT_NEAR(w.robot(0).pose.position.y, 30, 1e-9);
}

TEST(WorldPhysics, WheelSpeedsAreClippedToTheMaximum) {
  WorldConfig config;
  config.max_speed = 20;
  World w = MakeWorld({{{10, 50}, 0}}, config);
  Drive(w, 0, 100, 100);
  EXPECT_EQ(w.robot(0).left, 20);
  RunTicks(w, 10);
  EXPECT_NEAR(w.robot(0).pose.position.x, 30, 1e-9);
}

TEST(WorldPhysics, RotationInPlaceKeepsThePosition) {
  World w = MakeWorld({{{50, 50}, 0}});
  Drive(w, 0, -5, 5);  // ω = 10 / 5.3 rad/s, counter-clockwise
  RunTicks(w, 10);
  EXPECT_NEAR(w.robot(0).pose.position.x, 50, 1e-9);
  EXPECT_NEAR(w.robot(0).pose.position.y, 50, 1e-9);
  EXPECT_NEAR(w.robot(0).pose.angle_rad, 10 / 5.3, 1e-9);
  Drive(w, 0, 5, -5);  // back, clockwise, and past zero
  RunTicks(w, 20);
  EXPECT_NEAR(w.robot(0).pose.angle_rad, 2 * kPi - 10 / 5.3, 1e-9);
}

TEST(WorldPhysics, AnArcClosesIntoACircle) {
  World w = MakeWorld({{{50, 40}, 0}});
  Drive(w, 0, 5, 10);  // turns left about a centre v/ω = 7.95 away
  const double omega = 5 / 5.3;
  const double radius = 7.5 / omega;
  // A quarter turn lands at (x0 + R, y0 + R), facing +y.
  const double quarter_s = (kPi / 2) / omega;
  w.Step(quarter_s);
  EXPECT_NEAR(w.robot(0).pose.position.x, 50 + radius, 1e-9);
  EXPECT_NEAR(w.robot(0).pose.position.y, 40 + radius, 1e-9);
  EXPECT_NEAR(w.robot(0).pose.angle_rad, kPi / 2, 1e-9);
}

TEST(WorldPhysics, AWallStopsTheRobotAndCountsOneContact) {
  World w = MakeWorld({{{80, 50}, 0}});
  Drive(w, 0, 20, 20);
  for (int i = 0; i < 30; ++i) {
    w.Step(0.1);
    ASSERT_LE(w.robot(0).pose.position.x, 100 - kRadius) << "tick " << i;
  }
  EXPECT_DOUBLE_EQ(w.robot(0).pose.position.x, 100 - kRadius);
  EXPECT_EQ(w.stats().contacts, 1) << "pressing on for many ticks is one contact";
  Drive(w, 0, -20, -20);  // leave the wall, then hit it again
  RunTicks(w, 5);
  Drive(w, 0, 20, 20);
  RunTicks(w, 10);
  EXPECT_EQ(w.stats().contacts, 2);
}

TEST(WorldPhysics, RobotsNeverLeaveTheArenaInAnyDirection) {
  World w = MakeWorld({{{50, 50}, 0.3}, {{30, 30}, 2.0}, {{70, 60}, 4.0}, {{60, 20}, 5.5}});
  for (int id = 0; id < 4; ++id) Drive(w, id, 20, 20 - 3 * id);
  for (int i = 0; i < 300; ++i) {
    w.Step(0.1);
    for (int id = 0; id < 4; ++id) {
      const Vec2 p = w.robot(id).pose.position;
      ASSERT_GE(p.x, kRadius);
      ASSERT_LE(p.x, 100 - kRadius);
      ASSERT_GE(p.y, kRadius);
      ASSERT_LE(p.y, 100 - kRadius);
    }
  }
}

TEST(WorldPhysics, HeadOnRobotsStopTouchingWithoutOverlap) {
  World w = MakeWorld({{{40, 50}, 0}, {{60, 50}, kPi}});
  Drive(w, 0, 15, 15);
  Drive(w, 1, 15, 15);
  for (int i = 0; i < 30; ++i) {
    w.Step(0.1);
    ASSERT_GE(Distance(w, 0, 1), 2 * kRadius - World::kOverlapTolerance) << "tick " << i;
  }
  EXPECT_NEAR(Distance(w, 0, 1), 2 * kRadius, 1e-3) << "they end up pressed together";
  EXPECT_NEAR(w.robot(0).pose.position.y, 50, 1e-9);
  EXPECT_EQ(w.stats().contacts, 1);
  EXPECT_GE(w.stats().min_distance, 2 * kRadius - World::kOverlapTolerance);
  EXPECT_LE(w.stats().min_distance, 2 * kRadius + 1e-3);
}

TEST(WorldPhysics, ACrowdPushedIntoACornerNeverOverlaps) {
  std::vector<Pose2> spawn;
  for (int i = 0; i < 16; ++i) spawn.push_back({{20.0 + 15 * (i % 4), 20.0 + 15 * (i / 4)}, 0});
  World w = MakeWorld(spawn);
  // Everyone heads for the lower-left corner, at full speed.
  for (int id = 0; id < 16; ++id) {
    const Vec2 p = spawn[static_cast<size_t>(id)].position;
    ASSERT_TRUE(w.Place(id, {p, std::atan2(-p.y, -p.x)}).ok());
    Drive(w, id, 20, 20);
  }
  for (int t = 0; t < 100; ++t) {
    w.Step(0.1);
    for (int a = 0; a < 16; ++a) {
      for (int b = a + 1; b < 16; ++b) {
        ASSERT_GE(Distance(w, a, b), 2 * kRadius - 0.01) << "tick " << t << " robots " << a
                                                         << ", " << b;
      }
    }
  }
  EXPECT_GT(w.stats().contacts, 16);
}

TEST(WorldPhysics, WatchdogStopsARobotWithoutFreshCommands) {
  WorldConfig config;
  config.watchdog_s = 0.5;
  World w = MakeWorld({{{20, 50}, 0}}, config);
  Drive(w, 0, 10, 10);
  RunTicks(w, 4);
  EXPECT_EQ(w.robot(0).left, 10) << "still within the watchdog period";
  RunTicks(w, 1);
  EXPECT_EQ(w.robot(0).left, 0);
  const double stopped_at = w.robot(0).pose.position.x;
  EXPECT_NEAR(stopped_at, 24, 1e-9);
  RunTicks(w, 5);
  EXPECT_EQ(w.robot(0).pose.position.x, stopped_at);
}

TEST(WorldPhysics, NoWatchdogByDefault) {
  World w = MakeWorld({{{20, 50}, 0}});
  Drive(w, 0, 10, 10);
  RunTicks(w, 30);
  EXPECT_NEAR(w.robot(0).pose.position.x, 50, 1e-9);
}

// A disc whose near edge is exactly `gap` along sensor `offset_rad`'s ray.
Vec2 TargetFor(Pose2 robot, double offset_rad, double gap) {
  const Vec2 dir = UnitAt(robot.angle_rad + offset_rad);
  return robot.position + (kRadius + gap + kRadius) * dir;
}

TEST(WorldIr, EachSensorSeesARobotOnItsOwnRay) {
  const double offsets[4] = {45 * kPi / 180, 18 * kPi / 180, -18 * kPi / 180, -45 * kPi / 180};
  for (double heading : {0.0, 1.0, 4.0}) {
    for (int s = 0; s < 4; ++s) {
      const Pose2 me{{50, 50}, heading};
      World w = MakeWorld({me, {TargetFor(me, offsets[s], 5), 0}});
      const dss::IrReadings ir = w.Ir(0);
      for (int k = 0; k < 4; ++k) {
        EXPECT_NEAR(ir[static_cast<size_t>(k)], k == s ? 5.0 : 12.0, 1e-9)
            << "heading " << heading << ", target on sensor " << s << ", reading " << k;
      }
    }
  }
}

TEST(WorldIr, SensorsAreOrderedLeftToRight) {
  // Heading +x, so "left" is +y: a robot up-right is seen by ir_fl only.
  World w = MakeWorld({{{50, 50}, 0}, {{58.2, 58.2}, 0}});
  const auto ir = w.Ir(0);
  EXPECT_LT(ir[dss::kFrontLeft], 12);
  EXPECT_EQ(ir[dss::kFrontRight], 12);
}

TEST(WorldIr, WallsAreSeenAtTheirDistanceAlongTheRay) {
  // Facing +y, 10 below the top wall: ir_fl looks at 135°, ir_ffl at 108°.
  World w = MakeWorld({{{50, 90}, kPi / 2}});
  const auto ir = w.Ir(0);
  auto expected = [](double ray_rad) {
    const double rim_y = 90 + kRadius * std::sin(ray_rad);
    return (100 - rim_y) / std::sin(ray_rad);
  };
  EXPECT_NEAR(ir[dss::kFrontLeft], expected(kPi / 2 + kPi / 4), 1e-9);
  EXPECT_NEAR(ir[dss::kFrontFrontLeft], expected(kPi / 2 + 18 * kPi / 180), 1e-9);
  EXPECT_NEAR(ir[dss::kFrontFrontRight], expected(kPi / 2 - 18 * kPi / 180), 1e-9);
  EXPECT_NEAR(ir[dss::kFrontRight], expected(kPi / 4), 1e-9);
}

TEST(WorldIr, NothingInRangeReadsTwelveAndTouchingReadsZero) {
  // Overlapping by 1 (before contacts are resolved): the ±18° rim points
  // lie inside the other robot.
  World w = MakeWorld({{{50, 50}, 0}, {{50 + 2 * kRadius - 1, 50}, 0}});
  const auto ir = w.Ir(0);
  EXPECT_EQ(ir[dss::kFrontFrontLeft], 0);
  EXPECT_EQ(ir[dss::kFrontFrontRight], 0);
  EXPECT_GT(ir[dss::kFrontLeft], 0);
  World alone = MakeWorld({{{50, 50}, 0}});
  for (double r : alone.Ir(0)) EXPECT_EQ(r, 12);
}

TEST(WorldObstruction, SeenByIrButNotListedAndItBlocks) {
  const Pose2 me{{50, 50}, 0};
  World w = MakeWorld({me});
  ASSERT_TRUE(w.SetObstruction(TargetFor(me, 18 * kPi / 180, 4)).ok());
  EXPECT_NEAR(w.Ir(0)[dss::kFrontFrontLeft], 4, 1e-9);
  const dss::Poses poses = w.Poses();
  ASSERT_EQ(poses.robots.size(), 1u) << "the obstruction robot is not listed";
  EXPECT_NEAR(poses.robots[0].ir[dss::kFrontFrontLeft], 4, 1e-9);

  ASSERT_TRUE(w.SetObstruction(Vec2{70, 50}).ok());
  Drive(w, 0, 20, 20);
  RunTicks(w, 20);
  EXPECT_NEAR(w.robot(0).pose.position.x, 70 - 2 * kRadius, 1e-3);
  EXPECT_EQ(w.obstruction(), (Vec2{70, 50})) << "the obstruction does not get pushed";
  EXPECT_EQ(w.stats().contacts, 1);

  ASSERT_TRUE(w.SetObstruction(std::nullopt).ok());
  RunTicks(w, 5);
  EXPECT_GT(w.robot(0).pose.position.x, 70);
  for (double r : w.Ir(0)) EXPECT_EQ(r, 12);
}

TEST(WorldCommands, UnknownRobotsAndPlacesOutsideTheArenaAreRefused) {
  World w = MakeWorld({{{50, 50}, 0}});
  EXPECT_EQ(w.Command({1, 1, 1, {}}).code(), Code::kNotFound);
  EXPECT_EQ(w.Place(3, {{50, 50}, 0}).code(), Code::kNotFound);
  EXPECT_EQ(w.Place(0, {{2, 50}, 0}).code(), Code::kInvalidArgument);
  EXPECT_EQ(w.Place(0, {{50, NAN}, 0}).code(), Code::kInvalidArgument);
  EXPECT_EQ(w.SetObstruction(Vec2{101, 50}).code(), Code::kInvalidArgument);
  ASSERT_TRUE(w.Place(0, {{10, 20}, -kPi / 2}).ok());
  EXPECT_EQ(w.robot(0).pose.position, (Vec2{10, 20}));
  EXPECT_NEAR(w.robot(0).pose.angle_rad, 3 * kPi / 2, 1e-12);
  EXPECT_FALSE(World::Create({}, {{{1, 50}, 0}}).ok());
  WorldConfig bad;
  bad.wheel_base = 0;
  EXPECT_FALSE(World::Create(bad, {}).ok());
}

TEST(WorldStats, MinDistanceIsInfiniteForOneRobotAndTracksTheClosestPair) {
  World one = MakeWorld({{{50, 50}, 0}});
  RunTicks(one, 3);
  EXPECT_TRUE(std::isinf(one.stats().min_distance));
  World two = MakeWorld({{{30, 50}, 0}, {{60, 50}, 0}});
  RunTicks(two, 1);
  EXPECT_NEAR(two.stats().min_distance, 30, 1e-12);
  Drive(two, 0, 10, 10);
  RunTicks(two, 10);
  Drive(two, 0, -10, -10);
  RunTicks(two, 10);
  EXPECT_NEAR(two.stats().min_distance, 20, 1e-9) << "the minimum so far, not the current";
}

TEST(WorldDeterminism, SameCommandsGiveBitIdenticalTrajectories) {
  auto run = [] {
    World w = MakeWorld({{{20, 20}, 0.2}, {{40, 25}, 2.5}, {{30, 40}, 4.4}});
    std::vector<dss::Poses> trajectory;
    for (int t = 0; t < 200; ++t) {
      if (t % 17 == 0) {
        for (int id = 0; id < 3; ++id) Drive(w, id, 20 - t % 7 - id, 12 + id * 3 - t % 5);
      }
      if (t == 60) {
        EXPECT_TRUE(w.SetObstruction(Vec2{50, 50}).ok());
      }
      w.Step(0.1);
      trajectory.push_back(w.Poses());
    }
    return trajectory;
  };
  EXPECT_EQ(run(), run());
}

TEST(RayCast, DiscAndWalls) {
  EXPECT_NEAR(RayToDisc({0, 0}, {1, 0}, {10, 0}, 2), 8, 1e-12);
  EXPECT_TRUE(std::isinf(RayToDisc({0, 0}, {1, 0}, {10, 5}, 2)));
  EXPECT_TRUE(std::isinf(RayToDisc({0, 0}, {-1, 0}, {10, 0}, 2))) << "behind the ray";
  EXPECT_EQ(RayToDisc({9, 0}, {1, 0}, {10, 0}, 2), 0) << "starting inside";
  EXPECT_NEAR(RayToArenaWalls({50, 50}, {1, 0}, 100), 50, 1e-12);
  EXPECT_NEAR(RayToArenaWalls({90, 90}, UnitAt(kPi / 4), 100), 10 * std::sqrt(2.0), 1e-9);
  EXPECT_EQ(RayToArenaWalls({-1, 50}, {1, 0}, 100), 0);
}

}  // namespace
}  // namespace valet::sim
