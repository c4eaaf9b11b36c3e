// The ledger's behaviour on the paper's lot, one rule per test.
// seed-16 edges: 1-6 2-6 5-6 6-7 6-10 3-7 4-7 7-8 7-10 9-10 10-11 10-13
// 10-14 11-12 11-15 11-16. Intersections 6 7 10 11; the rest have roles.
#include "server/ledger/ledger.h"

#include <gtest/gtest.h>

#include "tests/server/ledger/ledger_fixture.h"

namespace valet {
namespace {

using std::chrono::milliseconds;
using Kind = ReserveOutcome::Kind;

// These tests state the whole-path rule (rules.h R2 as written, policy
// pipelining = false); pipelined grants (F1-F5) are pipelined_test.cc's.
class LedgerTest : public ::testing::Test, protected testing::LedgerFixture {
 protected:
  LedgerTest() : LedgerFixture("seed-16", 64, "", /*pipelining=*/false) {}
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
  std::map<VertexId, HoldKind> KindsOf(const std::string& car) {
    std::map<VertexId, HoldKind> out;
    for (const auto& h : ledger().Snapshot().holds) {
      if (h.holder == car) out[h.vertex_id] = h.kind;
    }
    return out;
  }
  void TearDown() override {
    Close();
    ExpectAuditConsistent();
  }
};

TEST_F(LedgerTest, Attach_NewCarOccupiesItsVertex) {
  const Epoch e = Enter("car-a", 1);
  EXPECT_EQ(e, 1);
  EXPECT_EQ(KindsOf("car-a"), (std::map<VertexId, HoldKind>{{1, HoldKind::kOccupied}}));
}

TEST_F(LedgerTest, Attach_RefusesAVertexAnotherCarStandsOn) {
  Enter("car-a", 1);
  auto s = ledger().Attach("car-b", 1);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), Code::kFailedPrecondition);
  EXPECT_EQ(s.status().message(), "vertex 1 is occupied by car-a; car-b cannot stand there");
}

TEST_F(LedgerTest, Attach_RefusesBadCarIdsAndUnknownVertices) {
  EXPECT_EQ(ledger().Attach("", 1).status().code(), Code::kInvalidArgument);
  EXPECT_EQ(ledger().Attach("#operator", 1).status().code(), Code::kInvalidArgument);
  auto unknown = ledger().Attach("car-a", 99);
  EXPECT_EQ(unknown.status().code(), Code::kInvalidArgument);
  EXPECT_EQ(unknown.status().message(), "unknown vertex 99 in lot 'seed-16'");
  EXPECT_TRUE(ledger().Snapshot().holds.empty());
}

TEST_F(LedgerTest, Reserve_GrantsTheWholePathAtOnce) {
  const Epoch e = Enter("car-a", 1);
  auto out = Reserve("car-a", e, {1, 6, 10, 14});
  ASSERT_EQ(out.kind, Kind::kGranted);
  EXPECT_EQ(out.grant.path, (std::vector<VertexId>{1, 6, 10, 14}));
  EXPECT_EQ(KindsOf("car-a"), (std::map<VertexId, HoldKind>{{1, HoldKind::kOccupied},
                                                             {6, HoldKind::kReserved},
                                                             {10, HoldKind::kReserved},
                                                             {14, HoldKind::kReserved}}));
}

TEST_F(LedgerTest, Reserve_FailFastDeniesNamesTheHolderAndTakesNothing) {
  const Epoch a = Enter("car-a", 1);
  const Epoch b = Enter("car-b", 2);
  Reserve("car-a", a, {1, 6, 10, 14});
  auto out = Reserve("car-b", b, {2, 6, 5});
  ASSERT_EQ(out.kind, Kind::kDenied);
  ASSERT_EQ(out.conflicts.size(), 1u);
  EXPECT_EQ(out.conflicts[0].Describe(), "vertex 6 reserved by car-a");
  EXPECT_EQ(KindsOf("car-b"), (std::map<VertexId, HoldKind>{{2, HoldKind::kOccupied}}));
  EXPECT_EQ(Holders().count(5), 0u);  // no partial grant of the free vertex
}

TEST_F(LedgerTest, Reserve_TargetOccupiedByAnotherCarIsNotGrantedUntilItLeaves) {
  // Target booking (rules.h R3) accepts an occupied target only from an
  // occupant that is leaving: here car-b drives away from 5 on its grant.
  const Epoch a = Enter("car-a", 1);
  const Epoch b = Enter("car-b", 5);
  Enter("car-c", 2);  // keeps car-b's grant from ending on 2
  auto leaving = Reserve("car-b", b, {5, 6, 7, 8});
  ASSERT_EQ(leaving.kind, Kind::kGranted);
  auto waiting = Reserve("car-a", a, {1, 6, 5}, /*wait=*/true);
  ASSERT_EQ(waiting.kind, Kind::kWaiting);
  EXPECT_EQ(DescribeConflicts(waiting.conflicts),
            "vertex 6 reserved by car-b; vertex 5 occupied by car-b");
  EXPECT_EQ(KindsOf("car-a").size(), 1u);  // invariant 3: holds only where it stands
  ASSERT_TRUE(ledger().Arrive("car-b", b, 6).ok());
  ASSERT_TRUE(ledger().Release("car-b", b, 5).ok());
  EXPECT_FALSE(heard().WaitFor(waiting.request_id, milliseconds(50)));  // 6 still car-b's
  ASSERT_TRUE(ledger().Arrive("car-b", b, 7).ok());
  ASSERT_TRUE(ledger().Release("car-b", b, 6).ok());
  auto granted = heard().WaitFor(waiting.request_id, milliseconds(5000));
  ASSERT_TRUE(granted);
  EXPECT_EQ(granted->path, (std::vector<VertexId>{1, 6, 5}));
}

