// Rules C2, C4 and C5 (rules.h): an off-path car is resynced on the vertex
// its robot stands on (issue 20). Each refusal changes nothing: the holds,
// the cars and the audit log are compared before and after.
// seed-16 (lots/seed-16.graph): a 4 x 4 grid, 20 units apart, vertex 1 at
// (20, 20), 7 at (60, 40); vertex radius 4.
#include <gtest/gtest.h>

#include <cmath>

#include "server/ledger/ledger.h"
#include "server/store/sqlite_store.h"
#include "tests/server/ledger/ledger_fixture.h"

namespace valet {
namespace {

class ResyncRulesTest : public ::testing::Test, protected testing::LedgerFixture {
 protected:
  void TearDown() override {
    Close();
    ExpectAuditConsistent();
  }
  Epoch Enter(const std::string& car, VertexId v) {
    auto s = ledger().Attach(car, v, 0);
    EXPECT_TRUE(s.ok()) << s.status().ToString();
    return s.ok() ? s->epoch : 0;
  }
  std::map<VertexId, std::pair<std::string, HoldKind>> Holds() {
    std::map<VertexId, std::pair<std::string, HoldKind>> out;
    for (const auto& h : ledger().Snapshot().holds) out[h.vertex_id] = {h.holder, h.kind};
    return out;
  }
  // car-a drove 2 -> 6 -> 10 -> 14, reached 6 and left 2, and reported
  // OFF_PATH with its robot on the lane into 7: 6, 7 and 10 are its now.
  Epoch OffPathNear7() {
    const Epoch a = Enter("car-a", 2);
    auto r = ledger().Reserve({"car-a", a, {2, 6, 10, 14}, false});
    EXPECT_TRUE(r.ok() && r->kind == ReserveOutcome::Kind::kGranted);
    EXPECT_TRUE(ledger().Arrive("car-a", a, 6).ok());
    EXPECT_TRUE(ledger().Release("car-a", a, 2).ok());
    auto out = ledger().FollowPose("car-a", a, {6, 7}, "off_path");
    EXPECT_TRUE(out.ok()) << out.status().ToString();
    return a;
  }
  ResyncOrder Order(Epoch epoch, VertexId vertex, std::optional<Point> pose,
                    bool automatic = false) {
    return ResyncOrder{.car_id = "car-a", .epoch = epoch, .vertex = vertex, .pose = pose,
                       .reason = "seen on the camera", .automatic = automatic};
  }
  // What a refusal must leave as it was.
  struct State {
    std::map<VertexId, std::pair<std::string, HoldKind>> holds;
    AuditSeq last_seq = 0;
    bool in_doubt = false;
    bool operator==(const State&) const = default;
  };
  State Now() {
    const LedgerSnapshot snap = ledger().Snapshot();
    State s{Holds(), snap.last_seq, false};
    for (const CarRecord& c : snap.cars) {
      if (c.car_id == "car-a") s.in_doubt = c.in_doubt;
    }
    return s;
  }
  std::vector<AuditRecord> Rows(const std::string& kind) {
    std::vector<AuditRecord> rows;
    auto source = SqliteAuditSource::Open(db_path());
    EXPECT_TRUE(source.ok());
    EXPECT_TRUE((*source)
                    ->ReadAudit({.car_id = std::nullopt,
                                 .vertex_id = std::nullopt,
                                 .kind = ParseAuditKind(kind).value(),
                                 .since_ms = std::nullopt,
                                 .until_ms = std::nullopt,
                                 .after_seq = 0,
                                 .limit = 0},
                                [&](const AuditRecord& r) {
                                  rows.push_back(r);
                                  return true;
                                })
                    .ok());
    return rows;
  }
};

TEST_F(ResyncRulesTest, Operator_CarStandsAloneWhereItsRobotIs) {
  const Epoch a = OffPathNear7();
  ASSERT_EQ(Holds(), (std::map<VertexId, std::pair<std::string, HoldKind>>{
                         {6, {"car-a", HoldKind::kOccupied}},
                         {7, {"car-a", HoldKind::kOccupied}},
                         {10, {"car-a", HoldKind::kOccupied}}}));
  // The robot was pushed on to 7 and reported there.
  auto done = ledger().ResyncCar(Order(a, 7, Point{61, 41}));
  ASSERT_TRUE(done.ok()) << done.status().ToString();
  EXPECT_EQ(done->released, (std::vector<VertexId>{6, 10}));
  EXPECT_NEAR(done->distance, std::sqrt(2.0), 1e-9);
  EXPECT_EQ(Holds(), (std::map<VertexId, std::pair<std::string, HoldKind>>{
                         {7, {"car-a", HoldKind::kOccupied}}}));
  // It may be sent again, from 7, on the same session.
  auto again = ledger().Reserve({"car-a", a, {7, 10, 14}, false});
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_EQ(again->kind, ReserveOutcome::Kind::kGranted);
  // And what it gave up is another car's to have.
  const Epoch b = Enter("car-b", 5);
  auto other = ledger().Reserve({"car-b", b, {5, 6, 2}, false});
  ASSERT_TRUE(other.ok());
  EXPECT_EQ(other->kind, ReserveOutcome::Kind::kGranted);
  const std::vector<AuditRecord> rows = Rows("resync");
  ASSERT_FALSE(rows.empty());
  EXPECT_EQ(rows.back().vertex_id, 7);
  EXPECT_EQ(rows.back().detail,
            "epoch=1 by=operator x=61.00 y=41.00 distance=1.41 released=6,10 in_doubt= "
            "reason=seen on the camera");
}

TEST_F(ResyncRulesTest, Operator_ClearsTheDoubtOfATakenOverCar) {
  const Epoch a = OffPathNear7();
  ASSERT_TRUE(ledger().MarkInDoubt("car-a", "takeover").ok());
  auto done = ledger().ResyncCar(Order(a, 7, Point{60, 40}));
  ASSERT_TRUE(done.ok()) << done.status().ToString();
  EXPECT_EQ(done->released, (std::vector<VertexId>{6, 10}));
  EXPECT_EQ(Holds(), (std::map<VertexId, std::pair<std::string, HoldKind>>{
                         {7, {"car-a", HoldKind::kOccupied}}}));
  EXPECT_FALSE(Now().in_doubt);
  auto again = ledger().Reserve({"car-a", a, {7, 8}, false});
  ASSERT_TRUE(again.ok()) << again.status().ToString();
}

TEST_F(ResyncRulesTest, Operator_OnAFreeVertexTakesIt) {
  const Epoch a = OffPathNear7();
  // 3 is free; its robot was pushed there after the OFF_PATH report.
  auto done = ledger().ResyncCar(Order(a, 3, Point{60, 22.5}));
  ASSERT_TRUE(done.ok()) << done.status().ToString();
  EXPECT_EQ(done->released, (std::vector<VertexId>{6, 7, 10}));
  EXPECT_EQ(Holds(), (std::map<VertexId, std::pair<std::string, HoldKind>>{
                         {3, {"car-a", HoldKind::kOccupied}}}));
}

TEST_F(ResyncRulesTest, EachRefusalNamesItsCauseAndChangesNothing) {
  const Epoch a = OffPathNear7();
  Enter("car-b", 8);
  ASSERT_TRUE(ledger().Block(3, "wet paint").ok());
  const State before = Now();
  auto refused = [&](ResyncOrder order, Code code, const std::string& says) {
    auto r = ledger().ResyncCar(order);
    ASSERT_FALSE(r.ok()) << says;
    EXPECT_EQ(r.status().code(), code) << r.status().ToString();
    EXPECT_NE(r.status().message().find(says), std::string::npos) << r.status().message();
    EXPECT_EQ(Now(), before) << says;
  };
  ResyncOrder ghost = Order(a, 7, Point{60, 40});
  ghost.car_id = "ghost";
  refused(ghost, Code::kNotFound, "unknown car 'ghost'");
  refused(Order(a, 99, Point{60, 40}), Code::kNotFound, "unknown vertex 99");
  refused(Order(a, 7, std::nullopt), Code::kFailedPrecondition, "reported no pose");
  refused(Order(a, 7, Point{66, 40}), Code::kFailedPrecondition,
          "car-a's last reported pose (66.00, 40.00) is 6.00 from vertex 7, farther than its "
          "radius 4.00");
  refused(Order(a, 8, Point{80, 40}), Code::kFailedPrecondition,
          "vertex 8 is occupied by car-b; car-a cannot be resynced there");
  refused(Order(a, 3, Point{60, 20}), Code::kFailedPrecondition,
          "vertex 3 is blocked by an operator block");
  refused(Order(a + 1, 7, Point{60, 40}), Code::kAborted, "stale epoch 2");
  ResyncOrder no_reason = Order(a, 7, Point{60, 40});
  no_reason.reason.clear();
  refused(no_reason, Code::kInvalidArgument, "needs a reason");
}

TEST_F(ResyncRulesTest, RefusesACarThatDrivesAGrant) {
  const Epoch a = Enter("car-a", 1);
  auto r = ledger().Reserve({"car-a", a, {1, 6, 5}, false});
  ASSERT_TRUE(r.ok() && r->kind == ReserveOutcome::Kind::kGranted);
  const State before = Now();
  auto refused = ledger().ResyncCar(Order(a, 1, Point{20, 21}));
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), Code::kFailedPrecondition);
  EXPECT_NE(refused.status().message().find("car-a drives grant 1 (path 1,6,5)"),
            std::string::npos)
      << refused.status().message();
  EXPECT_EQ(Now(), before);
}

