// The evening rush on seed-16 with real processes (issue 34): four cars
// parked at the far side of the lot, four users asking for any car at once,
// one pick-up vertex. The nearest car goes first; while it is handed over,
// the next one stages beside the pick-up vertex; each user drives away. Every
// car is handed over, staging was used, and TearDown checks that no robots
// touched (minimum centre distance two radii) and that the audit verifies.
//
// seed-16: pick-up 4 at (80, 20); the spots beside it are 3 and 8 (one lane
// vertex, 7, away); 5, 9, 14 and 15 are the far side.
#include <set>

#include "tests/e2e/lot_harness.h"

namespace valet::testing {
namespace {

class RushHourTest : public LotHarness {};

TEST_F(RushHourTest, FourPickUpsAtOnceAtOnePickUpVertexStageAndAllAreHandedOver) {
  constexpr int kCars = 4;
  // Facing the lane vertex each spot joins.
  StartLot({OnVertex(5, 0), OnVertex(9, 0), OnVertex(14, -1.571), OnVertex(15, -1.571)},
           {.dropoff = "auto"});
  for (int i = 0; i < kCars; ++i) StartCar(i, {"car-" + std::to_string(i), 0.95});
  for (int i = 0; i < kCars; ++i) {
    ASSERT_TRUE(CarEventually("car-" + std::to_string(i),
                              [](const v1::CarInfo& c) { return c.state() == v1::CAR_IDLE; }))
        << Logs();
  }
  int queued = 0;
  for (int i = 0; i < kCars; ++i) {
    v1::RequestPickupReply reply;
    ASSERT_TRUE(RequestPickup("", &reply).ok()) << Logs();
    queued += reply.queued() ? 1 : 0;
  }
  EXPECT_EQ(queued, kCars - 1);
  std::set<std::string> left;
  for (int n = 0; n < kCars; ++n) {
    auto handover = events().WaitAudit([&](const v1::AuditEvent& e) {
      return e.kind() == "handover" && !left.count(e.car_id());
    });
    ASSERT_TRUE(handover) << "pick-up " << n << " not handed over" << Logs();
    const std::string car = handover->car_id();
    EXPECT_EQ(handover->vertex_id(), 4);
    const int robot = std::stoi(car.substr(4));
    ASSERT_TRUE(RobotAtRest(robot)) << car << " did not stop at pick-up";
    Place(robot, 95, 10 + 20 * n, 0);  // the user drives it away, to the right wall
    ASSERT_TRUE(events().WaitAudit("leave", car)) << car << " did not leave" << Logs();
    left.insert(car);
  }
  int staged = 0;
  int from_staging = 0;
  for (const v1::AuditEvent& e : events().Audit()) {
    if (e.kind() != "dispatch") continue;
    if (e.detail().find("stage for pick-up request") != std::string::npos) {
      ++staged;
      EXPECT_TRUE(e.vertex_id() == 3 || e.vertex_id() == 8) << e.detail();
    }
    if (e.detail().find("from its staging spot") != std::string::npos) ++from_staging;
  }
  EXPECT_GE(staged, 1) << Logs();
  EXPECT_GE(from_staging, 1) << Logs();
  for (int i = 0; i < kCars; ++i) {
    const auto car = FindCar("car-" + std::to_string(i));
    ASSERT_TRUE(car);
    EXPECT_EQ(car->state(), v1::CAR_LEFT);
  }
}

}  // namespace
}  // namespace valet::testing
