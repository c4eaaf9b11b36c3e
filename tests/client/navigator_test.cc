// The navigator's state machine, fed positions by hand on seed-16's layout
// (vertex radius 4): releases, arrivals, granted-only steering, pause,
// stop-at-next and halt mid-edge.
#include <gtest/gtest.h>

#include "client/law_trial.h"
#include "client/navigator.h"

namespace valet::car {
namespace {

using Kind = NavEvent::Kind;

class NavigatorTest : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_TRUE(nav_.StandOn(1).ok()); }
  Eigen::Vector2d At(VertexId v) const { return lot_.Find(v)->position; }
  // A point `fraction` of the way from vertex a to vertex b.
  Eigen::Vector2d Between(VertexId a, VertexId b, double fraction) const {
    return At(a) + fraction * (At(b) - At(a));
  }
  // A point `distance` units from vertex a toward vertex b.
  Eigen::Vector2d Toward(VertexId a, VertexId b, double distance) const {
    return At(a) + distance * (At(b) - At(a)).normalized();
  }

  LotMap lot_ = Seed16Map();
  Navigator nav_{&lot_};
};

TEST_F(NavigatorTest, ReleasesAVertexOnlyAfterLeavingItsRadius) {
  ASSERT_TRUE(nav_.Follow(7, {1, 6, 5}).ok());
  EXPECT_TRUE(nav_.Tick(At(1)).events.empty());
  EXPECT_TRUE(nav_.Tick(Toward(1, 6, 3.9)).events.empty());
  // Just outside the radius (4): not yet, a wobble could carry it back in.
  EXPECT_TRUE(nav_.Tick(Toward(1, 6, 4.9)).events.empty());
  EXPECT_EQ(nav_.Tick(Toward(1, 6, 5.1)).events, (std::vector<NavEvent>{{Kind::kDeparted, 1}}));
  // Enters 6's radius: arrived, and steers on toward 5 at once.
  const NavTick arrived = nav_.Tick(Toward(6, 1, 3.9));
  EXPECT_EQ(arrived.events, (std::vector<NavEvent>{{Kind::kArrived, 6}}));
  ASSERT_TRUE(arrived.steer);
  EXPECT_EQ(arrived.steer->target, At(5));
  // Turning on the spot toward 5 and crossing the centre: 6 is still held.
  for (const Eigen::Vector2d& p : {At(6), Toward(6, 5, 1.0), Toward(6, 5, 3.99), Toward(6, 5, 4.9)}) {
    EXPECT_TRUE(nav_.Tick(p).events.empty());
  }
  EXPECT_EQ(nav_.Tick(Toward(6, 5, 5.01)).events, (std::vector<NavEvent>{{Kind::kDeparted, 6}}));
}

TEST_F(NavigatorTest, ArrivesOnEnteringTheTargetRadiusAndIsDoneAtRest) {
  ASSERT_TRUE(nav_.Follow(7, {1, 6}).ok());
  nav_.Tick(Toward(1, 6, 6));
  const NavTick enter = nav_.Tick(Toward(6, 1, 3.5));
  EXPECT_EQ(enter.events, (std::vector<NavEvent>{{Kind::kArrived, 6}}));
  ASSERT_TRUE(enter.steer);
  EXPECT_TRUE(enter.steer->stop_at_target);
  EXPECT_EQ(nav_.Tick(Toward(6, 1, 0.5)).events, (std::vector<NavEvent>{{Kind::kGrantDone, 6}}));
  EXPECT_FALSE(nav_.driving());
  EXPECT_EQ(nav_.standing(), 6);
}

TEST_F(NavigatorTest, SteersOnlyTowardGrantedVertices) {
  ASSERT_TRUE(nav_.Follow(7, {1, 6, 10, 14}).ok());
  const std::vector<Eigen::Vector2d> granted = {At(6), At(10), At(14)};
  for (double f = 0; f <= 1.0; f += 0.05) {
    const NavTick t = nav_.Tick(Between(1, 6, f));
    if (t.steer) {
      EXPECT_NE(std::find(granted.begin(), granted.end(), t.steer->target), granted.end());
    }
  }
  // Cut at the next vertex mid-edge: it stops there and never steers beyond.
  nav_.Tick(Between(6, 10, 0.5));
  ASSERT_EQ(nav_.StopAtNextVertex(), 10);
  for (double f = 0.5; f <= 1.0; f += 0.05) {
    const NavTick t = nav_.Tick(Between(6, 10, f));
    if (t.steer) {
      EXPECT_EQ(t.steer->target, At(10));
    }
  }
  nav_.Tick(At(10));
  EXPECT_FALSE(nav_.driving());
  EXPECT_EQ(nav_.standing(), 10);
}