TEST_F(ResyncRulesTest, RefusesALostCarAndOneThatLeft) {
  const Epoch a = Enter("car-a", 1);
  ASSERT_TRUE(ledger().Quarantine("car-a", a, "stream closed").ok());
  auto lost = ledger().ResyncCar(Order(a, 1, Point{20, 20}));
  EXPECT_EQ(lost.status().code(), Code::kFailedPrecondition);
  EXPECT_NE(lost.status().message().find("car-a is lost"), std::string::npos);
  auto back = ledger().Attach("car-a", 1, 0);
  ASSERT_TRUE(back.ok());
  ASSERT_TRUE(ledger().Leave("car-a", back->epoch, "picked up").ok());
  auto left = ledger().ResyncCar(Order(back->epoch, 1, Point{20, 20}));
  EXPECT_EQ(left.status().code(), Code::kFailedPrecondition);
  EXPECT_NE(left.status().message().find("car-a has left the lot"), std::string::npos);
  EXPECT_TRUE(ledger().Snapshot().holds.empty());
}

// C5: the server's own resync is refused where a doubt is about another
// robot, which the car's pose cannot settle; an operator's is not.
TEST_F(ResyncRulesTest, Automatic_RefusedWhileAnythingOfTheCarIsInDoubt) {
  // car-a resyncs by hello on 6 after a grant it was not driving: 2 stays
  // in doubt (rule P1), then it goes off its path standing on 6.
  const Epoch first = Enter("car-a", 2);
  auto r = ledger().Reserve({"car-a", first, {2, 6, 5}, false});
  ASSERT_TRUE(r.ok() && r->kind == ReserveOutcome::Kind::kGranted);
  auto resumed = ledger().Attach("car-a", 1, 1);  // robot 1, not 0: elsewhere
  ASSERT_TRUE(resumed.ok()) << resumed.status().ToString();
  ASSERT_FALSE(resumed->in_doubt.empty());
  ASSERT_TRUE(ledger().FollowPose("car-a", resumed->epoch, {1, 6}, "off_path").ok());
  const State before = Now();
  auto automatic = ledger().ResyncCar(Order(resumed->epoch, 1, Point{20, 20}, true));
  ASSERT_FALSE(automatic.ok());
  EXPECT_EQ(automatic.status().code(), Code::kFailedPrecondition);
  EXPECT_NE(automatic.status().message().find("position of car-a is in doubt (vertices 2,5,6)"),
            std::string::npos)
      << automatic.status().message();
  EXPECT_EQ(Now(), before);
  // The operator confirms: everything else goes.
  auto by_operator = ledger().ResyncCar(Order(resumed->epoch, 1, Point{20, 20}));
  ASSERT_TRUE(by_operator.ok()) << by_operator.status().ToString();
  EXPECT_EQ(by_operator->released, (std::vector<VertexId>{2, 5, 6}));
  EXPECT_EQ(Holds(), (std::map<VertexId, std::pair<std::string, HoldKind>>{
                         {1, {"car-a", HoldKind::kOccupied}}}));
}