TEST_F(LedgerTest, Reserve_AQueueThatWaitsForACarDoesNotHoldThatCarBack) {
  // The occupant of car-a's target asked to leave first (booking accepts
  // car-a's request only because it did); car-b queues behind car-a. When
  // the way opens, car-x leaves first, then car-a, then car-b: nobody is
  // held behind a request that waits for them.
  const Epoch m = Enter("car-m", 8);
  const Epoch x = Enter("car-x", 5);
  const Epoch a = Enter("car-a", 1);
  const Epoch b = Enter("car-b", 2);
  ASSERT_EQ(Reserve("car-m", m, {8, 7, 4}).kind, Kind::kGranted);  // drives through 7
  auto leaving = Reserve("car-x", x, {5, 6, 7, 3}, true);         // waits for car-m
  ASSERT_EQ(leaving.kind, Kind::kWaiting);
  auto first = Reserve("car-a", a, {1, 6, 5}, true);  // car-x means to leave 5 (figure 9)
  ASSERT_EQ(first.kind, Kind::kWaiting);
  auto second = Reserve("car-b", b, {2, 6, 7, 8}, true);
  ASSERT_EQ(second.kind, Kind::kWaiting);
  EXPECT_TRUE(ledger().Snapshot().deadlocks.empty());
  ASSERT_TRUE(ledger().Arrive("car-m", m, 7).ok());
  ASSERT_TRUE(ledger().Release("car-m", m, 8).ok());
  ASSERT_TRUE(ledger().Arrive("car-m", m, 4).ok());
  ASSERT_TRUE(ledger().Release("car-m", m, 7).ok());
  ASSERT_TRUE(heard().WaitFor(leaving.request_id, milliseconds(5000)));  // car-x first
  EXPECT_FALSE(heard().WaitFor(first.request_id, milliseconds(20)));
  EXPECT_FALSE(heard().WaitFor(second.request_id, milliseconds(20)));
  for (VertexId v : {6, 7, 3}) ASSERT_TRUE(ledger().Arrive("car-x", x, v).ok());
  for (VertexId v : {5, 6, 7}) ASSERT_TRUE(ledger().Release("car-x", x, v).ok());
  ASSERT_TRUE(heard().WaitFor(first.request_id, milliseconds(5000)));  // FIFO: car-a next
  EXPECT_FALSE(heard().WaitFor(second.request_id, milliseconds(20)));
}

TEST_F(LedgerTest, Reserve_WaitersAreServedFifoAndOthersAreNotHeldUp) {
  const Epoch a = Enter("car-a", 6);
  const Epoch b = Enter("car-b", 2);
  const Epoch c = Enter("car-c", 9);
  const Epoch d = Enter("car-d", 12);
  // car-a is driving away from 6: car-b's request below is live (rules.h R4).
  EXPECT_EQ(Reserve("car-a", a, {6, 7, 8}).kind, Kind::kGranted);
  auto first = Reserve("car-b", b, {2, 6, 10, 14}, true);
  ASSERT_EQ(first.kind, Kind::kWaiting);
  // car-c's path is free but shares 10 with car-b's earlier request.
  auto denied = Reserve("car-c", c, {9, 10, 13});
  ASSERT_EQ(denied.kind, Kind::kDenied);
  ASSERT_EQ(denied.conflicts.size(), 1u);
  EXPECT_EQ(denied.conflicts[0].Describe(), "vertex 10 wanted by earlier request " +
                                               std::to_string(first.request_id) + " of car-b");
  auto second = Reserve("car-c", c, {9, 10, 13}, true);
  ASSERT_EQ(second.kind, Kind::kWaiting);
  // A request sharing nothing with the waiters goes straight through.
  EXPECT_EQ(Reserve("car-d", d, {12, 11, 16}).kind, Kind::kGranted);
  ASSERT_TRUE(ledger().Arrive("car-a", a, 7).ok());
  ASSERT_TRUE(ledger().Release("car-a", a, 6).ok());
  ASSERT_TRUE(heard().WaitFor(first.request_id, milliseconds(5000)));
  EXPECT_FALSE(heard().WaitFor(second.request_id, milliseconds(20)));
  for (VertexId v : {6, 10}) ASSERT_TRUE(ledger().Arrive("car-b", b, v).ok());
  ASSERT_TRUE(ledger().Release("car-b", b, 2).ok());
  ASSERT_TRUE(ledger().Release("car-b", b, 6).ok());
  ASSERT_TRUE(ledger().Arrive("car-b", b, 14).ok());
  ASSERT_TRUE(ledger().Release("car-b", b, 10).ok());
  ASSERT_TRUE(heard().WaitFor(second.request_id, milliseconds(5000)));
}

