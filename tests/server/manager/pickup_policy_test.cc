// The pick-up policies (issue 34): the manager reacts to a reopened pick-up
// vertex, the periodic check catches what no event announced, "any car" is
// the nearest, and cars stage next to a busy pick-up vertex.
//
// The staging lot, y up:
//
//        4 (far spot)
//   1 ── 2 ───────────── 3 (far spot)
//        │  ╲
//        6   7 (a spot beside the pick-up)
//      (pick-up)
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/server/manager/fake_fleet.h"

namespace valet::manager_testing {
namespace {

using ::testing::HasSubstr;

Lot StagingLot() {
  auto v = [](VertexId id, double x, double y, Role role, std::vector<VertexId> next) {
    return Vertex{id, Point{x, y}, role, std::move(next)};
  };
  auto lot = Lot::Build("staging",
                        {v(1, 0, 0, Role::kDropoff, {2}), v(2, 10, 0, Role::kNone, {1, 3, 4, 6, 7}),
                         v(3, 40, 0, Role::kParking, {2}), v(4, 40, 10, Role::kParking, {2}),
                         v(6, 10, -10, Role::kPickup, {2}), v(7, 15, -5, Role::kParking, {2})},
                        Policy{});
  EXPECT_TRUE(lot.ok()) << lot.status().ToString();
  return std::move(lot).value();
}

ManagerOptions WithPolicy(PickupPolicy policy, std::int64_t sweep_ms = 5000) {
  ManagerOptions options;
  options.pickup_policy = policy;
  options.sweep_ms = sweep_ms;
  return options;
}

class PickupPolicyTest : public ::testing::Test {
 protected:
  void Start(ManagerOptions options) {
    manager_ = std::make_unique<ParkingManager>(lot_, fleet_, [this] { return now_; }, options);
  }
  // A car standing parked on `spot`.
  void Parked(const std::string& car, VertexId spot) {
    fleet_.Stand(car, spot);
    manager_->OnEntered(car, 1, spot, 0.95, false);
    ASSERT_EQ(manager_->PhaseOf(car), Phase::kParked);
    now_ += 1000;
  }
  const AuditRow* DispatchOf(const std::string& car) const {
    for (auto it = fleet_.audit.rbegin(); it != fleet_.audit.rend(); ++it) {
      if (it->kind == "dispatch" && it->car_id == car) return &*it;
    }
    return nullptr;
  }

