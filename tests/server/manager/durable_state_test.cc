// The manager's durable state (issue 16): the pick-up queue, drop-off waits
// and missions are handed to the port with the audit row that records each
// change, and a new manager resumed from them (a restart) carries on: the
// queue served in the same order, missions finished or sent again.
//
//   1 (drop-off) —— 2 (lane) —— 3, 4, 5 (parking), 6 (pick-up), 7 (charging)
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server/manager/parking_manager.h"
#include "tests/server/manager/fake_fleet.h"

namespace valet::manager_testing {
namespace {

using ::testing::ElementsAre;

Lot StarLot() {
  Policy policy;
  policy.battery_low = 0.3;
  policy.battery_charged = 0.9;
  auto v = [](VertexId id, double x, double y, Role role, std::vector<VertexId> next) {
    return Vertex{id, Point{x, y}, role, std::move(next)};
  };
  auto lot = Lot::Build("star",
                        {v(1, 0, 0, Role::kDropoff, {2}), v(2, 10, 0, Role::kNone, {1, 3, 4, 5, 6, 7}),
                         v(3, 20, 0, Role::kParking, {2}), v(4, 20, 10, Role::kParking, {2}),
                         v(5, 20, -10, Role::kParking, {2}), v(6, 10, -10, Role::kPickup, {2}),
                         v(7, 10, 10, Role::kCharging, {2})},
                        policy);
  EXPECT_TRUE(lot.ok()) << lot.status().ToString();
  return std::move(lot).value();
}

class DurableStateTest : public ::testing::Test {
 protected:
  DurableStateTest() : lot_(StarLot()) { manager_ = NewManager(); }

  std::unique_ptr<ParkingManager> NewManager() {
    return std::make_unique<ParkingManager>(lot_, fleet_, [this] { return now_; });
  }
  void Enter(const std::string& car, VertexId vertex, double battery = 0.8) {
    fleet_.Stand(car, vertex);
    manager_->OnEntered(car, 1, vertex, battery, false);
  }
  // The server restarts on the same database: a new manager resumes what
  // the fleet (the database) holds; the cars reconnect, resumed.
  void Restart(const std::vector<std::string>& reconnecting) {
    const ManagerImage image = fleet_.Image();
    fleet_.DisconnectAll();
    manager_ = NewManager();
    manager_->Resume(image);
    for (const std::string& car : reconnecting) {
      fleet_.Reconnect(car);
      manager_->OnEntered(car, 2, fleet_.car(car).vertex, 0.8, true);
    }
  }
  std::vector<std::string> PickupOrder() const {
    std::vector<std::string> out;
    for (const auto& [car, target] : fleet_.dispatched) {
      if (target == 6) out.push_back(car);
    }
    return out;
  }
  // The car at pick-up is handed over and driven off: pick-up 6 frees.
  void HandOverAndDriveOff(const std::string& car) {
    fleet_.Drive(*manager_, car);
    fleet_.DriveOff(*manager_, car);
  }

