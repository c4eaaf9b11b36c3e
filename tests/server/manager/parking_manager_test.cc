// The parking manager's policy on a small lot, with an in-memory fleet and a
// clock the test moves: drop-off, charging, pick-up, hand-over, the ordered
// shutdown. No gRPC, no sleeps.
//
//            4 (parking)   5 (charging)
//                  \       /
//   1 (drop-off) —— 2 (lane) —— 3 (parking)
//                      |
//                  6 (pick-up)
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server/manager/parking_manager.h"
#include "tests/server/manager/fake_fleet.h"

namespace valet::manager_testing {
namespace {

using ::testing::ElementsAre;

Lot SmallLot(Policy policy = {}) {
  auto v = [](VertexId id, double x, double y, Role role, std::vector<VertexId> next) {
    return Vertex{id, Point{x, y}, role, std::move(next)};
  };
  auto lot = Lot::Build("small",
                        {v(1, 0, 0, Role::kDropoff, {2}), v(2, 10, 0, Role::kNone, {1, 3, 4, 5, 6}),
                         v(3, 20, 0, Role::kParking, {2}), v(4, 20, 10, Role::kParking, {2}),
                         v(5, 10, 10, Role::kCharging, {2}), v(6, 10, -10, Role::kPickup, {2})},
                        policy);
  EXPECT_TRUE(lot.ok()) << lot.status().ToString();
  return std::move(lot).value();
}

class ParkingManagerTest : public ::testing::Test {
 protected:
  explicit ParkingManagerTest(ManagerOptions options = {false, 5000}) {
    Policy policy;
    policy.battery_low = 0.3;
    policy.battery_charged = 0.9;
    policy.obstruction_timeout_s = 10;
    lot_ = std::make_unique<Lot>(SmallLot(policy));
    manager_ = std::make_unique<ParkingManager>(*lot_, fleet_, [this] { return now_; }, options);
  }

  // A car opens its session standing on `vertex`.
  void Enter(const std::string& car, VertexId vertex, double battery) {
    fleet_.Stand(car, vertex);
    manager_->OnEntered(car, 1, vertex, battery, false);
  }
  // Dropped off at 1 and driven to where the manager sent it.
  void Park(const std::string& car, double battery = 0.8) {
    Enter(car, 1, battery);
    ASSERT_TRUE(manager_->DropOff(car).ok());
    fleet_.Drive(*manager_, car);
  }
  Phase PhaseOf(const std::string& car) { return manager_->PhaseOf(car).value(); }

