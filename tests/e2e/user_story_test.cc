// The paper's user story (docs/design.md) with five cars on seed-16: users drive
// cars onto drop-off one after another, two of them low on battery; the
// manager sends each to charging or parking; the chargers charge them; the
// users ask for all five back, so pick-ups queue at the single pick-up
// vertex; each user drives away. Then an operator shuts the lot down, and
// the database the server leaves behind equals the replay of its audit log
// (checked in TearDown with the safety checks).
#include <set>

#include "tests/e2e/lot_harness.h"

namespace valet::testing {
namespace {

using namespace std::chrono_literals;

class UserStoryTest : public LotHarness {};

TEST_F(UserStoryTest, FiveCarsDropOffChargePickUpAndLeave) {
  constexpr int kCars = 5;
  std::vector<std::array<double, 3>> spawn;
  for (int i = 0; i < kCars; ++i) spawn.push_back(OffLot(i));
  StartLot(spawn, {.dropoff = "auto"});
  const std::set<int> low = {1, 3};

  for (int i = 0; i < kCars; ++i) {
    const std::string car = "car-" + std::to_string(i);
    const auto [x, y, a] = OnVertex(1, 0.785);
    Place(i, x, y, a);  // the user drives onto drop-off
    StartCar(i, {car, low.count(i) ? 0.2 : 0.8});
    auto dispatch = events().WaitAudit("dispatch", car);
    ASSERT_TRUE(dispatch) << car << " was not dispatched from drop-off" << Logs();
    EXPECT_NE(dispatch->detail().find(low.count(i) ? "mission=to_charging" : "mission=to_parking"),
              std::string::npos) << dispatch->detail();
    // The next user drives on once this car is well clear of drop-off: at
    // its next vertex (released at 5 units, a robot needs 7.4 of room).
    ASSERT_TRUE(events().WaitAudit([&](const v1::AuditEvent& e) {
      return e.kind() == "arrive" && e.car_id() == car && e.vertex_id() != 1;
    })) << car << " did not leave drop-off" << Logs();
  }
  for (int i : low) {
    const std::string car = "car-" + std::to_string(i);
    ASSERT_TRUE(events().WaitAudit("charge_start", car)) << Logs();
    ASSERT_TRUE(events().WaitAudit("charged", car)) << car << " did not charge" << Logs();
    ASSERT_TRUE(events().WaitAudit([&](const v1::AuditEvent& e) {
      return e.kind() == "mission_done" && e.car_id() == car &&
             e.detail().find("to_parking") != std::string::npos;
    })) << car << " did not park after charging" << Logs();
  }

  // Every user asks for their car at once: one pick-up vertex, so they queue.
  int queued = 0;
  for (int i = 0; i < kCars; ++i) {
    v1::RequestPickupReply reply;
    ASSERT_TRUE(RequestPickup("car-" + std::to_string(i), &reply).ok());
    queued += reply.queued() ? 1 : 0;
  }
  EXPECT_GE(queued, kCars - 1);
  std::set<std::string> left;
  for (int n = 0; n < kCars; ++n) {
    auto handover = events().WaitAudit([&](const v1::AuditEvent& e) {
      return e.kind() == "handover" && !left.count(e.car_id());
    });
    ASSERT_TRUE(handover) << "pick-up " << n << " not handed over" << Logs();
    const std::string car = handover->car_id();
    EXPECT_EQ(handover->vertex_id(), 4);
    // Once the car stands still at pick-up (it has the hand-over), its user
    // drives it away, to the right wall (20 apart, far from the lanes).
    const int robot = std::stoi(car.substr(4));
    ASSERT_TRUE(RobotAtRest(robot)) << car << " did not stop at pick-up";
    Place(robot, 95, 10 + 20 * n, 0);
    ASSERT_TRUE(events().WaitAudit("leave", car)) << car << " did not leave" << Logs();
    EXPECT_EQ(CarProcess(car)->Wait(kLong), 0) << car << " process did not exit 0";
    left.insert(car);
  }
  for (int i = 0; i < kCars; ++i) {
    const auto car = FindCar("car-" + std::to_string(i));
    ASSERT_TRUE(car);
    EXPECT_EQ(car->state(), v1::CAR_LEFT);
    EXPECT_EQ(car->holds_size(), 0);
  }

  ASSERT_TRUE(Shutdown("end of the day").ok());
  EXPECT_EQ(WaitServerExit(), 0) << Logs();
  EXPECT_TRUE(DbAudit("shutdown_done"));
}

}  // namespace
}  // namespace valet::testing
