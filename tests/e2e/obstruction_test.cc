// Obstacles on the lane (the simulator's hidden obstruction robot stands in
// for a person): one that clears, one that outlasts the lot's
// obstruction_timeout_s and shuts the lot down in order, and an operator's
// shutdown while a car waits at an obstacle. The obstacle stands on the
// dead-end lane 11-12, so the car meets it on its last edge.
#include <cmath>
#include <set>

#include "tests/e2e/lot_harness.h"

namespace valet::testing {
namespace {

using namespace std::chrono_literals;

class ObstructionTest : public LotHarness {
 protected:
  // car-a on drop-off, car-b on parking spot 3.
  void StartTwoCars(Options options) {
    StartLot({OnVertex(1, 0.785), OnVertex(3, 1.571)}, options);
    StartCar(0, {"car-a"});
    StartCar(1, {"car-b"});
  }
  bool ObstructionReported(const std::string& car, bool cleared) {
    return events().WaitAudit([&](const v1::AuditEvent& e) {
      return e.kind() == "exception" && e.car_id() == car &&
             e.detail().find("kind=OBSTRUCTION") != std::string::npos &&
             e.detail().find(cleared ? "state=cleared" : "state=start") != std::string::npos;
    }).has_value();
  }
  // Every robot of the lot stands within the radius of a vertex.
  void ExpectEveryRobotAtAVertex(const std::set<int>& except = {}) {
    auto poses = LatestPoses();
    ASSERT_TRUE(poses);
    for (const auto& r : poses->robots) {
      if (except.count(r.id)) continue;
      double nearest = 1e9;
      for (int v = 1; v <= 16; ++v) {
        const auto [x, y, a] = OnVertex(v);
        nearest = std::min(nearest, std::hypot(r.x - x, r.y - y));
      }
      EXPECT_LE(nearest, 4.0) << "robot " << r.id << " at (" << r.x << ", " << r.y << ")";
    }
  }
  static constexpr double kObstacleX = 72, kObstacleY = 60;  // on lane 11-12
};

TEST_F(ObstructionTest, ObstructionThatClears_CarStopsThenDrivesOn) {
  StartTwoCars({});
  Obstacle(kObstacleX, kObstacleY);
  ASSERT_TRUE(SendCar("car-a", 12).ok());
  ASSERT_TRUE(ObstructionReported("car-a", false)) << Logs();
  // The exception's event comes first; ListCars shows it once the parking
  // manager, on its own thread, has applied it.
  EXPECT_TRUE(CarEventually("car-a", [](const v1::CarInfo& c) {
    return c.state() == v1::CAR_OBSTRUCTED;
  })) << Logs();
  ObstacleOff();
  ASSERT_TRUE(ObstructionReported("car-a", true)) << Logs();
  EXPECT_TRUE(RestsAt("car-a", 12)) << Logs();
  EXPECT_FALSE(events().WaitAudit("shutdown_begin", "", 10ms));
}

TEST_F(ObstructionTest, ObstructionOutlastingTimeout_OrderedShutdownEveryCarAtRest) {
  StartTwoCars({.obstruction_timeout_s = 2});
  Obstacle(kObstacleX, kObstacleY);
  ASSERT_TRUE(SendCar("car-a", 12).ok());
  ASSERT_TRUE(ObstructionReported("car-a", false)) << Logs();
  // car-b sets off while car-a waits: it is in motion or at its target when
  // the lot stops, and either way ends on a vertex.
  ASSERT_TRUE(SendCar("car-b", 9).ok());
  auto begin = events().WaitAudit("shutdown_begin", "");
  ASSERT_TRUE(begin) << Logs();
  EXPECT_NE(begin->detail().find("cause=obstruction"), std::string::npos) << begin->detail();
  EXPECT_EQ(WaitServerExit(), 0) << Logs();
  // The server has stopped: its database has the last word.
  auto done = DbAudit("shutdown_done");
  ASSERT_TRUE(done) << Logs();
  EXPECT_EQ(done->detail.find("deadline_passed"), std::string::npos) << done->detail;
  EXPECT_NE(done->detail.find("halted=car-a@"), std::string::npos) << done->detail;
  for (const char* car : {"car-a", "car-b"}) EXPECT_EQ(CarProcess(car)->Wait(kLong), 0) << car;
  // car-a stands where the obstacle stopped it (it cannot reach a vertex);
  // car-b stopped at a vertex.
  ExpectEveryRobotAtAVertex({0});
}

TEST_F(ObstructionTest, OperatorShutdownWhileACarWaitsAtAnObstruction) {
  StartTwoCars({});
  Obstacle(kObstacleX, kObstacleY);
  ASSERT_TRUE(SendCar("car-a", 12).ok());
  ASSERT_TRUE(ObstructionReported("car-a", false)) << Logs();
  ASSERT_TRUE(Shutdown("operator: person on lane 11-12").ok());
  auto begin = events().WaitAudit("shutdown_begin", "");
  ASSERT_TRUE(begin);
  EXPECT_NE(begin->detail().find("cause=operator"), std::string::npos) << begin->detail();
  EXPECT_EQ(WaitServerExit(), 0) << Logs();
  auto done = DbAudit("shutdown_done");
  ASSERT_TRUE(done) << Logs();
  EXPECT_NE(done->detail.find("halted=car-a@"), std::string::npos) << done->detail;
  EXPECT_NE(done->detail.find("car-b@3"), std::string::npos) << done->detail;
  ExpectEveryRobotAtAVertex({0});
}

}  // namespace
}  // namespace valet::testing