TEST_F(LedgerTest, Reserve_RejectsMalformedPathsAndChangesNothing) {
  const Epoch a = Enter("car-a", 1);
  const AuditSeq before = ledger().Snapshot().last_seq;
  struct Case {
    std::vector<VertexId> path;
    Code code;
    std::string message;
  } cases[] = {
      {{1}, Code::kInvalidArgument,
       "a path needs at least 2 vertices (where the car stands, then the target); got 1"},
      {{1, 6, 42}, Code::kInvalidArgument, "unknown vertex 42 in lot 'seed-16'"},
      {{1, 10, 14}, Code::kInvalidArgument, "path is not connected: no edge from 1 to 10"},
      {{1, 6, 1, 6, 5}, Code::kInvalidArgument, "path visits vertex 1 twice"},
      {{1, 6, 10}, Code::kInvalidArgument,
       "target 10 has no role (lane or intersection); targets must be dropoff, pickup, "
       "charging or parking vertices"},
      {{2, 6, 5}, Code::kFailedPrecondition,
       "the path starts at 2 but car-a stands on 1; a path must start where the car stands"},
  };
  for (const Case& c : cases) {
    auto r = ledger().Reserve({"car-a", a, c.path, false});
    ASSERT_FALSE(r.ok()) << FormatPath(c.path);
    EXPECT_EQ(r.status().code(), c.code) << FormatPath(c.path);
    EXPECT_EQ(r.status().message(), c.message);
  }
  EXPECT_EQ(ledger().Snapshot().last_seq, before);
  EXPECT_EQ(Holders().size(), 1u);
}

TEST_F(LedgerTest, Reserve_OneGrantAtATimePerCar) {
  const Epoch a = Enter("car-a", 1);
  Reserve("car-a", a, {1, 6, 5});
  auto again = ledger().Reserve({"car-a", a, {1, 6, 2}, false});
  EXPECT_EQ(again.status().code(), Code::kFailedPrecondition);
  EXPECT_NE(again.status().message().find("already has grant"), std::string::npos);
}

TEST_F(LedgerTest, Release_OnlyTheCarsOwnHolds) {
  const Epoch a = Enter("car-a", 1);
  const Epoch b = Enter("car-b", 2);
  Reserve("car-a", a, {1, 6, 5});
  Status other = ledger().Release("car-b", b, 6);
  EXPECT_EQ(other.code(), Code::kPermissionDenied);
  EXPECT_EQ(other.message(),
            "vertex 6 is held by car-a, not car-b; a car can only touch its own holds");
  EXPECT_EQ(ledger().Release("car-b", b, 9).code(), Code::kFailedPrecondition);
  Status last = ledger().Release("car-b", b, 2);
  EXPECT_EQ(last.code(), Code::kFailedPrecondition);
  EXPECT_EQ(Holders()[6], "car-a");
  EXPECT_EQ(Holders()[2], "car-b");
}

TEST_F(LedgerTest, Arrive_RefusesAVertexNotReserved) {
  const Epoch a = Enter("car-a", 1);
  Status s = ledger().Arrive("car-a", a, 6);
  EXPECT_EQ(s.code(), Code::kFailedPrecondition);
  EXPECT_EQ(s.message(), "car-a has no reservation for vertex 6; it must not drive onto it");
}

TEST_F(LedgerTest, ArrivingAtTheTargetCompletesTheGrant) {
  const Epoch a = Enter("car-a", 1);
  Reserve("car-a", a, {1, 6, 5});
  ASSERT_TRUE(ledger().Arrive("car-a", a, 6).ok());
  ASSERT_TRUE(ledger().Release("car-a", a, 1).ok());
  ASSERT_TRUE(ledger().Arrive("car-a", a, 5).ok());
  EXPECT_TRUE(ledger().Snapshot().active_grants.empty());
  ASSERT_TRUE(ledger().Release("car-a", a, 6).ok());
  EXPECT_EQ(KindsOf("car-a"), (std::map<VertexId, HoldKind>{{5, HoldKind::kOccupied}}));
  EXPECT_EQ(Reserve("car-a", a, {5, 6, 2}).kind, Kind::kGranted);  // next mission
}

TEST_F(LedgerTest, StaleEpochIsAbortedAfterResync) {
  const Epoch old_epoch = Enter("car-a", 1);
  auto again = ledger().Attach("car-a", 1);
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(again->resumed);
  EXPECT_EQ(again->epoch, old_epoch + 1);
  auto stale = ledger().Reserve({"car-a", old_epoch, {1, 6, 5}, false});
  EXPECT_EQ(stale.status().code(), Code::kAborted);
  EXPECT_EQ(ledger().Release("car-a", old_epoch, 1).code(), Code::kAborted);
}

TEST_F(LedgerTest, UnknownCarIsNotFound) {
  auto r = ledger().Reserve({"ghost", 1, {1, 6, 5}, false});
  EXPECT_EQ(r.status().code(), Code::kNotFound);
}

