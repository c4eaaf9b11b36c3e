// The corridor geometry and the pose-jump bound (client/corridor.h), and
// that neither law trips them in normal driving on the simulator's physics.
#include "client/corridor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "client/law_trial.h"

namespace valet::car {
namespace {

using Eigen::Vector2d;

const Vector2d kA(20, 40);  // seed-16 vertex 5
const Vector2d kB(40, 40);  // seed-16 vertex 6

TEST(DistanceToSegment, OnBesideAndBeyondTheEnds) {
  EXPECT_DOUBLE_EQ(DistanceToSegment({30, 40}, kA, kB), 0);
  EXPECT_DOUBLE_EQ(DistanceToSegment({30, 43}, kA, kB), 3);
  EXPECT_DOUBLE_EQ(DistanceToSegment({30, 35}, kA, kB), 5);
  EXPECT_DOUBLE_EQ(DistanceToSegment({45, 40}, kA, kB), 5);   // beyond b: to b
  EXPECT_DOUBLE_EQ(DistanceToSegment({17, 36}, kA, kB), 5);   // beyond a: to a (3-4-5)
  EXPECT_DOUBLE_EQ(DistanceToSegment({23, 44}, kA, kA), 5);   // a point segment
}

TEST(InEdgeCorridor, OnTheSegmentAndUpToTheDeviation) {
  EXPECT_TRUE(InEdgeCorridor({30, 40}, kA, kB, 4, 4));
  EXPECT_TRUE(InEdgeCorridor({30, 44}, kA, kB, 4, 4));       // at the deviation: in
  EXPECT_FALSE(InEdgeCorridor({30, 44.01}, kA, kB, 4, 4));   // just past it: out
  EXPECT_FALSE(InEdgeCorridor({30, 35.9}, kA, kB, 4, 4));    // the other side
  // A narrower lane than the vertex radius.
  EXPECT_TRUE(InEdgeCorridor({30, 41.9}, kA, kB, 2, 4));
  EXPECT_FALSE(InEdgeCorridor({30, 42.1}, kA, kB, 2, 4));
  // ... but within a vertex's radius at the ends it stays in.
  EXPECT_TRUE(InEdgeCorridor({22, 43}, kA, kB, 2, 4));
}

TEST(InEdgeCorridor, BeyondTheEndsOnlyTheVertexRadiusCounts) {
  EXPECT_TRUE(InEdgeCorridor({44, 40}, kA, kB, 4, 4));       // past b, at the radius
  EXPECT_FALSE(InEdgeCorridor({44.1, 40}, kA, kB, 4, 4));
  EXPECT_FALSE(InEdgeCorridor({44.1, 40}, kA, kB, 10, 4));   // a wide lane does not go on past b
  EXPECT_TRUE(InEdgeCorridor({17.2, 37.2}, kA, kB, 4, 4));   // behind a, 3.96 from it
  EXPECT_FALSE(InEdgeCorridor({17, 37}, kA, kB, 4, 4));      // 4.24 from a
  // A diagonal lane: the deviation is measured square to it.
  const Vector2d c(60, 60);
  EXPECT_TRUE(InEdgeCorridor({50 - 2.8, 50 + 2.8}, kB, c, 4, 4));   // 3.96 off
  EXPECT_FALSE(InEdgeCorridor({50 - 2.9, 50 + 2.9}, kB, c, 4, 4));  // 4.10 off
}

TEST(JumpLimit, FromTheWheelCapAndTheTick) {
  // 20 units/s for 100 ms is 2 units; twice that plus the slack.
  EXPECT_DOUBLE_EQ(JumpLimit(20, 0.1, 1), kJumpMargin * 2 + kJumpSlack);
  EXPECT_DOUBLE_EQ(JumpLimit(20, 0.1, 3), kJumpMargin * 6 + kJumpSlack);
  EXPECT_DOUBLE_EQ(JumpLimit(12.8, 0.1, 1), kJumpMargin * 1.28 + kJumpSlack);
  EXPECT_DOUBLE_EQ(JumpLimit(20, 0.1, 0), JumpLimit(20, 0.1, 1));  // a repeated message
  EXPECT_GT(JumpLimit(20, 0.1, 1), 2.0);  // a robot at full speed is never a jump
}

LotMap Lot() { return Seed16Map(); }

TEST(CorridorWatch, RejectsBadConfig) {
  EXPECT_EQ(CorridorWatch::Create({.tick_s = 0}).status().message(),
            "corridor: tick_s must be > 0, got 0.000000");
  EXPECT_EQ(CorridorWatch::Create({.tick_s = 0.1, .hold_fraction = -1}).status().code(),
            Code::kInvalidArgument);
}

TEST(CorridorWatch, DrivingAnEdgeStaysInItsCorridor) {
  const LotMap lot = Lot();
  auto watch = CorridorWatch::Create({.tick_s = 0.1});
  ASSERT_TRUE(watch.ok());
  std::uint64_t seq = 0;
  // 5 → 6 along y = 40, 2 units a tick, swerving up to 3.5 off the lane.
  for (double x = 20; x <= 40; x += 2) {
    const double y = 40 + 3.5 * std::sin(std::numbers::pi * (x - 20) / 20);
    EXPECT_FALSE(watch->Check(lot, {x, y}, ++seq, 5, 6)) << x;
  }
}

TEST(CorridorWatch, LeavingTheLaneIsOffPathWithTheNearestVertices) {
  const LotMap lot = Lot();
  auto watch = CorridorWatch::Create({.tick_s = 0.1});
  ASSERT_TRUE(watch.ok());
  ASSERT_FALSE(watch->Check(lot, {30, 42}, 1, 5, 6));
  ASSERT_FALSE(watch->Check(lot, {31, 43.5}, 2, 5, 6));
  const auto off = watch->Check(lot, {32, 45}, 3, 5, 6);
  ASSERT_TRUE(off);
  EXPECT_EQ(off->cause, OffPath::Cause::kOutsideCorridor);
  EXPECT_DOUBLE_EQ(off->deviation, 5);
  EXPECT_DOUBLE_EQ(off->limit, 4);
  EXPECT_EQ(off->from, 5);
  EXPECT_EQ(off->to, std::optional<VertexId>(6));
  EXPECT_EQ(off->nearest, (std::vector<VertexId>{6, 5, 10}));
  EXPECT_EQ(off->Describe(lot),
            "pose (32.0, 45.0) is 5.0 from edge 5->6 (allowed 4.0); nearest 6 (9.4), 5 (13.0), "
            "10 (17.0)");
}

TEST(CorridorWatch, StandingIsWithinTheVertexRadius) {
  const LotMap lot = Lot();
  auto watch = CorridorWatch::Create({.tick_s = 0.1});
  ASSERT_TRUE(watch.ok());
  // The radius (4) plus one tick of coasting at the wheel limit (20 × 0.1).
  EXPECT_FALSE(watch->Check(lot, {40, 45.9}, 1, 6, std::nullopt));
  const auto off = watch->Check(lot, {40, 46.1}, 2, 6, std::nullopt);
  ASSERT_TRUE(off);
  EXPECT_EQ(off->Describe(lot).substr(0, 47), "pose (40.0, 46.1) is 6.1 from vertex 6 (allowed");
}

TEST(CorridorWatch, HoldFractionWidensOnlyTheVertices) {
  const LotMap lot = Lot();
  auto watch = CorridorWatch::Create({.tick_s = 0.1, .hold_fraction = 0.25});
  ASSERT_TRUE(watch.ok());
  EXPECT_FALSE(watch->Check(lot, {40, 46.9}, 1, 6, std::nullopt));   // within 5 + 2 coasting
  EXPECT_TRUE(watch->Check(lot, {40, 47.1}, 2, 6, std::nullopt));
  auto lane = CorridorWatch::Create({.tick_s = 0.1, .hold_fraction = 0.25});
  EXPECT_TRUE(lane->Check(lot, {30, 44.5}, 1, 5, 6));                // the lane stays 4
}

TEST(CorridorWatch, APoseJumpIsOffPathEvenInsideTheCorridor) {
  const LotMap lot = Lot();
  auto watch = CorridorWatch::Create({.tick_s = 0.1});
  ASSERT_TRUE(watch.ok());
  ASSERT_FALSE(watch->Check(lot, {22, 40}, 10, 5, 6));
  // 4.4 in one tick: within the bound (4.5).
  ASSERT_FALSE(watch->Check(lot, {26.4, 40}, 11, 5, 6));
  // 10 units further along the same lane in one tick: a teleport.
  const auto jump = watch->Check(lot, {36.4, 40}, 12, 5, 6);
  ASSERT_TRUE(jump);
  EXPECT_EQ(jump->cause, OffPath::Cause::kPoseJump);
  EXPECT_DOUBLE_EQ(jump->moved, 10);
  EXPECT_DOUBLE_EQ(jump->limit, JumpLimit(20, 0.1, 1));
  EXPECT_EQ(jump->nearest.front(), 6);
}

TEST(CorridorWatch, SkippedMessagesWidenTheJumpBound) {
  const LotMap lot = Lot();
  auto watch = CorridorWatch::Create({.tick_s = 0.1});
  ASSERT_TRUE(watch.ok());
  ASSERT_FALSE(watch->Check(lot, {22, 40}, 10, 5, 6));
  // 10 units over 3 ticks (the car missed two poses messages): possible.
  EXPECT_FALSE(watch->Check(lot, {32, 40}, 13, 5, 6));
  // A reconnect to a restarted simulator is one message later: a respawn
  // onto the start vertex is a jump, though inside the corridor.
  EXPECT_TRUE(watch->Check(lot, {20, 40}, 14, 5, 6));
}

const std::vector<std::vector<VertexId>> kRoutes = {
    {1, 6, 5}, {1, 6, 10, 14}, {2, 6, 7, 3}, {13, 10, 11, 12}, {9, 10, 11, 15}};

// Normal driving never trips the watch as valet-car configures it: every
// lawbench route from every starting heading, with the default law.
TEST(CorridorWatch, NeverTripsOnTheLawTrialsOfTheDefaultLaw) {
  const LotMap lot = Lot();
  auto law = MakeControlLaw("heading", 10, lot.policy.max_wheel_speed);
  ASSERT_TRUE(law.ok());
  for (const auto& route : kRoutes) {
    for (int k = 0; k < 12; ++k) {
      const TrialResult r = RunTrial(**law, lot, route, k * std::numbers::pi / 6);
      EXPECT_TRUE(r.reached);
      EXPECT_EQ(r.off_path_ticks, 0) << "route from " << route.front() << " heading " << k * 30
                                     << " deg";
    }
  }
}

// The paper's law cuts corners: turning at an intersection it strays up to
// 4.7 units from the new lane, out of the default corridor (client/README.md).
// A lot driven with it needs max_deviation 5; with that it stays inside.
TEST(CorridorWatch, ThePaperLawNeedsAWiderCorridor) {
  LotMap lot = Lot();
  auto law = MakeControlLaw("paper", 10, lot.policy.max_wheel_speed);
  ASSERT_TRUE(law.ok());
  int tripped_at_4 = 0;
  for (double deviation : {4.0, 5.0}) {
    lot.policy.max_deviation = deviation;
    for (const auto& route : kRoutes) {
      for (int k = 0; k < 12; ++k) {
        const TrialResult r = RunTrial(**law, lot, route, k * std::numbers::pi / 6);
        EXPECT_TRUE(r.reached);
        if (deviation == 4.0) tripped_at_4 += r.off_path_ticks > 0;
        if (deviation == 5.0) {
          EXPECT_EQ(r.off_path_ticks, 0) << route.front() << " " << k * 30;
        }
      }
    }
  }
  EXPECT_GT(tripped_at_4, 0) << "the paper law no longer cuts corners: update client/README.md";
}

}  // namespace
}  // namespace valet::car