  std::int64_t now_ = 1000;
  FakeFleet fleet_;
  std::unique_ptr<Lot> lot_;
  std::unique_ptr<ParkingManager> manager_;
};

// ---- Drop-off

TEST_F(ParkingManagerTest, DropOff_LowBattery_GoesToAFreeChargingStation) {
  Enter("car-a", 1, 0.2);
  auto out = manager_->DropOff("car-a");
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  EXPECT_EQ(out->phase, Phase::kToCharging);
  EXPECT_EQ(out->target, 5);
  EXPECT_EQ(fleet_.TargetOf("car-a"), 5);
  EXPECT_THAT(fleet_.Kinds(), ElementsAre("dropoff", "dispatch"));
  EXPECT_EQ(fleet_.Last("dispatch")->vertex, 5);
}

TEST_F(ParkingManagerTest, DropOff_EnoughBattery_GoesToTheNearestFreeParkingSpot) {
  Enter("car-a", 1, 0.3);  // not below battery_low
  auto out = manager_->DropOff("car-a");
  ASSERT_TRUE(out.ok());
  EXPECT_EQ(out->phase, Phase::kToParking);
  EXPECT_EQ(out->target, 3);  // 20 away; 4 is 22.4
}

TEST_F(ParkingManagerTest, DropOff_LowBatteryButChargerBusy_GoesToParking) {
  fleet_.Hold(5);
  Enter("car-a", 1, 0.1);
  auto out = manager_->DropOff("car-a");
  ASSERT_TRUE(out.ok());
  EXPECT_EQ(out->phase, Phase::kToParking);
  EXPECT_EQ(out->target, 3);
}

TEST_F(ParkingManagerTest, DropOff_ATargetOfAnotherMissionIsNotFree) {
  Enter("car-a", 1, 0.8);
  ASSERT_TRUE(manager_->DropOff("car-a").ok());
  ASSERT_EQ(fleet_.TargetOf("car-a"), 3);
  // car-a's reservation still waits (3 not held yet), and it has left 1.
  fleet_.Free(3);
  fleet_.Free(1);
  fleet_.car("car-a").ahead.clear();
  fleet_.car("car-a").vertex = 2;
  Enter("car-c", 1, 0.8);
  auto out = manager_->DropOff("car-c");
  ASSERT_TRUE(out.ok());
  EXPECT_EQ(out->target, 4);
}

TEST_F(ParkingManagerTest, DropOff_NothingFree_WaitsAtDropOffTellsTheOperatorAndGoesWhenASpotFrees) {
  fleet_.Hold(3);
  fleet_.Hold(4);
  fleet_.Hold(5);
  Enter("car-a", 1, 0.1);
  auto out = manager_->DropOff("car-a");
  ASSERT_TRUE(out.ok());
  EXPECT_EQ(out->phase, Phase::kAwaitingSpace);
  EXPECT_TRUE(fleet_.dispatched.empty());
  const AuditRow* wait = fleet_.Last("dropoff_wait");
  ASSERT_NE(wait, nullptr);
  EXPECT_EQ(wait->car_id, "car-a");
  EXPECT_THAT(wait->detail, ::testing::HasSubstr("no free charging station or parking spot"));
  // A second drop-off asks again: still nowhere, no second notice.
  ASSERT_TRUE(manager_->DropOff("car-a").ok());
  EXPECT_EQ(fleet_.Count("dropoff_wait"), 1);
  // A parking spot frees (its car left it): the waiting car goes there.
  fleet_.Stand("car-x", 4);
  fleet_.DriveOff(*manager_, "car-x");
  EXPECT_EQ(PhaseOf("car-a"), Phase::kToParking);
  EXPECT_EQ(fleet_.TargetOf("car-a"), 4);
}

TEST_F(ParkingManagerTest, DropOff_RefusesUnknownDisconnectedAndMisplacedCars) {
  EXPECT_EQ(manager_->DropOff("ghost").status().code(), Code::kNotFound);
  Enter("car-a", 3, 0.8);
  auto misplaced = manager_->DropOff("car-a");
  EXPECT_EQ(misplaced.status().code(), Code::kFailedPrecondition);
  EXPECT_THAT(misplaced.status().message(), ::testing::HasSubstr("stands on vertex 3 (parking)"));
  Enter("car-b", 1, 0.8);
  fleet_.car("car-b").connected = false;
  EXPECT_EQ(manager_->DropOff("car-b").status().code(), Code::kFailedPrecondition);
}

TEST_F(ParkingManagerTest, DropOff_AFailedDispatchIsAuditedAndReturned) {
  fleet_.refuse_dispatch = Status::FailedPrecondition("no path");
  Enter("car-a", 1, 0.8);
  auto out = manager_->DropOff("car-a");
  EXPECT_EQ(out.status().code(), Code::kFailedPrecondition);
  ASSERT_NE(fleet_.Last("dispatch_failed"), nullptr);
  EXPECT_EQ(PhaseOf("car-a"), Phase::kIdle);
}

TEST_F(ParkingManagerTest, OperatorMode_ACarEnteringAtDropOffWaitsForAdminDropOff) {
  Enter("car-a", 1, 0.8);
  EXPECT_TRUE(fleet_.dispatched.empty());
  EXPECT_EQ(PhaseOf("car-a"), Phase::kIdle);
}

class AutoDropOffTest : public ParkingManagerTest {
 protected:
  AutoDropOffTest() : ParkingManagerTest(ManagerOptions{true, 5000}) {}
};

TEST_F(AutoDropOffTest, ACarEnteringAtDropOffIsDroppedOffAtOnce) {
  Enter("car-a", 1, 0.8);
  EXPECT_EQ(fleet_.TargetOf("car-a"), 3);
  EXPECT_EQ(fleet_.Last("dropoff")->detail, "by=car battery=0.80");
}

TEST_F(AutoDropOffTest, ACarThatDrivesToDropOffIsDroppedOffWhenItStands) {
  Enter("car-a", 2, 0.1);
  fleet_.car("car-a").ahead = {1};  // e.g. sent there by an operator
  fleet_.Drive(*manager_, "car-a");
  EXPECT_EQ(fleet_.TargetOf("car-a"), 5);
}

// ---- Charging

TEST_F(ParkingManagerTest, Charging_ChargesOnArrivalThenParksWhenCharged) {
  Enter("car-a", 1, 0.2);
  ASSERT_TRUE(manager_->DropOff("car-a").ok());
  fleet_.Drive(*manager_, "car-a");
  EXPECT_EQ(PhaseOf("car-a"), Phase::kCharging);
  EXPECT_TRUE(fleet_.WasTold("car-a", CarCommand::kCharge));
  EXPECT_EQ(fleet_.Last("charge_start")->vertex, 5);
  manager_->OnBattery("car-a", 0.89);
  EXPECT_EQ(PhaseOf("car-a"), Phase::kCharging);
  manager_->OnBattery("car-a", 0.9);
  EXPECT_NE(fleet_.Last("charged"), nullptr);
  EXPECT_EQ(PhaseOf("car-a"), Phase::kToParking);
  EXPECT_EQ(fleet_.TargetOf("car-a"), 4);  // 10 from the charger; 3 is 14.1
  fleet_.Drive(*manager_, "car-a");
  EXPECT_EQ(PhaseOf("car-a"), Phase::kParked);
}

TEST_F(ParkingManagerTest, Charging_GoesStraightToPickUpWhenAUserWaits) {
  Enter("car-a", 1, 0.2);
  ASSERT_TRUE(manager_->DropOff("car-a").ok());
  fleet_.Drive(*manager_, "car-a");
  auto pickup = manager_->RequestPickup(std::string("car-a"));
  ASSERT_TRUE(pickup.ok());
  EXPECT_EQ(pickup->position, 1);  // still charging: queued
  EXPECT_NE(fleet_.Last("pickup_queued"), nullptr);
  manager_->OnBattery("car-a", 0.95);
  EXPECT_EQ(PhaseOf("car-a"), Phase::kToPickup);
  EXPECT_EQ(fleet_.TargetOf("car-a"), 6);
  EXPECT_TRUE(manager_->pickups().empty());
}

TEST_F(ParkingManagerTest, Charging_AChargedCarRestsAtTheChargerWhenParkingIsFull) {
  fleet_.Hold(3);
  fleet_.Hold(4);
  Enter("car-a", 1, 0.2);
  ASSERT_TRUE(manager_->DropOff("car-a").ok());
  fleet_.Drive(*manager_, "car-a");
  manager_->OnBattery("car-a", 0.9);
  EXPECT_EQ(PhaseOf("car-a"), Phase::kCharged);
  // It is ready: a user asking for any car gets it.
  auto pickup = manager_->RequestPickup(std::nullopt);
  ASSERT_TRUE(pickup.ok());
  EXPECT_EQ(pickup->car_id, "car-a");
  EXPECT_EQ(pickup->pickup_vertex, 6);
}

// ---- Stalls

TEST_F(ParkingManagerTest, MakeRoom_EveryParkingSpotTaken_TheBlockerChargesAsideAtAFreeStation) {
  Park("car-a");  // -> 3
  Park("car-b");  // -> 4: every parking spot is taken
  Enter("car-x", 2, 0.8);  // an operator's car on the lane, sent to 3
  fleet_.Stall("car-x", {2, 3}, "car-a", 3);
  manager_->OnStall();
  EXPECT_EQ(fleet_.TargetOf("car-a"), 5);
  EXPECT_EQ(PhaseOf("car-a"), Phase::kToCharging);
  const AuditRow* row = fleet_.Last("make_room");
  ASSERT_NE(row, nullptr);
  EXPECT_EQ(row->car_id, "car-a");
  EXPECT_EQ(row->vertex, 5);
  EXPECT_EQ(fleet_.Count("make_room_failed"), 0);
}

// ---- Pick-up and hand-over

TEST_F(ParkingManagerTest, Pickup_AReadyCarIsSentHandsOverAndLeavesWhenDrivenAway) {
  Park("car-a");
  ASSERT_EQ(PhaseOf("car-a"), Phase::kParked);
  auto pickup = manager_->RequestPickup(std::string("car-a"));
  ASSERT_TRUE(pickup.ok());
  EXPECT_EQ(pickup->car_id, "car-a");
  EXPECT_EQ(pickup->position, 0);
  fleet_.Drive(*manager_, "car-a");
  EXPECT_EQ(PhaseOf("car-a"), Phase::kHandedOver);
  EXPECT_TRUE(fleet_.WasTold("car-a", CarCommand::kHandOver));
  EXPECT_EQ(fleet_.Last("handover")->vertex, 6);
  EXPECT_TRUE(fleet_.left.empty());
  fleet_.DriveOff(*manager_, "car-a");
  EXPECT_THAT(fleet_.left, ElementsAre("car-a"));
  EXPECT_FALSE(manager_->PhaseOf("car-a").has_value());
}

TEST_F(ParkingManagerTest, Pickup_TheSessionClosingAfterHandOverIsTheUserDrivingAway) {
  Park("car-a");
  ASSERT_TRUE(manager_->RequestPickup(std::string("car-a")).ok());
  fleet_.Drive(*manager_, "car-a");
  manager_->OnSessionEnded("car-a", 1, "stream closed");
  EXPECT_THAT(fleet_.left, ElementsAre("car-a"));
}

TEST_F(ParkingManagerTest, Pickup_ALostCarThatWasNotHandedOverStaysInTheLot) {
  Park("car-a");
  manager_->OnSessionEnded("car-a", 1, "stream closed");
  EXPECT_TRUE(fleet_.left.empty());
  EXPECT_EQ(PhaseOf("car-a"), Phase::kParked);
  fleet_.car("car-a").connected = false;
  auto pickup = manager_->RequestPickup(std::nullopt);
  ASSERT_TRUE(pickup.ok());
  EXPECT_EQ(pickup->position, 1);  // a lost car is not ready
}

TEST_F(ParkingManagerTest, Pickup_RequestsQueueFifoAndAreServedAsPickUpFrees) {
  Park("car-a");  // → 3
  Park("car-b");  // → 4
  auto first = manager_->RequestPickup(std::nullopt);
  auto second = manager_->RequestPickup(std::nullopt);
  auto third = manager_->RequestPickup(std::nullopt);
  ASSERT_TRUE(first.ok() && second.ok() && third.ok());
  EXPECT_EQ(first->car_id, "car-a");  // parked longest
  EXPECT_EQ(second->position, 1);     // the one pick-up vertex is targeted
  EXPECT_EQ(third->position, 2);
  fleet_.Drive(*manager_, "car-a");
  EXPECT_TRUE(fleet_.dispatched.back().first == "car-a");  // 6 still held by car-a
  fleet_.DriveOff(*manager_, "car-a");
  // The second request is served by the remaining car; the third waits for one.
  EXPECT_EQ(PhaseOf("car-b"), Phase::kToPickup);
  EXPECT_EQ(manager_->pickups().requests().size(), 1u);
  EXPECT_EQ(manager_->pickups().requests().front().id, third->pickup_id);
  fleet_.Drive(*manager_, "car-b");
  fleet_.DriveOff(*manager_, "car-b");
  Park("car-c");
  EXPECT_EQ(PhaseOf("car-c"), Phase::kToPickup);
  EXPECT_TRUE(manager_->pickups().empty());
}

TEST_F(ParkingManagerTest, Pickup_AnyCarNeverTakesOneAnotherUserAskedFor) {
  Park("car-a");
  Park("car-b");
  fleet_.Hold(6);  // pick-up busy
  auto named = manager_->RequestPickup(std::string("car-a"));
  auto any = manager_->RequestPickup(std::nullopt);
  ASSERT_TRUE(named.ok() && any.ok());
  EXPECT_EQ(named->position, 1);
  EXPECT_EQ(any->position, 2);
  fleet_.Free(6);
  manager_->OnDeparted("someone", 6);
  EXPECT_EQ(PhaseOf("car-a"), Phase::kToPickup);
  EXPECT_EQ(PhaseOf("car-b"), Phase::kParked);  // waits for the pick-up vertex
}

TEST_F(ParkingManagerTest, Pickup_RefusesUnknownCarsAndDuplicates) {
  EXPECT_EQ(manager_->RequestPickup(std::string("ghost")).status().code(), Code::kNotFound);
  Enter("car-a", 2, 0.8);
  fleet_.car("car-a").ahead = {5};  // driving: not ready
  ASSERT_TRUE(manager_->RequestPickup(std::string("car-a")).ok());
  EXPECT_EQ(manager_->RequestPickup(std::string("car-a")).status().code(),
            Code::kFailedPrecondition);
}

TEST_F(ParkingManagerTest, OperatorSendCar_TakesAParkedCarOffItsMission) {
  Park("car-a");
  Park("car-b");
  manager_->OnOperatorDispatch("car-a", 1);
  EXPECT_EQ(fleet_.Last("mission_cancelled")->detail,
            "mission=parked reason=operator SendCar to 1");
  EXPECT_EQ(PhaseOf("car-a"), Phase::kIdle);
  auto pickup = manager_->RequestPickup(std::nullopt);
  ASSERT_TRUE(pickup.ok());
  EXPECT_EQ(pickup->car_id, "car-b");  // car-a parked longer, but an operator has it
}

// ---- Obstruction escalation and the ordered shutdown

TEST_F(ParkingManagerTest, Obstruction_ThatClearsBeforeTheTimeoutStopsNothing) {
  Park("car-a");
  manager_->OnObstruction("car-a", 3, false);
  now_ += 9000;
  manager_->Tick();
  manager_->OnObstruction("car-a", 3, true);
  now_ += 60000;
  manager_->Tick();
  EXPECT_FALSE(manager_->shutting_down());
  EXPECT_FALSE(manager_->NextDeadline().has_value());
}

TEST_F(ParkingManagerTest, Obstruction_LongerThanTheTimeoutShutsTheLotDownInOrder) {
  Park("car-a");                       // at rest on 3
  Enter("car-b", 1, 0.8);
  ASSERT_TRUE(manager_->DropOff("car-b").ok());
  fleet_.car("car-b").ahead = {2, 4};  // in motion
  Enter("car-c", 2, 0.8);
  fleet_.car("car-c").ahead = {5};
  manager_->OnObstruction("car-c", 5, false);
  fleet_.car("car-c").halted = true;
  const std::int64_t started = now_;
  EXPECT_EQ(manager_->NextDeadline(), started + 10001);
  now_ = started + 10000;  // exactly the timeout: not longer
  manager_->Tick();
  EXPECT_FALSE(manager_->shutting_down());
  now_ = started + 10001;
  manager_->Tick();
  ASSERT_TRUE(manager_->shutting_down());
  EXPECT_EQ(fleet_.stop_new_grants, 1);
  const AuditRow* begin = fleet_.Last("shutdown_begin");
  ASSERT_NE(begin, nullptr);
  EXPECT_THAT(begin->detail, ::testing::HasSubstr("cause=obstruction"));
  EXPECT_THAT(begin->detail, ::testing::HasSubstr("car-c obstructed at vertex 5"));
  // Cars in motion are told to stop at their next vertex; nobody is told to
  // shut down while one still moves.
  EXPECT_TRUE(fleet_.WasTold("car-b", CarCommand::kStopAtNextVertex));
  EXPECT_TRUE(fleet_.WasTold("car-c", CarCommand::kStopAtNextVertex));
  EXPECT_FALSE(fleet_.WasTold("car-a", CarCommand::kStopAtNextVertex));
  EXPECT_FALSE(fleet_.WasTold("car-a", CarCommand::kShutdown));
  EXPECT_EQ(fleet_.lot_stopped, 0);
  // No new missions meanwhile.
  EXPECT_EQ(manager_->RequestPickup(std::nullopt).status().code(), Code::kFailedPrecondition);
  // car-b answers and reaches its next vertex, where its grant now ends.
  fleet_.car("car-b").ahead = {2};
  manager_->OnStopping("car-b", 2);
  EXPECT_EQ(fleet_.lot_stopped, 0);
  fleet_.car("car-b").ahead.clear();
  fleet_.car("car-b").vertex = 2;
  manager_->OnArrived("car-b", 2);
  EXPECT_EQ(fleet_.lot_stopped, 1);
  for (const char* car : {"car-a", "car-b", "car-c"}) {
    EXPECT_TRUE(fleet_.WasTold(car, CarCommand::kShutdown)) << car;
  }
  const AuditRow* done = fleet_.Last("shutdown_done");
  ASSERT_NE(done, nullptr);
  EXPECT_THAT(done->detail, ::testing::HasSubstr("at_rest=car-a@3,car-b@2"));
  EXPECT_THAT(done->detail, ::testing::HasSubstr("halted=car-c@2"));
  EXPECT_THAT(done->detail, ::testing::HasSubstr("not_at_rest=-"));
  EXPECT_TRUE(manager_->stopped());
}

TEST_F(ParkingManagerTest, Shutdown_ByTheOperatorWhileACarWaitsOnAnObstacle) {
  Park("car-a");
  Enter("car-b", 2, 0.8);
  fleet_.car("car-b").ahead = {4};
  manager_->OnObstruction("car-b", 4, false);
  fleet_.car("car-b").halted = true;
  now_ += 2000;
  auto out = manager_->Shutdown("fire drill");
  ASSERT_TRUE(out.ok());
  EXPECT_EQ(out->cars_connected, 2);
  EXPECT_THAT(out->stopping, ElementsAre("car-b"));
  // The obstructed car stands still: nothing is in motion, the lot stops now.
  EXPECT_EQ(fleet_.lot_stopped, 1);
  EXPECT_TRUE(fleet_.WasTold("car-b", CarCommand::kShutdown));
  EXPECT_THAT(fleet_.Last("shutdown_begin")->detail, ::testing::HasSubstr("cause=operator reason=fire drill"));
  EXPECT_EQ(manager_->Shutdown("again").status().code(), Code::kFailedPrecondition);
  // The obstruction timer no longer matters.
  now_ += 60000;
  manager_->Tick();
  EXPECT_EQ(fleet_.Count("shutdown_begin"), 1);
}

TEST_F(ParkingManagerTest, Shutdown_TheDeadlineNamesTheCarsThatDidNotComeToRest) {
  Enter("car-a", 1, 0.8);
  ASSERT_TRUE(manager_->DropOff("car-a").ok());
  fleet_.car("car-a").ahead = {2, 3};
  Enter("car-l", 4, 0.8);
  fleet_.car("car-l").connected = false;
  auto out = manager_->Shutdown("drill");
  ASSERT_TRUE(out.ok());
  EXPECT_EQ(out->deadline_ms, now_ + 5000);
  EXPECT_EQ(manager_->NextDeadline(), now_ + 5000);
  now_ += 4999;
  manager_->Tick();
  EXPECT_EQ(fleet_.lot_stopped, 0);
  now_ += 1;
  manager_->Tick();
  EXPECT_EQ(fleet_.lot_stopped, 1);
  const AuditRow* done = fleet_.Last("shutdown_done");
  ASSERT_NE(done, nullptr);
  EXPECT_THAT(done->detail, ::testing::HasSubstr("not_at_rest=car-a@1->2 deadline_passed=1"));
  EXPECT_THAT(done->detail, ::testing::HasSubstr("lost=car-l@4"));
  EXPECT_TRUE(fleet_.WasTold("car-a", CarCommand::kShutdown));
  EXPECT_FALSE(fleet_.WasTold("car-l", CarCommand::kShutdown));
}

TEST_F(ParkingManagerTest, Shutdown_CancelsQueuedPickUpsAndRefusesNewMissions) {
  fleet_.Hold(6);
  Park("car-a");
  ASSERT_TRUE(manager_->RequestPickup(std::nullopt).ok());
  ASSERT_TRUE(manager_->Shutdown("drill").ok());
  EXPECT_NE(fleet_.Last("pickup_cancelled"), nullptr);
  EXPECT_TRUE(manager_->pickups().empty());
  Enter("car-b", 1, 0.8);
  EXPECT_EQ(manager_->DropOff("car-b").status().code(), Code::kFailedPrecondition);
}

}  // namespace
}  // namespace valet::manager_testing
