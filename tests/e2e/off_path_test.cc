// A car drives only inside its granted corridor (issue 20): valet-sim's
// `place` stands in for a localisation jump or a push mid-edge, and a killed
// and restarted valet-sim for a new world. The car must stop on the tick it
// sees the pose, say OFF_PATH, and not drive on an old belief.
#include <chrono>
#include <cmath>
#include <limits>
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

TEST_F(OffPathTest, PlacedMidEdge_StopsAtOnceAndSaysOffPath) {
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
}

}  // namespace
}  // namespace valet::testing
