// The liveness rules of rules.h, one example each: target booking (R3),
// fairness that cannot freeze (R4) and stall reports (R5). The randomized
// judge of the same rules is tests/server/manager/liveness_test.cc.
// seed-16 edges: 1-6 2-6 5-6 6-7 6-10 3-7 4-7 7-8 7-10 9-10 10-11 10-13
// 10-14 11-12 11-15 11-16. Intersections 6 7 10 11; the rest have roles.
#include <gtest/gtest.h>

#include "server/ledger/ledger.h"
#include "tests/server/ledger/ledger_fixture.h"

namespace valet {
namespace {

using Kind = ReserveOutcome::Kind;

// These tests state the whole-path rule (rules.h R2 as written, policy
// pipelining = false); pipelined grants (F1-F5) are pipelined_test.cc's.
class LivenessRulesTest : public ::testing::Test, protected testing::LedgerFixture {
 protected:
  LivenessRulesTest() : LedgerFixture("seed-16", 64, "", /*pipelining=*/false) {}
  Epoch Enter(const std::string& car, VertexId v) {
    auto s = ledger().Attach(car, v);
    EXPECT_TRUE(s.ok()) << s.status().ToString();
    return s.ok() ? s->epoch : 0;
  }
  Result<ReserveOutcome> Reserve(const std::string& car, Epoch epoch, std::vector<VertexId> path,
                                 bool wait = true) {
    return ledger().Reserve({car, epoch, std::move(path), wait});
  }
  int Rows(const std::string& kind) {
    auto source = SqliteAuditSource::Open(db_path());
    EXPECT_TRUE(source.ok()) << source.status().ToString();
    int n = 0;
    Status read = (*source)->ReadAudit(AuditQuery{}, [&](const AuditRecord& row) {
      n += row.kind == ParseAuditKind(kind).value() ? 1 : 0;
      return true;
    });
    EXPECT_TRUE(read.ok()) << read.ToString();
    return n;
  }
  void TearDown() override {
    Close();
    ExpectAuditConsistent();
  }
};

// ---- R3: target booking

TEST_F(LivenessRulesTest, Booking_ASecondRequestForOneTargetIsRefusedAndWritesNothing) {
  const Epoch a = Enter("car-a", 2);
  const Epoch b = Enter("car-b", 5);
  Enter("car-c", 6);  // stands in both paths: car-a's request waits
  auto first = Reserve("car-a", a, {2, 6, 10, 14});
  ASSERT_TRUE(first.ok());
  ASSERT_EQ(first->kind, Kind::kWaiting);
  const AuditSeq before = ledger().Snapshot().last_seq;
  auto second = Reserve("car-b", b, {5, 6, 10, 14});
  ASSERT_FALSE(second.ok());
  EXPECT_EQ(second.status().code(), Code::kFailedPrecondition);
  EXPECT_EQ(second.status().message(),
            "target 14 is booked by car-a (waiting request " +
                std::to_string(first->request_id) + "); choose another target");
  EXPECT_EQ(ledger().Snapshot().last_seq, before);
}

TEST_F(LivenessRulesTest, Booking_AGrantBooksItsTargetUntilTheCarArrives) {
  const Epoch a = Enter("car-a", 2);
  const Epoch b = Enter("car-b", 13);
  auto granted = Reserve("car-a", a, {2, 6, 10, 14});
  ASSERT_TRUE(granted.ok());
  ASSERT_EQ(granted->kind, Kind::kGranted);
  auto refused = Reserve("car-b", b, {13, 10, 14});
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().message(),
            "target 14 is booked by car-a (grant " + std::to_string(granted->grant.grant_id) +
                ", path 2,6,10,14); choose another target");
}

TEST_F(LivenessRulesTest, Booking_ATargetACarIsParkedOnIsRefused) {
  Enter("car-0", 3);
  const Epoch b = Enter("car-1", 8);
  auto refused = Reserve("car-1", b, {8, 7, 3});
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), Code::kFailedPrecondition);
  EXPECT_EQ(refused.status().message(),
            "car-0 is parked on 3 with no grant or request taking it away; send it elsewhere "
            "first");
}