  Lot lot_ = StagingLot();
  std::int64_t now_ = 1000;
  FakeFleet fleet_;
  std::unique_ptr<ParkingManager> manager_;
};

// The report of issue 34: UnblockVertex on the pick-up vertex served nobody.
TEST_F(PickupPolicyTest, AQueuedPickUpGoesTheMomentItsVertexReopens) {
  for (PickupPolicy policy : {PickupPolicy::kBaseline, PickupPolicy::kNearest}) {
    fleet_ = FakeFleet();
    Start(WithPolicy(policy, /*sweep_ms=*/0));
    Parked("car-a", 7);  // nearer than any spot: nothing stages
    fleet_.Hold(6);  // an operator block
    auto asked = manager_->RequestPickup(std::nullopt);
    ASSERT_TRUE(asked.ok());
    ASSERT_EQ(asked->position, 1);
    fleet_.Free(6);
    manager_->OnLotChanged();  // the unblock row committed
    EXPECT_EQ(manager_->PhaseOf("car-a"), Phase::kToPickup);
    EXPECT_EQ(fleet_.TargetOf("car-a"), 6);
    EXPECT_TRUE(manager_->pickups().empty());
  }
}

TEST_F(PickupPolicyTest, ThePeriodicCheckServesWhatNoEventAnnouncedAndSaysSo) {
  Start(WithPolicy(PickupPolicy::kNearest, /*sweep_ms=*/5000));
  Parked("car-a", 7);
  fleet_.Hold(6);
  ASSERT_TRUE(manager_->RequestPickup(std::nullopt).ok());
  ASSERT_TRUE(manager_->NextDeadline().has_value());
  fleet_.Free(6);  // ... and nobody tells the manager
  now_ = *manager_->NextDeadline() - 1;
  manager_->Tick();
  EXPECT_EQ(manager_->PhaseOf("car-a"), Phase::kParked) << "the check ran early";
  now_ = *manager_->NextDeadline();
  manager_->Tick();
  EXPECT_EQ(manager_->PhaseOf("car-a"), Phase::kToPickup);
  EXPECT_EQ(manager_->sweep_dispatches(), 1u);
  const AuditRow* row = DispatchOf("car-a");
  ASSERT_NE(row, nullptr);
  EXPECT_THAT(row->detail, HasSubstr("found by the periodic check"));
  // Nothing waits any more: the check sleeps.
  EXPECT_FALSE(manager_->NextDeadline().has_value());
}

TEST_F(PickupPolicyTest, WithoutTheCheckNothingIsTimedWhileAPickUpWaits) {
  Start(WithPolicy(PickupPolicy::kNearest, /*sweep_ms=*/0));
  Parked("car-a", 7);
  fleet_.Hold(6);
  ASSERT_TRUE(manager_->RequestPickup(std::nullopt).ok());
  EXPECT_FALSE(manager_->NextDeadline().has_value());
}

TEST_F(PickupPolicyTest, AnyCarIsTheNearestNotTheOneParkedLongest) {
  Start(WithPolicy(PickupPolicy::kNearest));
  Parked("car-far", 3);   // parked first, 40 units of driving away
  Parked("car-near", 7);  // beside the pick-up vertex
  auto pickup = manager_->RequestPickup(std::nullopt);
  ASSERT_TRUE(pickup.ok());
  EXPECT_EQ(pickup->car_id, "car-near");
}

TEST_F(PickupPolicyTest, TheBaselineStillTakesTheCarParkedLongest) {
  Start(WithPolicy(PickupPolicy::kBaseline));
  Parked("car-far", 3);
  Parked("car-near", 7);
  auto pickup = manager_->RequestPickup(std::nullopt);
  ASSERT_TRUE(pickup.ok());
  EXPECT_EQ(pickup->car_id, "car-far");
}

TEST_F(PickupPolicyTest, TheNextCarStagesBesideABusyPickUpAndIsHandedOverFromThere) {
  Start(WithPolicy(PickupPolicy::kNearest));
  Parked("car-a", 3);
  Parked("car-b", 4);
  auto first = manager_->RequestPickup(std::nullopt);
  auto second = manager_->RequestPickup(std::nullopt);
  ASSERT_TRUE(first.ok() && second.ok());
  EXPECT_EQ(first->car_id, "car-a");
  ASSERT_EQ(second->position, 1);
  // The pick-up vertex is car-a's target: car-b drives to the spot beside it.
  EXPECT_EQ(fleet_.TargetOf("car-b"), 7);
  EXPECT_EQ(manager_->PhaseOf("car-b"), Phase::kToParking);
  const AuditRow* stage = DispatchOf("car-b");
  ASSERT_NE(stage, nullptr);
  EXPECT_THAT(stage->detail, HasSubstr("stage for pick-up request " +
                                       std::to_string(second->pickup_id)));
  fleet_.Drive(*manager_, "car-b");
  EXPECT_EQ(manager_->PhaseOf("car-b"), Phase::kParked);
  fleet_.Drive(*manager_, "car-a");
  ASSERT_EQ(manager_->PhaseOf("car-a"), Phase::kHandedOver);
  EXPECT_EQ(fleet_.TargetOf("car-b"), 7) << "no second car goes while the hand-over lasts";
  fleet_.DriveOff(*manager_, "car-a");
  EXPECT_EQ(manager_->PhaseOf("car-b"), Phase::kToPickup);
  EXPECT_EQ(fleet_.TargetOf("car-b"), 6);
  EXPECT_THAT(DispatchOf("car-b")->detail, HasSubstr("from its staging spot"));
}

TEST_F(PickupPolicyTest, StagingNeverTakesASpotThatIsHeldAndStagesOneCarPerPickUpVertex) {
  Start(WithPolicy(PickupPolicy::kNearest));
  Parked("car-a", 3);
  Parked("car-b", 4);
  fleet_.Stand("car-c", 1);  // at drop-off, on no mission
  manager_->OnEntered("car-c", 1, 1, 0.9, false);
  fleet_.Hold(7);            // the spot beside the pick-up is taken
  fleet_.Hold(6);            // and the pick-up vertex is busy
  ASSERT_TRUE(manager_->RequestPickup(std::nullopt).ok());
  ASSERT_TRUE(manager_->RequestPickup(std::nullopt).ok());
  EXPECT_TRUE(fleet_.dispatched.empty()) << "staged where they stand: no free spot is nearer";
  fleet_.Free(7);
  manager_->OnLotChanged();
  // One pick-up vertex: one car stages, the nearer of the two.
  ASSERT_EQ(fleet_.dispatched.size(), 1u);
  EXPECT_EQ(fleet_.dispatched[0].second, 7);
}

TEST_F(PickupPolicyTest, TheBaselineNeverStages) {
  Start(WithPolicy(PickupPolicy::kBaseline));
  Parked("car-a", 3);
  Parked("car-b", 4);
  fleet_.Hold(6);
  ASSERT_TRUE(manager_->RequestPickup(std::nullopt).ok());
  ASSERT_TRUE(manager_->RequestPickup(std::nullopt).ok());
  EXPECT_TRUE(fleet_.dispatched.empty());
}

// Found by the liveness test: an operator drove a car onto the pick-up
// vertex and left it there. Nobody could be served (every car sent would wait
// for the vertex it holds) and nothing moved it.
TEST_F(PickupPolicyTest, ACarLeftOnThePickUpVertexIsHandedOverWhereItStands) {
  for (PickupPolicy policy : {PickupPolicy::kBaseline, PickupPolicy::kNearest}) {
    fleet_ = FakeFleet();
    Start(WithPolicy(policy));
    Parked("car-far", 3);
    fleet_.Stand("car-on-4", 6);
    manager_->OnEntered("car-on-4", 1, 6, 0.9, false);
    EXPECT_EQ(manager_->PhaseOf("car-on-4"), Phase::kParked) << "ready, as a parked car";
    auto pickup = manager_->RequestPickup(std::nullopt);
    ASSERT_TRUE(pickup.ok());
    EXPECT_EQ(manager_->PhaseOf("car-on-4"), Phase::kHandedOver);
    EXPECT_TRUE(fleet_.WasTold("car-on-4", CarCommand::kHandOver));
    EXPECT_EQ(fleet_.TargetOf("car-on-4"), 0) << "no drive: it is there";
    EXPECT_EQ(manager_->PhaseOf("car-far"), Phase::kParked);
    EXPECT_TRUE(manager_->pickups().empty());
  }
}

TEST(MayUnblockDecisions, NamesTheLedgerRowsNoCarReportCarries) {
  for (AuditKind kind : {AuditKind::kUnblock, AuditKind::kForceRelease, AuditKind::kLeave,
                         AuditKind::kWithdraw, AuditKind::kResume}) {
    EXPECT_TRUE(MayUnblockDecisions(kind)) << kind;
  }
  // Car reports reach the manager on their own; the manager's own rows are its decisions.
  for (AuditKind kind : {AuditKind::kGrant, AuditKind::kRelease, AuditKind::kBlock,
                         AuditKind::kDispatch, AuditKind::kPickupQueued}) {
    EXPECT_FALSE(MayUnblockDecisions(kind)) << kind;
  }
}

}  // namespace
}  // namespace valet::manager_testing