TEST_F(LedgerTest, QuarantineKeepsEverythingBlockedUntilResync) {
  const Epoch a = Enter("car-a", 1);
  const Epoch b = Enter("car-b", 2);
  Reserve("car-a", a, {1, 6, 10, 14});
  ASSERT_TRUE(ledger().Arrive("car-a", a, 6).ok());
  ASSERT_TRUE(ledger().Quarantine("car-a", a, "stream lost").ok());
  for (const auto& [v, kind] : KindsOf("car-a")) EXPECT_EQ(kind, HoldKind::kQuarantined) << v;
  EXPECT_EQ(KindsOf("car-a").size(), 4u);
  EXPECT_EQ(Reserve("car-b", b, {2, 6, 5}).kind, Kind::kDenied);
  EXPECT_EQ(ledger().Arrive("car-a", a, 10).code(), Code::kFailedPrecondition);  // lost
  // It reports again from 6: 1 behind it is released, 10 and 14 ahead kept.
  auto back = ledger().Attach("car-a", 6);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(KindsOf("car-a"), (std::map<VertexId, HoldKind>{{6, HoldKind::kOccupied},
                                                             {10, HoldKind::kReserved},
                                                             {14, HoldKind::kReserved}}));
  EXPECT_TRUE(ledger().Arrive("car-a", back->epoch, 10).ok());
}

// The race CI caught: a replaced stream's end, landing after its successor's
// hello, quarantined the successor's spot. The lost session's epoch fences it.
TEST_F(LedgerTest, Quarantine_OfAReplacedSessionIsAbortedAndChangesNothing) {
  const Epoch old = Enter("car-a", 1);
  const Epoch now = Enter("car-a", 1);  // the same robot's new process, same spot
  ASSERT_GT(now, old);
  const AuditSeq before = ledger().Snapshot().last_seq;
  EXPECT_EQ(ledger().Quarantine("car-a", old, "stream closed").code(), Code::kAborted);
  EXPECT_EQ(KindsOf("car-a"), (std::map<VertexId, HoldKind>{{1, HoldKind::kOccupied}}));
  EXPECT_EQ(ledger().Snapshot().last_seq, before);
  EXPECT_FALSE(ledger().Snapshot().cars[0].lost);
  EXPECT_TRUE(ledger().Quarantine("car-a", now, "stream closed").ok());
  EXPECT_TRUE(ledger().Snapshot().cars[0].lost);
}

// R6: car-a has just arrived at 5 and still occupies 6 when it is sent back
// through 6; its robot leaving 6 keeps 6 reserved for the new grant.
TEST_F(LedgerTest, Revisit_LeavingAVertexTheNewGrantPassesAgainKeepsItReserved) {
  const Epoch a = Enter("car-a", 1);
  const Epoch b = Enter("car-b", 3);
  Reserve("car-a", a, {1, 6, 5});
  ASSERT_TRUE(ledger().Arrive("car-a", a, 6).ok());
  ASSERT_TRUE(ledger().Release("car-a", a, 1).ok());
  ASSERT_TRUE(ledger().Arrive("car-a", a, 5).ok());  // grant done; 6 still occupied
  ASSERT_EQ(Reserve("car-a", a, {5, 6, 2}).kind, Kind::kGranted);
  ASSERT_TRUE(ledger().Release("car-a", a, 6).ok());  // the robot left 6 for 5
  EXPECT_EQ(KindsOf("car-a"), (std::map<VertexId, HoldKind>{{2, HoldKind::kReserved},
                                                             {5, HoldKind::kOccupied},
                                                             {6, HoldKind::kReserved}}));
  const ReserveOutcome other = Reserve("car-b", b, {3, 7, 6, 1});
  ASSERT_EQ(other.kind, Kind::kDenied);
  EXPECT_EQ(other.conflicts[0].Describe(), "vertex 6 reserved by car-a");
  ASSERT_TRUE(ledger().Arrive("car-a", a, 6).ok());
  ASSERT_TRUE(ledger().Release("car-a", a, 5).ok());
  ASSERT_TRUE(ledger().Arrive("car-a", a, 2).ok());
  ASSERT_TRUE(ledger().Release("car-a", a, 6).ok());  // passed on this grant: freed
  EXPECT_EQ(KindsOf("car-a"), (std::map<VertexId, HoldKind>{{2, HoldKind::kOccupied}}));
  EXPECT_TRUE(ledger().Snapshot().active_grants.empty());
  EXPECT_EQ(Reserve("car-b", b, {3, 7, 6, 1}).kind, Kind::kGranted);
}

// R6: the robot turns back into 6 before it ever left its radius; that
// entry is an arrival of the new grant, so leaving 6 afterwards frees it.
TEST_F(LedgerTest, Revisit_EnteringAgainWithoutLeavingIsTheNewGrantsArrival) {
  const Epoch a = Enter("car-a", 1);
  Reserve("car-a", a, {1, 6, 5});
  ASSERT_TRUE(ledger().Arrive("car-a", a, 6).ok());
  ASSERT_TRUE(ledger().Release("car-a", a, 1).ok());
  ASSERT_TRUE(ledger().Arrive("car-a", a, 5).ok());
  const ReserveOutcome back = Reserve("car-a", a, {5, 6, 2});
  ASSERT_EQ(back.kind, Kind::kGranted);
  ASSERT_TRUE(ledger().Arrive("car-a", a, 6).ok());
  ASSERT_TRUE(ledger().Release("car-a", a, 5).ok());
  ASSERT_TRUE(ledger().Arrive("car-a", a, 2).ok());
  ASSERT_TRUE(ledger().Release("car-a", a, 6).ok());
  EXPECT_EQ(KindsOf("car-a"), (std::map<VertexId, HoldKind>{{2, HoldKind::kOccupied}}));
  EXPECT_TRUE(ledger().Snapshot().active_grants.empty());
}