TEST_F(ResyncRulesTest, Automatic_AllowedWhenNothingIsInDoubt) {
  const Epoch a = OffPathNear7();
  auto done = ledger().ResyncCar(Order(a, 7, Point{60, 40}, true));
  ASSERT_TRUE(done.ok()) << done.status().ToString();
  EXPECT_EQ(done->released, (std::vector<VertexId>{6, 10}));
  const std::vector<AuditRecord> rows = Rows("resync");
  ASSERT_FALSE(rows.empty());
  EXPECT_EQ(rows.back().detail.rfind("epoch=1 by=server x=60.00 y=40.00 distance=0.00", 0), 0u)
      << rows.back().detail;
}

// The replay reads a resync row's "in_doubt=" list: an operator's reason
// cannot forge one.
TEST_F(ResyncRulesTest, AReasonCannotForgeTheDoubtList) {
  const Epoch a = OffPathNear7();
  ResyncOrder order = Order(a, 7, Point{60, 40});
  order.reason = "in_doubt=3,4 path=1,2";
  ASSERT_TRUE(ledger().ResyncCar(order).ok());
  // TearDown replays the log against the holds table.
}

// C2: a repeated OFF_PATH report writes no "occupy" row for what the car
// already occupies.
TEST_F(ResyncRulesTest, RepeatedOffPathReportWritesNoOccupyRowsAgain) {
  const Epoch a = OffPathNear7();
  const std::size_t occupy_rows = Rows("occupy").size();
  auto again = ledger().FollowPose("car-a", a, {6, 7}, "off_path");
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_TRUE(again->taken.empty());
  EXPECT_TRUE(again->kept.empty());
  EXPECT_EQ(Rows("occupy").size(), occupy_rows);
  // A new vertex at the pose is still taken.
  auto moved = ledger().FollowPose("car-a", a, {7, 8}, "off_path");
  ASSERT_TRUE(moved.ok());
  EXPECT_EQ(moved->taken, std::vector<VertexId>{8});
  EXPECT_EQ(Rows("occupy").size(), occupy_rows + 1);
}

}  // namespace
}  // namespace valet
