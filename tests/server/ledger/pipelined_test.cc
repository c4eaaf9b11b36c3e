// Pipelined path grants on the paper's lot, one rule per test (rules.h
// F1-F5; lots default to policy pipelining = true).
// seed-16 edges: 1-6 2-6 5-6 6-7 6-10 3-7 4-7 7-8 7-10 9-10 10-11 10-13
// 10-14 11-12 11-15 11-16. Intersections 6 7 10 11; the rest have roles.
#include <gtest/gtest.h>

#include "tests/server/ledger/follow_check.h"
#include "tests/server/ledger/ledger_fixture.h"

namespace valet {
namespace {

using std::chrono::milliseconds;
using Kind = ReserveOutcome::Kind;

class PipelinedTest : public ::testing::Test, protected testing::LedgerFixture {
 protected:
  Epoch Enter(const std::string& car, VertexId v) {
    auto s = ledger().Attach(car, v);
    EXPECT_TRUE(s.ok()) << s.status().ToString();
    return s.ok() ? s->epoch : 0;
  }
  ReserveOutcome Reserve(const std::string& car, Epoch epoch, std::vector<VertexId> path,
                         bool wait = false) {
    auto r = ledger().Reserve({car, epoch, std::move(path), wait});
    EXPECT_TRUE(r.ok()) << r.status().ToString();
    return r.ok() ? *r : ReserveOutcome{};
  }
  std::map<VertexId, std::string> Holders() {
    std::map<VertexId, std::string> out;
    for (const auto& h : ledger().Snapshot().holds) out[h.vertex_id] = h.holder;
    return out;
  }
  void Drive(const std::string& car, Epoch e, VertexId to, VertexId from) {
    ASSERT_TRUE(ledger().Release(car, e, from).ok()) << car << " release " << from;
    ASSERT_TRUE(ledger().Arrive(car, e, to).ok()) << car << " arrive " << to;
  }
  std::string DumpState() {
    const LedgerSnapshot snap = ledger().Snapshot();
    std::string out;
    for (const auto& h : snap.holds) {
      out += std::to_string(h.vertex_id) + "=" + h.holder + ":" +
             std::string(HoldKindName(h.kind)) + " ";
    }
    for (const auto& g : snap.active_grants) {
      out += "| grant " + std::to_string(g.grant_id) + " " + g.car_id + " " + FormatPath(g.path);
    }
    for (const auto& r : snap.waiting) {
      out += "| request " + std::to_string(r.request_id) + " " + r.car_id + " " +
             FormatPath(r.path) + " for: " + snap.waiting_for.at(r.request_id);
    }
    return out;
  }
  void ExpectFollowGraphSound() {
    auto wrong = testing::CheckFollowGraph(ledger().Snapshot());
    EXPECT_FALSE(wrong) << *wrong;
  }
  void TearDown() override {
    ExpectFollowGraphSound();
    Close();
    ExpectAuditConsistent();
  }
};

TEST_F(PipelinedTest, Follow_GrantedBehindACarDrivingThroughClaimsWhatItHolds) {
  const Epoch a = Enter("car-a", 1);
  const Epoch b = Enter("car-b", 2);
  ASSERT_EQ(Reserve("car-a", a, {1, 6, 10, 14}).kind, Kind::kGranted);
  const ReserveOutcome out = Reserve("car-b", b, {2, 6, 10, 13});
  ASSERT_EQ(out.kind, Kind::kGranted);
  EXPECT_EQ(out.grant.claims,
            (std::vector<Claim>{{6, "car-a"}, {10, "car-a"}}));
  EXPECT_EQ(Holders(), (std::map<VertexId, std::string>{
                           {1, "car-a"}, {2, "car-b"}, {6, "car-a"}, {10, "car-a"},
                           {13, "car-b"}, {14, "car-a"}}));
  // Physical exclusivity: car-b may not enter 6, nor anything beyond it.
  Status early = ledger().Arrive("car-b", b, 6);
  EXPECT_EQ(early.code(), Code::kPermissionDenied);
  EXPECT_EQ(ledger().Arrive("car-b", b, 13).message(),
            "car-b must not drive onto 13 yet: vertex 6 before it on grant 2 is not handed to "
            "it (it follows car-a)");
  ExpectFollowGraphSound();
  // car-a leaves 6: handed to car-b in the same transaction.
  ASSERT_TRUE(ledger().Arrive("car-a", a, 6).ok());
  Drive("car-a", a, 10, 1);
  ledger().Snapshot();
  EXPECT_TRUE(heard().handoffs().empty());
  ASSERT_TRUE(ledger().Release("car-a", a, 6).ok());
  ASSERT_TRUE(heard().WaitHanded(out.grant.grant_id, 6, milliseconds(5000)));
  EXPECT_EQ(heard().handoffs().front().from, "car-a");
  EXPECT_EQ(Holders().at(6), "car-b");
  ExpectFollowGraphSound();
  // The second car moves before the first reached its target.
  Drive("car-b", b, 6, 2);
  EXPECT_EQ(ledger().Arrive("car-b", b, 10).code(), Code::kPermissionDenied);
  Drive("car-a", a, 14, 10);
  ASSERT_TRUE(heard().WaitHanded(out.grant.grant_id, 10, milliseconds(5000)));
  Drive("car-b", b, 10, 6);
  Drive("car-b", b, 13, 10);
  const LedgerSnapshot snap = ledger().Snapshot();
  EXPECT_TRUE(snap.active_grants.empty());
  EXPECT_TRUE(snap.deadlocks.empty());
  EXPECT_EQ(Holders(), (std::map<VertexId, std::string>{{13, "car-b"}, {14, "car-a"}}));
}

TEST_F(PipelinedTest, Follow_AQueueOfThreeIsServedInGrantOrder) {
  const Epoch a = Enter("car-a", 1);
  const Epoch b = Enter("car-b", 2);
  const Epoch c = Enter("car-c", 5);
  ASSERT_EQ(Reserve("car-a", a, {1, 6, 10, 14}).kind, Kind::kGranted);
  const Grant gb = Reserve("car-b", b, {2, 6, 10, 13}).grant;
  const Grant gc = Reserve("car-c", c, {5, 6, 7, 8}).grant;
  ASSERT_EQ(gc.claims, (std::vector<Claim>{{6, "car-b"}}));  // behind car-b, not car-a
  ASSERT_TRUE(ledger().Arrive("car-a", a, 6).ok());
  Drive("car-a", a, 10, 1);
  ASSERT_TRUE(ledger().Release("car-a", a, 6).ok());
  ASSERT_TRUE(heard().WaitHanded(gb.grant_id, 6, milliseconds(5000)));
  EXPECT_FALSE(heard().Handed(gc.grant_id, 6));
  Drive("car-b", b, 6, 2);
  Drive("car-a", a, 14, 10);
  ASSERT_TRUE(heard().WaitHanded(gb.grant_id, 10, milliseconds(5000)));
  Drive("car-b", b, 10, 6);
  ASSERT_TRUE(heard().WaitHanded(gc.grant_id, 6, milliseconds(5000)));
  Drive("car-c", c, 6, 5);
  Drive("car-c", c, 7, 6);
  Drive("car-c", c, 8, 7);
}

TEST_F(PipelinedTest, NeverFollowed_AStandingCarABlockALostCarAGrantsLastVertex) {
  const Epoch a = Enter("car-a", 10);  // stands on 10 with no grant
  const Epoch b = Enter("car-b", 2);
  ReserveOutcome denied = Reserve("car-b", b, {2, 6, 10, 13});
  EXPECT_EQ(denied.kind, Kind::kDenied);
  EXPECT_EQ(DescribeConflicts(denied.conflicts), "vertex 10 occupied by car-a");
  // A grant's last vertex: car-a's grant now ends on 6.
  ASSERT_EQ(Reserve("car-a", a, {10, 6, 1}).kind, Kind::kGranted);
  ASSERT_TRUE(ledger().StopAt("car-a", a, 6, "test").ok());
  EXPECT_EQ(Reserve("car-b", b, {2, 6, 5}).kind, Kind::kDenied);
  // An operator block.
  const Epoch c = Enter("car-c", 3);
  ASSERT_TRUE(ledger().Block(7, "test").ok());
  EXPECT_EQ(Reserve("car-c", c, {3, 7, 8}).kind, Kind::kDenied);
  ASSERT_TRUE(ledger().Unblock(7, "test").ok());
  // A lost car's quarantined holds.
  ASSERT_TRUE(ledger().Quarantine("car-a", a, "test").ok());
  EXPECT_EQ(Reserve("car-b", b, {2, 6, 5}).kind, Kind::kDenied);
}

TEST_F(PipelinedTest, Cut_LeaderStopsFollowerStopsBeforeItAndWaitsInItsOldPlace) {
  const Epoch a = Enter("car-a", 1);
  const Epoch b = Enter("car-b", 2);
  const Epoch c = Enter("car-c", 3);
  ASSERT_EQ(Reserve("car-a", a, {1, 6, 10, 14}).kind, Kind::kGranted);
  const ReserveOutcome fb = Reserve("car-b", b, {2, 6, 10, 13});
  ASSERT_EQ(fb.kind, Kind::kGranted);
  // car-a stops at its next vertex: 6 will not be released any more.
  ASSERT_TRUE(ledger().StopAt("car-a", a, 6, "shutdown").ok());
  const auto cut = heard().CutOf(fb.grant.grant_id);
  ASSERT_TRUE(cut);
  EXPECT_EQ(cut->before, 6);
  EXPECT_EQ(cut->path, std::vector<VertexId>{2});
  EXPECT_EQ(cut->requeued, fb.request_id);  // its old FIFO place
  EXPECT_EQ(cut->reason, "vertex 6 is the end of car-a's grant 1");
  LedgerSnapshot snap = ledger().Snapshot();
  ASSERT_EQ(snap.waiting.size(), 1u);
  EXPECT_EQ(snap.waiting[0].request_id, fb.request_id);
  EXPECT_EQ(snap.waiting[0].path, (std::vector<VertexId>{2, 6, 10, 13}));
  EXPECT_EQ(Holders(), (std::map<VertexId, std::string>{{1, "car-a"}, {2, "car-b"},
                                                         {3, "car-c"}, {6, "car-a"}}));
  // A later request for the same lane queues behind the re-queued one.
  auto booked = ledger().Reserve({"car-c", c, {3, 7, 10, 13}, true});
  EXPECT_EQ(booked.status().message(),
            "target 13 is booked by car-b (waiting request 2); choose another target");
  // car-a goes on from 6 on a new grant through it: car-b follows again,
  // under its old request id.
  Drive("car-a", a, 6, 1);
  ASSERT_EQ(Reserve("car-a", a, {6, 7, 8}).kind, Kind::kGranted);
  auto again = heard().WaitFor(fb.request_id, milliseconds(5000), fb.grant.grant_id);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->claims, (std::vector<Claim>{{6, "car-a"}}));
  Drive("car-a", a, 7, 6);
  ASSERT_TRUE(heard().WaitHanded(again->grant_id, 6, milliseconds(5000)));
  Drive("car-b", b, 6, 2);
}

// F6: a paused car is not followed. Its follower is cut and waits in its old
// place; a new request is refused instead of claiming; on Resume the
// follower is granted again behind it.
TEST_F(PipelinedTest, Cut_APausedLeaderCutsItsFollowersUntilItResumes) {
  const Epoch a = Enter("car-a", 1);
  const Epoch b = Enter("car-b", 2);
  const Epoch c = Enter("car-c", 5);
  ASSERT_EQ(Reserve("car-a", a, {1, 6, 10, 14}).kind, Kind::kGranted);
  const ReserveOutcome fb = Reserve("car-b", b, {2, 6, 7, 3});
  ASSERT_EQ(fb.grant.claims, (std::vector<Claim>{{6, "car-a"}}));
  ASSERT_TRUE(ledger().Pause({"car-a"}, "car-a", "test: person on the lane", true).ok());
  const auto cut = heard().CutOf(fb.grant.grant_id);
  ASSERT_TRUE(cut) << DumpState();
  EXPECT_EQ(cut->before, 6);
  EXPECT_EQ(cut->requeued, fb.request_id);
  EXPECT_EQ(cut->reason, "car-a is paused by an operator");
  // While car-a is paused nobody is granted behind it.
  EXPECT_EQ(Reserve("car-c", c, {5, 6, 10, 13}).kind, Kind::kDenied);
  ASSERT_EQ(ledger().Snapshot().waiting.size(), 1u);
  ExpectFollowGraphSound();
  // Resumed: car-b is granted again under its old request, behind car-a.
  ASSERT_TRUE(ledger().Pause({"car-a"}, "car-a", "test: lane clear", false).ok());
  auto again = heard().WaitFor(fb.request_id, milliseconds(5000), fb.grant.grant_id);
  ASSERT_TRUE(again) << DumpState();
  EXPECT_EQ(again->claims, (std::vector<Claim>{{6, "car-a"}}));
  ASSERT_TRUE(ledger().Arrive("car-a", a, 6).ok());
  Drive("car-a", a, 10, 1);
  ASSERT_TRUE(ledger().Release("car-a", a, 6).ok());
  ASSERT_TRUE(heard().WaitHanded(again->grant_id, 6, milliseconds(5000)));
  Drive("car-b", b, 6, 2);
}

TEST_F(PipelinedTest, Cut_ALostLeaderCutsItsFollowerAndItsOwnClaims) {
  const Epoch a = Enter("car-a", 1);
  const Epoch b = Enter("car-b", 2);
  const Epoch c = Enter("car-c", 5);
  ASSERT_EQ(Reserve("car-a", a, {1, 6, 10, 14}).kind, Kind::kGranted);
  const Grant gb = Reserve("car-b", b, {2, 6, 10, 13}).grant;
  const Grant gc = Reserve("car-c", c, {5, 6, 7, 8}).grant;  // behind car-b on 6
  ASSERT_TRUE(ledger().Quarantine("car-b", b, "stream lost").ok());
  // car-b is lost: its own claims go (nothing re-queued), and car-c, behind
  // it, now follows car-a directly.
  auto own = heard().CutOf(gb.grant_id);
  ASSERT_TRUE(own);
  EXPECT_EQ(own->requeued, std::nullopt);
  EXPECT_FALSE(heard().CutOf(gc.grant_id, milliseconds(200)));
  ASSERT_TRUE(ledger().Quarantine("car-a", a, "stream lost").ok());
  auto cut = heard().CutOf(gc.grant_id);
  ASSERT_TRUE(cut);
  EXPECT_EQ(cut->reason, "car-a is lost (vertex 6 is quarantined)");
  EXPECT_EQ(cut->path, std::vector<VertexId>{5});
  // An operator confirms car-a's robot is not on 6, 10, 14 and takes it out.
  for (VertexId v : {6, 10, 14}) ASSERT_TRUE(ledger().ForceRelease(v, "test").ok());
  auto regranted = heard().WaitFor(*cut->requeued, milliseconds(5000), gc.grant_id);
  ASSERT_TRUE(regranted) << DumpState();
  EXPECT_TRUE(regranted->claims.empty());
  Drive("car-c", c, 6, 5);
}

TEST_F(PipelinedTest, Cut_AFollowerInDoubtLeavesItsQueue) {
  const Epoch a = Enter("car-a", 1);
  const Epoch b = Enter("car-b", 2);
  const Epoch c = Enter("car-c", 5);
  ASSERT_EQ(Reserve("car-a", a, {1, 6, 10, 14}).kind, Kind::kGranted);
  Reserve("car-b", b, {2, 6, 10, 13});
  const Grant gc = Reserve("car-c", c, {5, 6, 7, 8}).grant;
  ASSERT_TRUE(ledger().MarkInDoubt("car-b", "operator took it over").ok());
  ASSERT_TRUE(ledger().Arrive("car-a", a, 6).ok());
  Drive("car-a", a, 10, 1);
  ASSERT_TRUE(ledger().Release("car-a", a, 6).ok());
  ASSERT_TRUE(heard().WaitHanded(gc.grant_id, 6, milliseconds(5000)));
}

TEST_F(PipelinedTest, Cut_ALeaderTakenOverByAnOperatorCutsItsFollower) {
  const Epoch a = Enter("car-a", 1);
  const Epoch b = Enter("car-b", 2);
  ASSERT_EQ(Reserve("car-a", a, {1, 6, 10, 14}).kind, Kind::kGranted);
  const ReserveOutcome fb = Reserve("car-b", b, {2, 6, 10, 13});
  ASSERT_TRUE(ledger().MarkInDoubt("car-a", "operator took it over").ok());
  const auto cut = heard().CutOf(fb.grant.grant_id);
  ASSERT_TRUE(cut);
  EXPECT_EQ(cut->reason, "car-a's position is in doubt (vertex 6 is quarantined)");
  EXPECT_EQ(cut->requeued, fb.request_id);
  // The operator confirms car-a's robot is only on 1: car-b is granted again.
  for (VertexId v : {6, 10, 14}) ASSERT_TRUE(ledger().ForceRelease(v, "test").ok());
  auto again = heard().WaitFor(fb.request_id, milliseconds(5000), fb.grant.grant_id);
  ASSERT_TRUE(again) << DumpState();
  EXPECT_TRUE(again->claims.empty());
}

TEST_F(PipelinedTest, Leave_OfTheLeaderHandsItsVerticesOver) {
  const Epoch a = Enter("car-a", 1);
  const Epoch b = Enter("car-b", 2);
  ASSERT_EQ(Reserve("car-a", a, {1, 6, 10, 14}).kind, Kind::kGranted);
  const Grant gb = Reserve("car-b", b, {2, 6, 10, 13}).grant;
  ASSERT_TRUE(ledger().Leave("car-a", a, "handed to its user").ok());
  ASSERT_TRUE(heard().WaitHanded(gb.grant_id, 6, milliseconds(5000)));
  ASSERT_TRUE(heard().WaitHanded(gb.grant_id, 10, milliseconds(5000)));
  EXPECT_TRUE(heard().cuts().empty());
  Drive("car-b", b, 6, 2);
  Drive("car-b", b, 10, 6);
  Drive("car-b", b, 13, 10);
}

TEST_F(PipelinedTest, Arrive_AtTheEndLeavesATrailingHoldThatIsStillFollowed) {
  const Epoch a = Enter("car-a", 1);
  const Epoch b = Enter("car-b", 2);
  ASSERT_EQ(Reserve("car-a", a, {1, 6, 10, 14}).kind, Kind::kGranted);
  const Grant gb = Reserve("car-b", b, {2, 6, 10, 13}).grant;
  ASSERT_TRUE(ledger().Arrive("car-a", a, 6).ok());
  ASSERT_TRUE(ledger().Arrive("car-a", a, 10).ok());
  ASSERT_TRUE(ledger().Arrive("car-a", a, 14).ok());  // done, 1 6 10 not yet left
  ledger().Snapshot();  // announcements of earlier commits are made by now
  EXPECT_TRUE(heard().cuts().empty());
  ExpectFollowGraphSound();
  for (VertexId v : {1, 6, 10}) ASSERT_TRUE(ledger().Release("car-a", a, v).ok());
  ASSERT_TRUE(heard().WaitHanded(gb.grant_id, 10, milliseconds(5000)));
  ledger().Snapshot();
  EXPECT_TRUE(heard().cuts().empty());
}

// P1 with claims: a car resynced further along its grant than a vertex it
// claims is past it, so it no longer waits for it; the leader's leaving
// frees it rather than handing it over, and the replay agrees (TearDown).
TEST_F(PipelinedTest, Resync_PastAClaimDropsIt) {
  const Epoch a = Enter("car-a", 1);
  const Epoch b = Enter("car-b", 2);
  ASSERT_EQ(Reserve("car-a", a, {1, 6, 10, 14}).kind, Kind::kGranted);
  const Grant gb = Reserve("car-b", b, {2, 6, 7, 3}).grant;
  ASSERT_EQ(gb.claims.size(), 1u);
  auto resynced = ledger().Attach("car-b", 7);  // its robot reports from 7
  ASSERT_TRUE(resynced.ok()) << resynced.status().ToString();
  ASSERT_TRUE(ledger().Arrive("car-a", a, 6).ok());
  Drive("car-a", a, 10, 1);
  ASSERT_TRUE(ledger().Release("car-a", a, 6).ok());
  EXPECT_EQ(Holders().count(6), 0u) << "6 was handed to a car past it: " << DumpState();
  ASSERT_TRUE(ledger().Arrive("car-b", resynced->epoch, 3).ok()) << DumpState();
}

// R6 keeps only what lies ahead of the robot on its grant. Here vertex 10 is
// reserved under car-a's ended grant (it reported 14 without 10), its next
// grant passes 10 again, and once the robot has passed 10 on that grant, its
// leaving frees 10 (crash_storm_test found it kept, reserved for nobody).
TEST_F(PipelinedTest, Revisit_AVertexPassedOnTheGrantIsReleasedNotKept) {
  const Epoch a = Enter("car-a", 1);
  ASSERT_EQ(Reserve("car-a", a, {1, 6, 10, 14}).kind, Kind::kGranted);
  Drive("car-a", a, 6, 1);
  ASSERT_TRUE(ledger().Arrive("car-a", a, 14).ok());  // done; 10 still reserved
  ASSERT_TRUE(ledger().Release("car-a", a, 6).ok());
  ASSERT_EQ(Reserve("car-a", a, {14, 10, 11, 15}).kind, Kind::kGranted);
  ASSERT_TRUE(ledger().Arrive("car-a", a, 10).ok());
  Drive("car-a", a, 11, 14);
  ASSERT_TRUE(ledger().Release("car-a", a, 10).ok());
  EXPECT_EQ(Holders().count(10), 0u) << DumpState();
  ASSERT_TRUE(ledger().Arrive("car-a", a, 15).ok());
}

TEST_F(PipelinedTest, QueuesSurviveARestart) {
  const Epoch a = Enter("car-a", 1);
  const Epoch b = Enter("car-b", 2);
  ASSERT_EQ(Reserve("car-a", a, {1, 6, 10, 14}).kind, Kind::kGranted);
  const Grant gb = Reserve("car-b", b, {2, 6, 10, 13}).grant;
  const LedgerSnapshot before = ledger().Snapshot();
  Reopen();
  const LedgerSnapshot after = ledger().Snapshot();
  EXPECT_EQ(after.active_grants, before.active_grants);
  EXPECT_EQ(after.holds, before.holds);
  ASSERT_TRUE(ledger().Arrive("car-a", a, 6).ok());
  Drive("car-a", a, 10, 1);
  ASSERT_TRUE(ledger().Release("car-a", a, 6).ok());
  ASSERT_TRUE(heard().WaitHanded(gb.grant_id, 6, milliseconds(5000)));
}

TEST_F(PipelinedTest, OffByPolicy_TheWholePathRuleDeniesTheSameRequest) {
  Close();
  testing::LedgerFixture whole("seed-16", 64, "", /*pipelining=*/false);
  const Epoch a = whole.ledger().Attach("car-a", 1)->epoch;
  const Epoch b = whole.ledger().Attach("car-b", 2)->epoch;
  ASSERT_EQ(whole.ledger().Reserve({"car-a", a, {1, 6, 10, 14}, false})->kind, Kind::kGranted);
  EXPECT_EQ(whole.ledger().Reserve({"car-b", b, {2, 6, 10, 13}, false})->kind, Kind::kDenied);
  whole.Close();
  whole.ExpectAuditConsistent();
  Reopen();
}

}  // namespace
}  // namespace valet