TEST_F(LedgerTest, ResyncAtTheTargetCompletesTheGrant) {
  const Epoch a = Enter("car-a", 1);
  Reserve("car-a", a, {1, 6, 5});
  ASSERT_TRUE(ledger().Quarantine("car-a", a, "stream lost").ok());
  auto back = ledger().Attach("car-a", 5);  // it kept driving and reports from its target
  ASSERT_TRUE(back.ok());
  EXPECT_TRUE(ledger().Snapshot().active_grants.empty());
  EXPECT_EQ(KindsOf("car-a"), (std::map<VertexId, HoldKind>{{5, HoldKind::kOccupied}}));
  EXPECT_EQ(Reserve("car-a", back->epoch, {5, 6, 2}).kind, Kind::kGranted);
}

TEST_F(LedgerTest, StopAtEndsTheGrantAtTheNextVertex) {
  const Epoch a = Enter("car-a", 1);
  Reserve("car-a", a, {1, 6, 10, 14});
  ASSERT_TRUE(ledger().StopAt("car-a", a, 6, "shutdown").ok());
  EXPECT_EQ(KindsOf("car-a"), (std::map<VertexId, HoldKind>{{1, HoldKind::kOccupied},
                                                             {6, HoldKind::kReserved}}));
  ASSERT_TRUE(ledger().Arrive("car-a", a, 6).ok());
  EXPECT_TRUE(ledger().Snapshot().active_grants.empty());
}

TEST_F(LedgerTest, OperatorBlockUnblockAndForceRelease) {
  const Epoch a = Enter("car-a", 1);
  ASSERT_TRUE(ledger().Block(6, "oil spill").ok());
  EXPECT_EQ(Reserve("car-a", a, {1, 6, 5}).conflicts[0].Describe(),
            "vertex 6 blocked by an operator block");
  EXPECT_EQ(ledger().Block(6, "again").code(), Code::kFailedPrecondition);
  EXPECT_EQ(ledger().Block(1, "x").code(), Code::kFailedPrecondition);  // car-a stands there
  EXPECT_EQ(ledger().Block(7, "").code(), Code::kInvalidArgument);
  ASSERT_TRUE(ledger().Unblock(6, "cleaned").ok());
  EXPECT_EQ(ledger().Unblock(6, "twice").code(), Code::kFailedPrecondition);
  Reserve("car-a", a, {1, 6, 5});
  // Not while car-a is connected: 5 is reserved ahead of it (rules.h, P4).
  EXPECT_EQ(ledger().ForceRelease(5, "car broke down before 5").code(),
            Code::kFailedPrecondition);
  ASSERT_TRUE(ledger().Quarantine("car-a", a, "stream lost").ok());
  ASSERT_TRUE(ledger().ForceRelease(5, "car broke down before 5").ok());
  EXPECT_EQ(Holders().count(5), 0u);
  EXPECT_TRUE(ledger().Snapshot().active_grants.empty());  // its target is gone
  EXPECT_EQ(ledger().ForceRelease(5, "again").code(), Code::kFailedPrecondition);
}

// Rules P1-P5 (rules.h): where robots can physically be.

TEST_F(LedgerTest, ForceRelease_RefusesAConnectedCarsOccupiedAndReservedVertices) {
  auto a = ledger().Attach("car-a", 1, 0);
  ASSERT_TRUE(a.ok());
  Reserve("car-a", a->epoch, {1, 6, 10, 14});
  Status standing = ledger().ForceRelease(1, "probe");
  EXPECT_EQ(standing.code(), Code::kFailedPrecondition);
  EXPECT_NE(standing.message().find("vertex 1 is occupied by car-a, which is connected (not "
                                    "lost)"),
            std::string::npos)
      << standing.message();
  EXPECT_NE(standing.message().find("Admin.TakeOverCar"), std::string::npos) << standing.message();
  Status ahead = ledger().ForceRelease(10, "probe");
  EXPECT_EQ(ahead.code(), Code::kFailedPrecondition);
  EXPECT_NE(ahead.message().find("vertex 10 is reserved ahead of car-a on its grant"),
            std::string::npos)
      << ahead.message();
  EXPECT_NE(ahead.message().find("(path 1,6,10,14)"), std::string::npos) << ahead.message();
  // Nothing changed.
  EXPECT_EQ(KindsOf("car-a"), (std::map<VertexId, HoldKind>{{1, HoldKind::kOccupied},
                                                             {6, HoldKind::kReserved},
                                                             {10, HoldKind::kReserved},
                                                             {14, HoldKind::kReserved}}));
  EXPECT_EQ(ledger().Snapshot().active_grants.size(), 1u);
}

TEST_F(LedgerTest, Resync_SameRobotAlongItsGrantReleasesWhatItDroveOver) {
  auto a = ledger().Attach("car-a", 1, 0);
  ASSERT_TRUE(a.ok());
  Reserve("car-a", a->epoch, {1, 6, 10, 14});
  ASSERT_TRUE(ledger().Quarantine("car-a", a->epoch, "stream lost").ok());
  auto back = ledger().Attach("car-a", 10, 0);
  ASSERT_TRUE(back.ok());
  EXPECT_TRUE(back->in_doubt.empty());
  EXPECT_EQ(KindsOf("car-a"), (std::map<VertexId, HoldKind>{{10, HoldKind::kOccupied},
                                                             {14, HoldKind::kReserved}}));
}