TEST_F(NavigatorTest, StopAtNextInsideAnArrivedVertexStopsRightThere) {
  ASSERT_TRUE(nav_.Follow(7, {1, 6, 5}).ok());
  nav_.Tick(Toward(1, 6, 5));
  nav_.Tick(At(6));  // arrived at 6, steering toward 5
  ASSERT_EQ(nav_.StopAtNextVertex(), 6);
  const NavTick t = nav_.Tick(Toward(6, 5, 1));
  EXPECT_EQ(t.events, (std::vector<NavEvent>{{Kind::kGrantDone, 6}}));
  EXPECT_FALSE(t.steer);
  EXPECT_EQ(nav_.standing(), 6);
}

TEST_F(NavigatorTest, PauseMidEdgeStandsStillOnTheNextTickAndResumeCarriesOn) {
  ASSERT_TRUE(nav_.Follow(7, {1, 6, 5}).ok());
  EXPECT_TRUE(nav_.Tick(Between(1, 6, 0.5)).steer);
  nav_.Pause();
  const NavTick paused = nav_.Tick(Between(1, 6, 0.5));
  EXPECT_FALSE(paused.steer);
  EXPECT_TRUE(nav_.driving());
  nav_.Resume();
  const NavTick resumed = nav_.Tick(Between(1, 6, 0.5));
  ASSERT_TRUE(resumed.steer);
  EXPECT_EQ(resumed.steer->target, At(6));
}

TEST_F(NavigatorTest, PausedCarStillReportsWhatItLeavesAndReaches) {
  ASSERT_TRUE(nav_.Follow(7, {1, 6}).ok());
  nav_.Pause();
  // Pushed or coasting: physics is reported whatever the mode.
  EXPECT_EQ(nav_.Tick(Toward(1, 6, 6)).events, (std::vector<NavEvent>{{Kind::kDeparted, 1}}));
}

TEST_F(NavigatorTest, HaltMidEdgeStopsSteeringForGood) {
  ASSERT_TRUE(nav_.Follow(7, {1, 6, 5}).ok());
  nav_.Tick(Between(1, 6, 0.5));
  nav_.Halt();
  EXPECT_FALSE(nav_.Tick(Between(1, 6, 0.5)).steer);
  nav_.Resume();
  EXPECT_FALSE(nav_.Tick(Between(1, 6, 0.5)).steer);
}

TEST_F(NavigatorTest, RefusesAGrantThatDoesNotPassWhereItStands) {
  const Status s = nav_.Follow(7, {6, 5});
  EXPECT_EQ(s.code(), Code::kFailedPrecondition);
  EXPECT_NE(s.message().find("vertex 1"), std::string::npos) << s.message();
  EXPECT_EQ(nav_.Follow(7, {1, 99}).code(), Code::kInvalidArgument);
  ASSERT_TRUE(nav_.Follow(7, {1, 6}).ok());
  EXPECT_EQ(nav_.Follow(8, {1, 6}).code(), Code::kFailedPrecondition);
}

TEST_F(NavigatorTest, ResumedGrantStartsAfterTheVertexItStandsOn) {
  ASSERT_TRUE(nav_.StandOn(6).ok());
  ASSERT_TRUE(nav_.Follow(7, {1, 6, 10, 14}).ok());
  const NavTick t = nav_.Tick(At(6));
  ASSERT_TRUE(t.steer);
  EXPECT_EQ(t.steer->target, At(10));
}

TEST_F(NavigatorTest, NeverReleasesItsOnlyVertexWithoutAGrant) {
  EXPECT_TRUE(nav_.Tick(Toward(1, 6, 10)).events.empty());
  EXPECT_EQ(nav_.occupied(), (std::vector<VertexId>{1}));
}