  std::int64_t now_ = 1000;
  FakeFleet fleet_;
  Lot lot_;
  std::unique_ptr<ParkingManager> manager_;
};

TEST_F(DurableStateTest, ParkedCarsWriteNoMissionRows) {
  Enter("car-a", 3);
  Enter("car-b", 4);
  EXPECT_EQ(manager_->PhaseOf("car-a"), Phase::kParked);
  EXPECT_TRUE(fleet_.missions.empty());
  EXPECT_EQ(fleet_.saves_alone, 0);
}

TEST_F(DurableStateTest, ThreeQueuedPickUpsAreSavedWithTheirRowsAndServedInOrderAfterARestart) {
  Enter("car-a", 3);
  Enter("car-b", 4);
  Enter("car-c", 5);
  fleet_.Hold(6);  // pick-up busy: every request queues
  for (const char* car : {"car-c", "car-a", "car-b"}) {
    auto r = manager_->RequestPickup(std::string(car));
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    ASSERT_GT(r->position, 0);
    // The queue's new row travels with the row that records the request.
    const AuditRow* asked = fleet_.Last("pickup_request");
    ASSERT_EQ(asked->state.put_pickups.size(), 1u);
    EXPECT_EQ(asked->state.put_pickups[0].pickup_id, r->pickup_id);
    EXPECT_EQ(asked->state.put_pickups[0].car_id, std::string(car));
  }
  EXPECT_EQ(fleet_.pickups.size(), 3u);
  EXPECT_EQ(fleet_.saves_alone, 0);

  Restart({"car-a", "car-b", "car-c"});
  ASSERT_NE(fleet_.Last("manager_resumed"), nullptr);
  EXPECT_EQ(fleet_.Last("manager_resumed")->detail, "missions=0 pickups=3 dropped=0");
  EXPECT_EQ(manager_->pickups().requests().size(), 3u);
  fleet_.Free(6);
  manager_->OnDeparted("someone", 6);
  ASSERT_THAT(PickupOrder(), ElementsAre("car-c"));
  const AuditRow* sent = fleet_.Last("dispatch");
  EXPECT_THAT(sent->state.erase_pickups, ElementsAre(1));  // served: out of the queue, atomically
  ASSERT_EQ(sent->state.put_missions.size(), 1u);
  EXPECT_EQ(sent->state.put_missions[0].phase, "to_pickup");
  EXPECT_EQ(sent->state.put_missions[0].pickup_id, 1);
  HandOverAndDriveOff("car-c");
  HandOverAndDriveOff("car-a");
  HandOverAndDriveOff("car-b");
  EXPECT_THAT(PickupOrder(), ElementsAre("car-c", "car-a", "car-b"));
  EXPECT_TRUE(fleet_.pickups.empty());
  EXPECT_TRUE(fleet_.missions.empty());
  // Ids go on where they were: no request number repeats.
  Enter("car-d", 3);
  auto next = manager_->RequestPickup(std::string("car-d"));
  ASSERT_TRUE(next.ok());
  EXPECT_EQ(next->pickup_id, 4);
}

TEST_F(DurableStateTest, ADropOffWaitResumesAndGoesWhenASpotFrees) {
  fleet_.Hold(3);
  fleet_.Hold(4);
  fleet_.Hold(5);
  Enter("car-d", 1);
  ASSERT_TRUE(manager_->DropOff("car-d").ok());
  ASSERT_EQ(manager_->PhaseOf("car-d"), Phase::kAwaitingSpace);
  const AuditRow* wait = fleet_.Last("dropoff_wait");
  ASSERT_EQ(wait->state.put_missions.size(), 1u);
  EXPECT_EQ(wait->state.put_missions[0].phase, "awaiting_space");

  Restart({"car-d"});
  EXPECT_EQ(manager_->PhaseOf("car-d"), Phase::kAwaitingSpace);
  fleet_.Free(4);
  manager_->OnDeparted("someone", 4);
  EXPECT_EQ(manager_->PhaseOf("car-d"), Phase::kToParking);
  EXPECT_EQ(fleet_.TargetOf("car-d"), 4);
  EXPECT_EQ(fleet_.missions.at("car-d").phase, "to_parking");
}

TEST_F(DurableStateTest, AMissionWhoseGrantSurvivedGoesOn) {
  Enter("car-a", 3);
  ASSERT_TRUE(manager_->RequestPickup(std::string("car-a")).ok());
  ASSERT_EQ(manager_->PhaseOf("car-a"), Phase::kToPickup);
  Restart({"car-a"});
  EXPECT_EQ(manager_->PhaseOf("car-a"), Phase::kToPickup);
  EXPECT_EQ(fleet_.dispatched.size(), 1u);  // not sent twice: its grant is still ahead
  fleet_.Drive(*manager_, "car-a");
  EXPECT_EQ(manager_->PhaseOf("car-a"), Phase::kHandedOver);
  EXPECT_NE(fleet_.Last("handover")->detail.find("pickup=1"), std::string::npos);
}

TEST_F(DurableStateTest, AMissionWhoseGrantIsGoneIsSentAgain) {
  Enter("car-a", 3);
  ASSERT_TRUE(manager_->RequestPickup(std::string("car-a")).ok());
  fleet_.car("car-a").ahead.clear();  // its reservation was withdrawn at restart
  fleet_.Free(6);
  Restart({"car-a"});
  EXPECT_EQ(manager_->PhaseOf("car-a"), Phase::kToPickup);
  ASSERT_EQ(fleet_.dispatched.size(), 2u);
  EXPECT_EQ(fleet_.dispatched.back(), (std::pair<std::string, VertexId>{"car-a", 6}));
  EXPECT_NE(fleet_.Last("dispatch")->detail.find("resumed after a restart"), std::string::npos);
}

TEST_F(DurableStateTest, AMissionThatArrivedWhileTheServerWasDownIsDone) {
  Enter("car-d", 1);
  ASSERT_TRUE(manager_->DropOff("car-d").ok());
  ASSERT_EQ(manager_->PhaseOf("car-d"), Phase::kToParking);
  CarView& c = fleet_.car("car-d");  // it drove on while the server was down
  c.vertex = c.ahead.back();
  c.ahead.clear();
  Restart({"car-d"});
  EXPECT_EQ(manager_->PhaseOf("car-d"), Phase::kParked);
  EXPECT_NE(fleet_.Last("mission_done"), nullptr);
  EXPECT_TRUE(fleet_.missions.empty());
  EXPECT_THAT(fleet_.Last("mission_done")->state.erase_missions, ElementsAre("car-d"));
}

TEST_F(DurableStateTest, AMissionOfACarThatLeftIsDroppedAtResume) {
  Enter("car-a", 3);
  ASSERT_TRUE(manager_->RequestPickup(std::string("car-a")).ok());
  ASSERT_EQ(fleet_.missions.size(), 1u);
  const ManagerImage image = fleet_.Image();
  ASSERT_TRUE(fleet_.Leave("car-a", 1, "gone").ok());
  manager_ = NewManager();
  manager_->Resume(image);
  EXPECT_EQ(manager_->PhaseOf("car-a"), std::nullopt);
  EXPECT_EQ(fleet_.Last("manager_resumed")->detail, "missions=0 pickups=0 dropped=1");
  EXPECT_TRUE(fleet_.missions.empty());
}

TEST_F(DurableStateTest, ADrainingManagerSavesNothing) {
  Enter("car-a", 3);
  fleet_.Hold(6);
  manager_->BeginDrain();
  EXPECT_FALSE(manager_->RequestPickup(std::string("car-a")).ok());
  fleet_.Free(6);
  manager_->OnDeparted("someone", 6);
  EXPECT_TRUE(fleet_.pickups.empty());
  EXPECT_EQ(fleet_.saves_alone, 0);
}

}  // namespace
}  // namespace valet::manager_testing