TEST_F(LedgerTest, Resync_AnotherRobotAlongTheGrantLeavesEverythingElseInDoubt) {
  auto a = ledger().Attach("car-a", 1, 0);
  ASSERT_TRUE(a.ok());
  Reserve("car-a", a->epoch, {1, 6, 10, 14});
  ASSERT_TRUE(ledger().Arrive("car-a", a->epoch, 6).ok());
  ASSERT_TRUE(ledger().Quarantine("car-a", a->epoch, "stream lost").ok());
  auto back = ledger().Attach("car-a", 6, 1);  // robot 1 now says it is car-a
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->in_doubt, (std::vector<VertexId>{1, 10, 14}));
  EXPECT_EQ(KindsOf("car-a"), (std::map<VertexId, HoldKind>{{1, HoldKind::kQuarantined},
                                                             {6, HoldKind::kOccupied},
                                                             {10, HoldKind::kQuarantined},
                                                             {14, HoldKind::kQuarantined}}));
  EXPECT_TRUE(ledger().Snapshot().active_grants.empty());  // not this robot's to drive on
  // The new robot is recorded: its own next resync on 6 is a restart.
  auto again = ledger().Attach("car-a", 6, 1);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->in_doubt, (std::vector<VertexId>{1, 10, 14}));  // still, until an operator
}

TEST_F(LedgerTest, Resync_OffItsGrantKeepsTheOldVerticesInDoubtUntilAnOperatorConfirms) {
  auto a = ledger().Attach("car-a", 1, 0);
  ASSERT_TRUE(a.ok());
  const Epoch b = Enter("car-b", 9);
  Reserve("car-a", a->epoch, {1, 6, 5});
  ASSERT_TRUE(ledger().Quarantine("car-a", a->epoch, "stream lost").ok());
  // The same robot reappears on 2, which it never had: moved by hand, or
  // the hello is wrong. Either way a robot may still stand on 1.
  auto back = ledger().Attach("car-a", 2, 0);
  ASSERT_TRUE(back.ok());
  EXPECT_TRUE(back->resumed);
  EXPECT_EQ(back->in_doubt, (std::vector<VertexId>{1, 5, 6}));
  EXPECT_EQ(KindsOf("car-a"), (std::map<VertexId, HoldKind>{{1, HoldKind::kQuarantined},
                                                             {2, HoldKind::kOccupied},
                                                             {5, HoldKind::kQuarantined},
                                                             {6, HoldKind::kQuarantined}}));
  // Nobody gets them: not car-b, not car-a itself (P3); car-a's own word
  // does not clear them (P2).
  EXPECT_EQ(Reserve("car-b", b, {9, 10, 6, 1}).kind, Kind::kDenied);
  auto own = ledger().Reserve({"car-a", back->epoch, {2, 6, 5}, false});
  EXPECT_EQ(own.status().code(), Code::kFailedPrecondition);
  EXPECT_NE(own.status().message().find("vertex 6 is in doubt"), std::string::npos)
      << own.status().message();
  EXPECT_EQ(ledger().Release("car-a", back->epoch, 1).code(), Code::kFailedPrecondition);
  EXPECT_EQ(ledger().Arrive("car-a", back->epoch, 6).code(), Code::kFailedPrecondition);
  // Its only usable hold is 2: it cannot release that one either.
  EXPECT_EQ(ledger().Release("car-a", back->epoch, 2).code(), Code::kFailedPrecondition);
  // Leaving the lot leaves the doubt in place.
  ASSERT_TRUE(ledger().Leave("car-a", back->epoch, "handed over").ok());
  EXPECT_EQ(KindsOf("car-a"), (std::map<VertexId, HoldKind>{{1, HoldKind::kQuarantined},
                                                             {5, HoldKind::kQuarantined},
                                                             {6, HoldKind::kQuarantined}}));
  // The operator confirms: each one freed on its own.
  ASSERT_TRUE(ledger().ForceRelease(6, "checked: nobody on 6").ok());
  EXPECT_EQ(Reserve("car-b", b, {9, 10, 6, 2}).kind, Kind::kGranted);
}

TEST_F(LedgerTest, MarkInDoubt_QuarantinesEverythingAndRefusesTheCarUntilItResyncs) {
  auto a = ledger().Attach("car-a", 1, 0);
  ASSERT_TRUE(a.ok());
  Reserve("car-a", a->epoch, {1, 6, 10, 14});
  ASSERT_TRUE(ledger().MarkInDoubt("car-a", "takeover").ok());
  EXPECT_EQ(KindsOf("car-a"), (std::map<VertexId, HoldKind>{{1, HoldKind::kQuarantined},
                                                             {6, HoldKind::kQuarantined},
                                                             {10, HoldKind::kQuarantined},
                                                             {14, HoldKind::kQuarantined}}));
  EXPECT_TRUE(ledger().Snapshot().active_grants.empty());
  auto refused = ledger().Reserve({"car-a", a->epoch, {1, 6, 5}, false});
  EXPECT_EQ(refused.status().code(), Code::kFailedPrecondition);
  EXPECT_NE(refused.status().message().find("position of car-a is in doubt"), std::string::npos)
      << refused.status().message();
  EXPECT_EQ(ledger().MarkInDoubt("car-a", "").code(), Code::kInvalidArgument);
  EXPECT_EQ(ledger().MarkInDoubt("ghost", "x").code(), Code::kNotFound);
  // Its resync, even by the same robot where it stood, frees nothing else:
  // a car in doubt has no grant to have driven along.
  auto back = ledger().Attach("car-a", 1, 0);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->in_doubt, (std::vector<VertexId>{6, 10, 14}));
  ASSERT_TRUE(ledger().ForceRelease(6, "checked: nobody on 6").ok());
  EXPECT_EQ(Reserve("car-a", back->epoch, {1, 6, 5}).kind, Kind::kGranted);
  EXPECT_FALSE(ledger().Snapshot().cars[0].in_doubt);
}