// Pipelined grants (rules.h F2, F3): a claim is a wall until it is cleared.
TEST_F(NavigatorTest, Pipelined_DrivesOnlyToTheVertexBeforeItsFirstClaimAndRestsThere) {
  ASSERT_TRUE(nav_.Follow(7, {1, 6, 10, 14}, {10}).ok());
  const NavTick out = nav_.Tick(Toward(1, 6, 6));
  ASSERT_TRUE(out.steer);
  EXPECT_EQ(out.steer->target, At(6));
  EXPECT_TRUE(out.steer->stop_at_target);  // 6 is as far as it may go: slow to rest
  EXPECT_EQ(nav_.Tick(Toward(6, 1, 3.5)).events, (std::vector<NavEvent>{{Kind::kArrived, 6}}));
  // Inside 6, never toward 10; at rest it stands still and reports nothing.
  for (double d : {2.0, 1.0, 0.5}) {
    const NavTick t = nav_.Tick(Toward(6, 1, d));
    if (t.steer) {
      EXPECT_EQ(t.steer->target, At(6));
    }
    EXPECT_TRUE(t.events.empty());
  }
  EXPECT_TRUE(nav_.waiting_for_clearance());
  EXPECT_FALSE(nav_.Tick(Toward(6, 1, 0.5)).steer);
  EXPECT_TRUE(nav_.driving());  // not done: the grant goes on to 14
  // Cleared: on to 10, and to the target without another stop.
  ASSERT_TRUE(nav_.Clear(7, 10).ok());
  const NavTick go = nav_.Tick(Toward(6, 1, 0.5));
  ASSERT_TRUE(go.steer);
  EXPECT_EQ(go.steer->target, At(10));
  EXPECT_FALSE(go.steer->stop_at_target);
  EXPECT_FALSE(nav_.waiting_for_clearance());
}

TEST_F(NavigatorTest, Pipelined_AClaimClearedBeforeItGetsThereDoesNotSlowIt) {
  ASSERT_TRUE(nav_.Follow(7, {1, 6, 10, 14}, {10}).ok());
  ASSERT_TRUE(nav_.Tick(Toward(1, 6, 6)).steer->stop_at_target);
  ASSERT_TRUE(nav_.Clear(7, 10).ok());
  const NavTick t = nav_.Tick(Toward(1, 6, 8));
  ASSERT_TRUE(t.steer);
  EXPECT_EQ(t.steer->target, At(6));
  EXPECT_FALSE(t.steer->stop_at_target);
  EXPECT_EQ(nav_.Clear(7, 10).code(), Code::kFailedPrecondition);  // cleared once
  EXPECT_EQ(nav_.Clear(8, 14).code(), Code::kFailedPrecondition);  // not its grant
}

TEST_F(NavigatorTest, Pipelined_ACutWhileRestingEndsTheGrantWhereItStands) {
  ASSERT_TRUE(nav_.Follow(7, {1, 6, 10, 14}, {10, 14}).ok());
  nav_.Tick(Toward(1, 6, 6));
  nav_.Tick(Toward(6, 1, 3.5));
  nav_.Tick(At(6));
  ASSERT_TRUE(nav_.Cut(7, {1, 6}).ok());
  const NavTick t = nav_.Tick(At(6));
  EXPECT_EQ(t.events, (std::vector<NavEvent>{{Kind::kGrantDone, 6}}));
  EXPECT_FALSE(nav_.driving());
  EXPECT_EQ(nav_.standing(), 6);
  EXPECT_TRUE(nav_.claims().empty());
  // The rest arrives as a new grant from where it stands.
  EXPECT_TRUE(nav_.Follow(9, {6, 10, 14}).ok());
}

TEST_F(NavigatorTest, Pipelined_ACutAheadOfTheCarStopsItAtTheNewEnd) {
  ASSERT_TRUE(nav_.Follow(7, {1, 6, 10, 14}, {14}).ok());
  nav_.Tick(Toward(1, 6, 6));
  ASSERT_TRUE(nav_.Cut(7, {1, 6, 10}).ok());
  EXPECT_EQ(nav_.Cut(7, {1, 5}).code(), Code::kFailedPrecondition);  // not a prefix
  nav_.Tick(Toward(6, 1, 3.5));  // arrives at 6, on toward 10, now the end
  const NavTick t = nav_.Tick(Toward(6, 10, 5));
  ASSERT_TRUE(t.steer);
  EXPECT_EQ(t.steer->target, At(10));
  EXPECT_TRUE(t.steer->stop_at_target);
  nav_.Tick(Toward(10, 6, 3.5));
  EXPECT_EQ(nav_.Tick(At(10)).events, (std::vector<NavEvent>{{Kind::kGrantDone, 10}}));
}

TEST_F(NavigatorTest, Pipelined_RefusesAClaimThatIsNotAhead) {
  EXPECT_EQ(nav_.Follow(7, {1, 6, 10}, {5}).code(), Code::kInvalidArgument);
  EXPECT_EQ(nav_.Follow(7, {1, 6, 10}, {1}).code(), Code::kInvalidArgument);
  EXPECT_FALSE(nav_.driving());
}

}  // namespace
}  // namespace valet::car
