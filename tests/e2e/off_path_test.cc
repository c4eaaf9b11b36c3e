// A car drives only inside its granted corridor (issue 20): valet-sim's
// `place` stands in for a localisation jump or a push mid-edge, and a killed
// and restarted valet-sim for a new world. The car must stop on the tick it
// sees the pose, say OFF_PATH, and not drive on an old belief.
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <thread>

#include "tests/e2e/lot_harness.h"

namespace valet::testing {
namespace {

using namespace std::chrono_literals;

// The nearest seed-16 vertex to (x, y) and its distance.
std::pair<int, double> NearestVertex(double x, double y) {
  std::pair<int, double> best{0, std::numeric_limits<double>::infinity()};
  for (int v = 1; v <= 16; ++v) {
    const auto [vx, vy, unused] = OnVertex(v);
    const double d = std::hypot(x - vx, y - vy);
    if (d < best.second) best = {v, d};
  }
  return best;
}

class OffPathTest : public LotHarness {
 protected:
  std::optional<v1::AuditEvent> OffPathReported(const std::string& car, bool cleared,
                                                std::chrono::milliseconds timeout = kLong) {
    return events().WaitAudit([&](const v1::AuditEvent& e) {
      return e.kind() == "exception" && e.car_id() == car &&
             e.detail().find("kind=OFF_PATH") != std::string::npos &&
             e.detail().find(cleared ? "state=cleared" : "state=start") != std::string::npos;
    }, timeout);
  }
  // Follows valet-sim's poses of `robot` until it has stood still for 8
  // ticks; every pose on the way must be outside every vertex's radius but
  // those in `allowed`. Returns the pose at rest.
  std::optional<dss::RobotPose> RestsOutsideOthers(int robot, const std::set<int>& allowed) {
    auto client = SimClient::Connect(sim_port());
    if (!client) return std::nullopt;
    std::optional<dss::RobotPose> last;
    int still = 0;
    auto done = client->PosesUntil([&](const dss::Poses& p) {
      const dss::RobotPose* r = p.Find(robot);
      if (r == nullptr) return false;
      const auto [v, d] = NearestVertex(r->x, r->y);
      EXPECT_FALSE(d <= 4.0 && allowed.count(v) == 0)
          << "robot " << robot << " entered vertex " << v << " at (" << r->x << ", " << r->y << ")";
      still = last && std::hypot(r->x - last->x, r->y - last->y) < 1e-6 ? still + 1 : 0;
      last = *r;
      return still >= 8;
    }, kLong);
    if (!done) return std::nullopt;
    return last;
  }
};

TEST_F(OffPathTest, PlacedMidEdge_StopsSaysOffPathAndAfterResyncDrivesAgain) {
  StartLot({OnVertex(2, 1.571)});
  StartCar(0, {"car-0"});
  ASSERT_TRUE(SendCar("car-0", 15).ok()) << Logs();
  // Mid-way from 6 on: placed beside the lanes, nearest to no vertex.
  ASSERT_TRUE(events().WaitAudit([](const v1::AuditEvent& e) {
    return e.kind() == "release" && e.car_id() == "car-0" && e.vertex_id() == 6;
  })) << Logs();
  Place(0, 70, 30, 0.0, 3.0);
  const auto off = OffPathReported("car-0", false);
  ASSERT_TRUE(off) << Logs();
  EXPECT_NE(off->detail().find("level=CRITICAL"), std::string::npos) << off->detail();
  // The pose it stopped at, within the tick it drove on before it saw it.
  EXPECT_NE(off->detail().find(" x=7"), std::string::npos) << off->detail();
  EXPECT_NE(off->detail().find(" y=3"), std::string::npos) << off->detail();
  EXPECT_NE(off->detail().find("nearest="), std::string::npos) << off->detail();
  // The operator's stream has it as a car event too.
  // (Published beside the audit row, not before it: wait for it.)
  bool car_event = false;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!car_event && std::chrono::steady_clock::now() < until) {
    for (const v1::Event& e : events().Events()) {
      car_event |= e.has_car() && e.car().car_id() == "car-0" &&
                   e.car().detail().find("kind=OFF_PATH") != std::string::npos;
    }
    if (!car_event) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_TRUE(car_event) << Logs();

  // Stopped where it was put: the tick it saw the pose zeroed its wheels;
  // at most the old command's tick or two (4x real time on a loaded
  // machine) moved it before that, never on to a vertex.
  const auto rest = RestsOutsideOthers(0, {});
  ASSERT_TRUE(rest) << Logs();
  const double drift = std::hypot(rest->x - 70, rest->y - 30);
  EXPECT_LT(drift, 3.0) << "drove on " << drift << " units after being placed";
  RecordProperty("drift_after_place", std::to_string(drift));
  // The ledger follows the robot: (70, 30) is on the lane 4-7, so both are
  // car-0's now (rules C1-C3), audited; its grant ahead is gone.
  for (int v : {4, 7}) {
    EXPECT_TRUE(events().WaitAudit([&](const v1::AuditEvent& e) {
      return e.kind() == "occupy" && e.car_id() == "car-0" && e.vertex_id() == v;
    })) << v << Logs();
  }
  const auto car = FindCar("car-0");
  ASSERT_TRUE(car);
  EXPECT_EQ(car->state(), v1::CAR_FAULTED);
  const std::set<int> holds(car->holds().begin(), car->holds().end());
  EXPECT_TRUE(holds.count(4) && holds.count(7)) << Logs();
  EXPECT_EQ(car->grant().grant_id(), 0) << Logs();

  // Recovery by an operator (rules.h C4). Not on a vertex its robot is not
  // within (no automatic resync either: (70, 30) is within no radius).
  v1::ResyncCarReply reply;
  grpc::Status far = ResyncCar("car-0", 7, "e2e: seen near 7", &reply);
  EXPECT_EQ(far.error_code(), grpc::StatusCode::FAILED_PRECONDITION) << far.error_message();
  EXPECT_NE(far.error_message().find("from vertex 7, farther than its radius 4.00"),
            std::string::npos)
      << far.error_message();
  EXPECT_EQ(ResyncCar("car-0", 99, "e2e", &reply).error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(ResyncCar("car-9", 7, "e2e", &reply).error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(ResyncCar("car-0", 7, "", &reply).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  const auto unchanged = FindCar("car-0");
  ASSERT_TRUE(unchanged);
  EXPECT_EQ(std::set<int>(unchanged->holds().begin(), unchanged->holds().end()), holds);

  // Someone pushes the robot on to vertex 7 (car-0's, by C1). Once its next
  // pose report is in, the operator resyncs it there.
  Place(0, 60, 40, 0.0);
  grpc::Status resynced;
  const auto deadline = std::chrono::steady_clock::now() + kLong;
  while (std::chrono::steady_clock::now() < deadline) {
    resynced = ResyncCar("car-0", 7, "e2e: pushed on to 7", &reply);
    if (resynced.ok()) break;
    ASSERT_EQ(resynced.error_code(), grpc::StatusCode::FAILED_PRECONDITION)
        << resynced.error_message();
    ASSERT_NE(resynced.error_message().find("farther than its radius"), std::string::npos)
        << resynced.error_message();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));  // its next pose report
  }
  ASSERT_TRUE(resynced.ok()) << resynced.error_message() << Logs();
  EXPECT_LT(reply.distance(), 1.0);
  // 4 (the lane end at (70, 30)) and 10 (the vertex it drove to, C3).
  EXPECT_EQ(std::set<int>(reply.released().begin(), reply.released().end()),
            (std::set<int>{4, 10}))
      << Logs();
  const auto row = events().WaitAudit([](const v1::AuditEvent& e) {
    return e.kind() == "resync" && e.car_id() == "car-0" && e.vertex_id() == 7 &&
           e.detail().find("by=operator") != std::string::npos &&
           e.detail().find("reason=e2e: pushed on to 7") != std::string::npos;
  });
  ASSERT_TRUE(row) << Logs();
  EXPECT_NE(row->detail().find(" x=60.00 y=40.00"), std::string::npos) << row->detail();
  // The car takes it (its robot is within 7's radius) and clears its OFF_PATH.
  ASSERT_TRUE(OffPathReported("car-0", true)) << Logs();
  EXPECT_TRUE(RestsAt("car-0", 7)) << Logs();

  // And completes a new mission.
  ASSERT_TRUE(SendCar("car-0", 15).ok()) << Logs();
  EXPECT_TRUE(events().WaitAudit([](const v1::AuditEvent& e) {
    return e.kind() == "arrive" && e.car_id() == "car-0" && e.vertex_id() == 15 &&
           e.detail().find("grant_done=1") != std::string::npos;
  })) << Logs();
  EXPECT_TRUE(RestsAt("car-0", 15)) << Logs();
}

// valet-sim killed and restarted mid-drive with the robots respawned
// elsewhere: each car sees its pose jump, stops and says OFF_PATH; neither
// drives on where it believed it was. Each robot stands within a free
// vertex's radius with nothing in doubt, so the server resyncs it there on
// its own (rules.h C5), and both complete new missions.
TEST_F(OffPathTest, SimulatorRestartedMidDrive_NoCarDrivesOnAnOldBelief) {
  StartLot({OnVertex(2, 1.571), OnVertex(3, 1.571)});
  StartCar(0, {"car-0"});
  StartCar(1, {"car-1"});
  ASSERT_TRUE(SendCar("car-0", 5).ok()) << Logs();  // 2 -> 6 -> 5
  ASSERT_TRUE(SendCar("car-1", 8).ok()) << Logs();  // 3 -> 7 -> 8
  for (const auto& [car, start] : {std::pair<std::string, int>{"car-0", 2}, {"car-1", 3}}) {
    ASSERT_TRUE(events().WaitAudit([&](const v1::AuditEvent& e) {
      return e.kind() == "release" && e.car_id() == car && e.vertex_id() == start;
    })) << car << Logs();
  }
  // Respawned on 12 and 9: lane ends 11 and 10, on nobody's path.
  const std::map<int, std::pair<int, std::string>> respawn = {{0, {12, "car-0"}},
                                                              {1, {9, "car-1"}}};
  RestartSim({OnVertex(12), OnVertex(9)});
  auto resynced = [&](const std::string& car, int vertex) {
    for (const v1::AuditEvent& e : events().Audit()) {
      if (e.kind() == "resync" && e.car_id() == car && e.vertex_id() == vertex &&
          e.detail().find("by=server") != std::string::npos) {
        return true;
      }
    }
    return false;
  };
  // From the restart until both are resynced, and a while after (8 ticks
  // at rest), no robot moves off the vertex it was respawned on.
  auto sim = SimClient::Connect(sim_port());
  ASSERT_TRUE(sim) << Logs();
  int still = 0;
  const auto watched = sim->PosesUntil([&](const dss::Poses& p) {
    bool both = true;
    for (const auto& [robot, at] : respawn) {
      const dss::RobotPose* r = p.Find(robot);
      if (r == nullptr) return false;
      const auto [vx, vy, unused] = OnVertex(at.first);
      EXPECT_LT(std::hypot(r->x - vx, r->y - vy), 1.0)
          << at.second << " drove on an old belief to (" << r->x << ", " << r->y << ")";
      both &= resynced(at.second, at.first);
    }
    still = both ? still + 1 : 0;
    return still >= 8;
  }, kLong);
  ASSERT_TRUE(watched) << Logs();
  for (const auto& [robot, at] : respawn) {
    // It said so: OFF_PATH (its pose jumped), then cleared by the resync.
    EXPECT_TRUE(OffPathReported(at.second, false)) << at.second << Logs();
    EXPECT_TRUE(OffPathReported(at.second, true)) << at.second << Logs();
    EXPECT_TRUE(RestsAt(at.second, at.first)) << at.second << Logs();
  }
  // The lot recovers: both complete new missions, through the same
  // intersection 11 for car-0 and 10 for car-1.
  ASSERT_TRUE(SendCar("car-0", 15).ok()) << Logs();  // 12 -> 11 -> 15
  ASSERT_TRUE(SendCar("car-1", 14).ok()) << Logs();  // 9 -> 10 -> 14
  EXPECT_TRUE(RestsAt("car-0", 15)) << Logs();
  EXPECT_TRUE(RestsAt("car-1", 14)) << Logs();
}

}  // namespace
}  // namespace valet::testing