TEST_F(LedgerTest, RobotIdSurvivesARestartOfTheLedger) {
  auto entered = ledger().Attach("car-a", 1, 3);
  ASSERT_TRUE(entered.ok());
  ASSERT_TRUE(ledger().Quarantine("car-a", entered->epoch, "stream lost").ok());
  Reopen();
  ASSERT_EQ(ledger().Snapshot().cars.size(), 1u);
  EXPECT_EQ(ledger().Snapshot().cars[0].robot_id, std::optional<RobotId>(3));
  // Another robot after the restart: 1 stays in doubt.
  auto back = ledger().Attach("car-a", 2, 4);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->in_doubt, (std::vector<VertexId>{1}));
}

TEST_F(LedgerTest, WithdrawnRequestStopsHoldingOthersBack) {
  const Epoch a = Enter("car-a", 6);
  EXPECT_EQ(Reserve("car-a", a, {6, 7, 8}).kind, Kind::kGranted);  // leaving: car-b's wait is live
  const Epoch b = Enter("car-b", 2);
  const Epoch c = Enter("car-c", 9);
  auto first = Reserve("car-b", b, {2, 6, 10, 14}, true);
  EXPECT_EQ(Reserve("car-c", c, {9, 10, 13}).kind, Kind::kDenied);
  EXPECT_EQ(ledger().Withdraw("car-c", c, first.request_id, "not mine").code(),
            Code::kPermissionDenied);
  ASSERT_TRUE(ledger().Withdraw("car-b", b, first.request_id, "deadline").ok());
  EXPECT_EQ(Reserve("car-c", c, {9, 10, 13}).kind, Kind::kGranted);
  EXPECT_EQ(ledger().Withdraw("car-b", b, first.request_id, "again").code(), Code::kNotFound);
}

TEST_F(LedgerTest, DeadlockIsReportedOnceAndAudited) {
  // Two cars standing on intersections, each asking through the other's.
  const Epoch a = Enter("car-a", 6);
  const Epoch b = Enter("car-b", 10);
  ASSERT_EQ(Reserve("car-a", a, {6, 10, 14}, true).kind, Kind::kWaiting);
  ASSERT_EQ(Reserve("car-b", b, {10, 6, 2}, true).kind, Kind::kWaiting);
  const auto snapshot = ledger().Snapshot();
  ASSERT_EQ(snapshot.deadlocks.size(), 1u);
  EXPECT_EQ(snapshot.deadlocks[0], (std::vector<std::string>{"car-a", "car-b"}));
  ASSERT_TRUE(heard().WaitDeadlocks(1, std::chrono::seconds(10)));
  ASSERT_EQ(heard().deadlocks().size(), 1u);
  ASSERT_TRUE(ledger().Record(AuditKind::kException, "car-a", 1, "level=warning").ok());
  EXPECT_EQ(heard().deadlocks().size(), 1u);  // not reported again while it lasts
  Close();
  auto source = SqliteAuditSource::Open(db_path());
  int rows = 0;
  ASSERT_TRUE((*source)
                  ->ReadAudit({.car_id = std::nullopt,
                               .vertex_id = std::nullopt,
                               .kind = AuditKind::kDeadlock,
                               .since_ms = std::nullopt,
                               .until_ms = std::nullopt,
                               .after_seq = 0,
                               .limit = 0},
                              [&](const AuditRecord& r) {
                                EXPECT_EQ(r.detail, "cycle=car-a -> car-b -> car-a");
                                ++rows;
                                return true;
                              })
                  .ok());
  EXPECT_EQ(rows, 1);
}

TEST_F(LedgerTest, CloseGrantsRefusesNewPathsAndFreezesWaitersButKeepsHolds) {
  const Epoch a = Enter("car-a", 1);
  const Epoch b = Enter("car-b", 9);
  const Epoch c = Enter("car-c", 2);
  Reserve("car-a", a, {1, 6, 10, 14});
  auto waiting = Reserve("car-b", b, {9, 10, 13}, true);  // blocked by car-a's 10
  ASSERT_EQ(waiting.kind, Kind::kWaiting);
  ASSERT_TRUE(ledger().CloseGrants("operator shutdown").ok());
  auto refused = ledger().Reserve({"car-c", c, {2, 6, 5}, false});
  EXPECT_EQ(refused.status().code(), Code::kFailedPrecondition);
  EXPECT_EQ(refused.status().message(), "the lot grants no new paths: operator shutdown");
  // car-a stops at its next vertex; freeing 10 and 14 grants car-b nothing.
  ASSERT_TRUE(ledger().StopAt("car-a", a, 6, "shutdown").ok());
  ASSERT_TRUE(ledger().Arrive("car-a", a, 6).ok());
  ASSERT_TRUE(ledger().Release("car-a", a, 1).ok());
  EXPECT_EQ(ledger().Snapshot().waiting.size(), 1u);
  EXPECT_FALSE(heard().WaitFor(waiting.request_id, milliseconds(20)));
  EXPECT_EQ(KindsOf("car-a"), (std::map<VertexId, HoldKind>{{6, HoldKind::kOccupied}}));
}

