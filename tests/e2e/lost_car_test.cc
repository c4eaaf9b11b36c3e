// A car process killed mid-mission (SIGKILL, a crash): the server marks the
// car lost when its stream drops, keeps the vertices it may occupy blocked
// (quarantined), and the other cars carry on around it; a new process for
// the same car resyncs from where its robot stands.
#include <cmath>

#include "tests/e2e/lot_harness.h"

namespace valet::testing {
namespace {

using namespace std::chrono_literals;

class LostCarTest : public LotHarness {};

// Some grant of car-b's path goes through vertex 10.
bool OfCarGrantsThrough10(const std::vector<v1::AuditEvent>& rows) {
  for (const auto& r : rows) {
    if (r.kind() == "grant" && r.car_id() == "car-b" &&
        r.detail().find(",10,") != std::string::npos) {
      return true;
    }
  }
  return false;
}

TEST_F(LostCarTest, KilledCarIsLostItsVerticesStayBlockedOthersCarryOnItResyncs) {
  // The robot's motor watchdog stops it soon after its car process dies.
  StartLot({OnVertex(9, 0), OnVertex(3, 1.571)}, {.watchdog_ms = "200"});
  StartCar(0, {"car-a"});
  StartCar(1, {"car-b"});
  ASSERT_TRUE(SendCar("car-a", 13).ok());  // 9 → 10 → 13
  ASSERT_TRUE(events().WaitAudit([](const v1::AuditEvent& e) {
    return e.kind() == "arrive" && e.car_id() == "car-a" && e.vertex_id() == 10;
  })) << Logs();
  KillCar("car-a");
  ASSERT_TRUE(CarEventually("car-a", [](const v1::CarInfo& c) { return c.state() == v1::CAR_LOST; }))
      << Logs();
  // Its vertices stay held: what it may physically occupy is quarantined.
  const auto lost = FindCar("car-a");
  ASSERT_TRUE(lost);
  std::set<int> quarantined(lost->holds().begin(), lost->holds().end());
  EXPECT_TRUE(quarantined.count(10)) << Logs();
  // car-b carries on around it: 3 → 7 → 8 avoids 10.
  ASSERT_TRUE(SendCar("car-b", 8).ok()) << Logs();
  EXPECT_TRUE(RestsAt("car-b", 8)) << Logs();
  // But nothing goes through 10: 14 is reached only through it.
  v1::SendCarReply through;
  ASSERT_TRUE(SendCar("car-b", 14, &through).ok()) << Logs();
  EXPECT_TRUE(through.waiting()) << "car-b granted through a lost car's vertex";
  EXPECT_FALSE(events().WaitAudit("grant", "car-b", 1000ms).has_value() &&
               OfCarGrantsThrough10(events().Audit()))
      << "car-b granted through 10 while car-a is lost" << Logs();

  // The robot stopped (watchdog) near 10. If it rolled past the radius a tow
  // puts it back on 10, which a person would do before restarting the car.
  auto poses = LatestPoses();
  ASSERT_TRUE(poses);
  const dss::RobotPose* a = poses->Find(0);
  ASSERT_TRUE(a);
  const auto [x10, y10, unused] = OnVertex(10);
  if (std::hypot(a->x - x10, a->y - y10) > 3.5) Place(0, x10, y10, a->angle_rad);
  StartCar(0, {"car-a"});
  ASSERT_TRUE(CarEventually("car-a", [](const v1::CarInfo& c) {
    return c.state() != v1::CAR_LOST && !c.session_id().empty();
  })) << Logs();
  // Resynced: it drives on to 13 on its resumed grant, or stands on 10 with
  // its hold its own again and is sent on; then car-b's wait is served.
  ASSERT_TRUE(CarEventually("car-a", [](const v1::CarInfo& c) {
    return c.grant().grant_id() == 0 && (c.vertex_id() == 13 || c.vertex_id() == 10) &&
           c.holds_size() == 1;
  })) << Logs();
  if (FindCar("car-a")->vertex_id() == 10) {
    const grpc::Status sent = SendCar("car-a", 13);
    ASSERT_TRUE(sent.ok()) << sent.error_message() << Logs();
  }
  EXPECT_TRUE(RestsAt("car-a", 13)) << Logs();
  EXPECT_TRUE(RestsAt("car-b", 14)) << Logs();
}

}  // namespace
}  // namespace valet::testing