TEST_F(LivenessRulesTest, Booking_FigureNinePrecedenceIsKept) {
  // car-0 on 3 asks to leave for 2 (waiting behind car-x on 6); car-1 may
  // then ask for 3: car-0 leaves first.
  const Epoch zero = Enter("car-0", 3);
  const Epoch one = Enter("car-1", 8);
  Enter("car-x", 6);
  auto away = Reserve("car-0", zero, {3, 7, 6, 2});
  ASSERT_TRUE(away.ok());
  ASSERT_EQ(away->kind, Kind::kWaiting);
  auto in = Reserve("car-1", one, {8, 7, 3});
  ASSERT_TRUE(in.ok()) << in.status().ToString();
  EXPECT_EQ(in->kind, Kind::kWaiting);
}

TEST_F(LivenessRulesTest, Booking_ABlockedTargetIsRefused) {
  ASSERT_TRUE(ledger().Block(14, "spill").ok());
  const Epoch a = Enter("car-a", 13);
  auto refused = Reserve("car-a", a, {13, 10, 14});
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().message(),
            "target 14 is blocked by an operator; unblock it first or choose another target");
}

// ---- R4: fairness that cannot freeze

TEST_F(LivenessRulesTest, Fairness_ADeadRequestHoldsNobodyBack) {
  // car-w waits behind an operator block on 11: nothing that moves will free
  // it. car-l shares vertex 10 with it and is granted all the same.
  ASSERT_TRUE(ledger().Block(11, "lane closed").ok());
  const Epoch w = Enter("car-w", 12);
  const Epoch l = Enter("car-l", 13);
  auto dead = Reserve("car-w", w, {12, 11, 10, 9});
  ASSERT_TRUE(dead.ok());
  ASSERT_EQ(dead->kind, Kind::kWaiting);
  auto later = Reserve("car-l", l, {13, 10, 14});
  ASSERT_TRUE(later.ok());
  EXPECT_EQ(later->kind, Kind::kGranted);
}

TEST_F(LivenessRulesTest, Fairness_ALiveRequestKeepsItsPlace) {
  // car-w waits for vertex 10, reserved by car-m driving through it: live.
  // car-l needs 11, which car-w needs too: it queues behind car-w (FIFO).
  const Epoch m = Enter("car-m", 2);
  const Epoch w = Enter("car-w", 9);
  const Epoch l = Enter("car-l", 16);
  auto moving = Reserve("car-m", m, {2, 6, 10, 14});
  ASSERT_TRUE(moving.ok());
  ASSERT_EQ(moving->kind, Kind::kGranted);
  auto live = Reserve("car-w", w, {9, 10, 11, 15});
  ASSERT_TRUE(live.ok());
  ASSERT_EQ(live->kind, Kind::kWaiting);
  auto later = Reserve("car-l", l, {16, 11, 12});
  ASSERT_TRUE(later.ok());
  ASSERT_EQ(later->kind, Kind::kWaiting);
  ASSERT_EQ(later->conflicts.size(), 1u);
  EXPECT_EQ(later->conflicts[0].queued_behind, live->request_id);
}

TEST_F(LivenessRulesTest, Fairness_ARequestThatComesBackToLifeRegainsItsPlace) {
  ASSERT_TRUE(ledger().Block(11, "lane closed").ok());
  const Epoch w = Enter("car-w", 12);
  const Epoch m = Enter("car-m", 2);
  const Epoch l = Enter("car-l", 16);
  auto first = Reserve("car-w", w, {12, 11, 10, 9});
  ASSERT_EQ(first->kind, Kind::kWaiting);
  // Dead (the block), so car-m is granted vertex 10, which car-w needs.
  ASSERT_EQ(Reserve("car-m", m, {2, 6, 10, 14})->kind, Kind::kGranted);
  // Unblocked: car-w now waits only for car-m, which is moving — live again,
  // and car-l, which shares 11 with it, queues behind it.
  ASSERT_TRUE(ledger().Unblock(11, "open").ok());
  auto later = Reserve("car-l", l, {16, 11, 15});
  ASSERT_TRUE(later.ok());
  ASSERT_EQ(later->kind, Kind::kWaiting);
  ASSERT_EQ(later->conflicts.size(), 1u);
  EXPECT_EQ(later->conflicts[0].queued_behind, first->request_id);
}