TEST_F(LedgerTest, Record_RefusesKindsThatBelongToTheLedger) {
  // Every ledger kind is refused; every event kind is taken.
  for (int k = 0; k <= static_cast<int>(AuditKind::kShutdownDone); ++k) {  // the last kind
    const auto kind = static_cast<AuditKind>(k);
    const Status recorded = ledger().Record(kind, std::nullopt, std::nullopt, "");
    if (IsLedgerKind(kind)) {
      EXPECT_EQ(recorded.code(), Code::kInvalidArgument) << AuditKindName(kind);
      EXPECT_EQ(recorded.message(), "event kind '" + std::string(AuditKindName(kind)) +
                                        "' is reserved for the ledger's own changes");
    } else {
      EXPECT_TRUE(recorded.ok()) << AuditKindName(kind) << ": " << recorded.ToString();
    }
  }
  EXPECT_TRUE(IsLedgerKind(AuditKind::kGrant));
  EXPECT_TRUE(IsLedgerKind(AuditKind::kPause));
  EXPECT_FALSE(IsLedgerKind(AuditKind::kException));
}

TEST_F(LedgerTest, StateSurvivesARestart) {
  const Epoch a = Enter("car-a", 1);
  Enter("car-b", 2);
  Reserve("car-a", a, {1, 6, 10, 14});
  auto waiting = Reserve("car-b", 1, {2, 6, 5}, true);
  const auto before = ledger().Snapshot();
  Reopen();
  const auto after = ledger().Snapshot();
  EXPECT_EQ(after.holds, before.holds);
  EXPECT_EQ(after.cars, before.cars);
  EXPECT_EQ(after.active_grants, before.active_grants);
  EXPECT_EQ(after.waiting, before.waiting);
  EXPECT_EQ(after.last_seq, before.last_seq);
  // The chain continues across the restart.
  ASSERT_TRUE(ledger().Arrive("car-a", a, 6).ok());
  ASSERT_TRUE(ledger().Arrive("car-a", a, 10).ok());
  ASSERT_TRUE(ledger().Release("car-a", a, 6).ok());
  EXPECT_TRUE(heard().WaitFor(waiting.request_id, milliseconds(5000)));
}

// Rules C1-C3: the ledger follows an off-path car to where its robot is.
TEST_F(LedgerTest, FollowPose_TakesFreeVerticesKeepsOccupiedReleasesAhead) {
  const Epoch a = Enter("car-a", 2);
  Enter("car-b", 11);
  ASSERT_EQ(Reserve("car-a", a, {2, 6, 10, 14}).kind, ReserveOutcome::Kind::kGranted);
  ASSERT_TRUE(ledger().Arrive("car-a", a, 6).ok());
  // Its robot is reported where 7 (free) and 11 (car-b's) are.
  auto out = ledger().FollowPose("car-a", a, {7, 11}, "off_path");
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  EXPECT_EQ(out->taken, std::vector<VertexId>{7});
  EXPECT_EQ(out->kept, std::vector<VertexId>{10});     // the vertex it drove to
  EXPECT_EQ(out->released, std::vector<VertexId>{14});  // beyond it, never reached
  ASSERT_EQ(out->contested.size(), 1u);
  EXPECT_EQ(out->contested[0].vertex, 11);
  EXPECT_EQ(out->contested[0].holder, "car-b");
  // 2, 6 and 10 stay: the pose may be the wrong one, and then the robot is
  // there or on the lane 6-10.
  EXPECT_EQ(KindsOf("car-a"), (std::map<VertexId, HoldKind>{
                                  {2, HoldKind::kOccupied}, {6, HoldKind::kOccupied},
                                  {7, HoldKind::kOccupied}, {10, HoldKind::kOccupied}}));
  EXPECT_EQ(Holders().at(11), "car-b");
  EXPECT_TRUE(ledger().Snapshot().active_grants.empty());
  // Nobody else is granted where car-a's robot stands.
  const Epoch c = Enter("car-c", 3);
  EXPECT_EQ(Reserve("car-c", c, {3, 7, 8}).kind, ReserveOutcome::Kind::kDenied);
}

TEST_F(LedgerTest, FollowPose_RefusesAStaleEpochAndUnknownVertices) {
  const Epoch a = Enter("car-a", 2);
  EXPECT_EQ(ledger().FollowPose("car-a", a + 1, {6}, "off_path").status().code(), Code::kAborted);
  EXPECT_EQ(ledger().FollowPose("car-a", a, {99}, "off_path").status().code(),
            Code::kInvalidArgument);
  EXPECT_EQ(Holders(), (std::map<VertexId, std::string>{{2, "car-a"}}));
}

}  // namespace
}  // namespace valet