// ---- R5: stalls are seen, once

TEST_F(LivenessRulesTest, Stall_BehindABlockIsAuditedOnceWithItsChain) {
  ASSERT_TRUE(ledger().Block(11, "lane closed").ok());
  const Epoch w = Enter("car-w", 12);
  auto dead = Reserve("car-w", w, {12, 11, 10, 9});
  ASSERT_EQ(dead->kind, Kind::kWaiting);
  Enter("car-z", 3);  // unrelated commits do not report it again
  Enter("car-y", 8);
  EXPECT_EQ(Rows("stall"), 1);
  const LedgerSnapshot snap = ledger().Snapshot();
  ASSERT_EQ(snap.stalls.size(), 1u);
  EXPECT_EQ(snap.stalls[0].Describe(), "car-w: vertex 11 is blocked by an operator");
  EXPECT_EQ(snap.waiting_for.at(dead->request_id), "vertex 11 blocked by an operator block");
}

TEST_F(LivenessRulesTest, Stall_ChainEndsInACarStandingWithoutAPlan) {
  // car-b stands on intersection 10 with no request; car-a waits through it.
  const Epoch a = Enter("car-a", 9);
  Enter("car-b", 10);
  auto waits = Reserve("car-a", a, {9, 10, 14});
  ASSERT_TRUE(waits.ok());
  ASSERT_EQ(waits->kind, Kind::kWaiting);
  const LedgerSnapshot snap = ledger().Snapshot();
  ASSERT_EQ(snap.stalls.size(), 1u);
  EXPECT_EQ(snap.stalls[0].blocker, "car-b");
  EXPECT_EQ(snap.stalls[0].at, 10);
  EXPECT_EQ(snap.stalls[0].Describe(), "car-a: car-b stands on 10 with no grant or request");
  EXPECT_EQ(Rows("stall"), 1);
}

TEST_F(LivenessRulesTest, Stall_ThroughAWaiterThatIsItselfStuck) {
  // car-b stands on 10 and waits through the blocked 11; car-a waits for 10.
  ASSERT_TRUE(ledger().Block(11, "lane closed").ok());
  const Epoch a = Enter("car-a", 9);
  const Epoch b = Enter("car-b", 10);
  ASSERT_EQ(Reserve("car-b", b, {10, 11, 15})->kind, Kind::kWaiting);
  ASSERT_EQ(Reserve("car-a", a, {9, 10, 14})->kind, Kind::kWaiting);
  const LedgerSnapshot snap = ledger().Snapshot();
  std::set<std::string> described;
  for (const Stall& s : snap.stalls) described.insert(s.Describe());
  EXPECT_EQ(described, (std::set<std::string>{
                           "car-b: vertex 11 is blocked by an operator",
                           "car-a -> car-b: vertex 11 is blocked by an operator"}));
}

TEST_F(LivenessRulesTest, Stall_ADeadlockIsNotAlsoAStall) {
  // Two standing cars, each waiting for the other's vertex.
  const Epoch a = Enter("car-a", 6);
  const Epoch b = Enter("car-b", 10);
  ASSERT_EQ(Reserve("car-a", a, {6, 10, 14})->kind, Kind::kWaiting);
  ASSERT_EQ(Reserve("car-b", b, {10, 6, 2})->kind, Kind::kWaiting);
  const LedgerSnapshot snap = ledger().Snapshot();
  EXPECT_TRUE(snap.stalls.empty());
  ASSERT_EQ(snap.deadlocks.size(), 1u);
  EXPECT_EQ(snap.deadlocks[0], (std::vector<std::string>{"car-a", "car-b"}));
  EXPECT_EQ(Rows("deadlock"), 1);
}

}  // namespace
}  // namespace valet
