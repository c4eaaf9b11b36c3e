// The paper's precedence scenarios with real cars: whole-path grants keep a
// circular wait from forming (figure 6), and a car is not granted a target
// another car stands on until that car has left (figure 9).
#include <optional>
#include <set>

#include "tests/e2e/lot_harness.h"

namespace valet::testing {
namespace {

using namespace std::chrono_literals;

class PrecedenceTest : public LotHarness {};

std::vector<v1::AuditEvent> OfKind(const std::vector<v1::AuditEvent>& rows, const std::string& kind,
                                   const std::string& car = "") {
  std::vector<v1::AuditEvent> out;
  for (const auto& r : rows) {
    if (r.kind() == kind && (car.empty() || r.car_id() == car)) out.push_back(r);
  }
  return out;
}

// Three cars on the dead ends 5, 3 and 9 whose paths enter the triangle
// 6-7-10 at a vertex the previous car's path needs next: car-a 5→8 enters at
// 6 and needs 7, car-b 3→14 enters at 7 and needs 10, car-c 9→2 enters at 10
// and needs 6. Locking vertex by vertex, each would hold its entry and wait
// for the next one's: the circular wait of figure 6. Granting whole paths,
// they go in turn.
TEST_F(PrecedenceTest, Figure6CircularWaitTripleAllArriveWithWholePathGrants) {
  StartLot({OnVertex(5, 0), OnVertex(3, 1.571), OnVertex(9, 0)});
  const std::vector<std::pair<std::string, int>> missions = {
      {"car-a", 8}, {"car-b", 14}, {"car-c", 2}};
  const std::map<std::string, int> start = {{"car-a", 5}, {"car-b", 3}, {"car-c", 9}};
  for (int i = 0; i < 3; ++i) StartCar(i, {missions[i].first});
  std::vector<std::thread> senders;
  std::vector<grpc::Status> sent(3);
  for (int i = 0; i < 3; ++i) {
    senders.emplace_back([&, i] { sent[i] = SendCar(missions[i].first, missions[i].second); });
  }
  for (auto& t : senders) t.join();
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(sent[i].ok()) << sent[i].error_message();
  for (const auto& [car, target] : missions) {
    EXPECT_TRUE(RestsAt(car, target)) << car << " did not reach " << target << Logs();
  }
  const auto rows = events().Audit();
  EXPECT_TRUE(OfKind(rows, "deadlock").empty()) << Logs();
  for (const auto& [car, target] : missions) {
    const auto grants = OfKind(rows, "grant", car);
    ASSERT_EQ(grants.size(), 1u) << car << ": one grant for the whole path" << Logs();
    // From where it stood to its target, in one grant.
    const auto& path = grants[0].path();
    ASSERT_GE(path.size(), 2) << grants[0].DebugString();
    EXPECT_EQ(path[0], start.at(car)) << grants[0].DebugString();
    EXPECT_EQ(path[path.size() - 1], target) << grants[0].DebugString();
  }
}

// car-a on drop-off (1) is sent to 5, where car-b stands: it waits. car-b
// leaves through 6 although car-a asked for 6 first (car-a waits for car-b
// itself), and car-a is granted only once car-b has released 5 and 6.
TEST_F(PrecedenceTest, Figure9TargetOccupiedIsNotEnteredUntilItsCarHasLeft) {
  StartLot({OnVertex(1, 0.785), OnVertex(5, 0)});
  StartCar(0, {"car-a"});
  StartCar(1, {"car-b"});
  // A target a car is parked on, with no plan to leave, is refused (rules.h R3).
  v1::SendCarReply refused;
  const grpc::Status parked = SendCar("car-a", 5, &refused);
  EXPECT_EQ(parked.error_code(), grpc::StatusCode::FAILED_PRECONDITION) << parked.error_message();
  EXPECT_NE(parked.error_message().find("car-b is parked on 5"), std::string::npos)
      << parked.error_message();
  // car-b asks to leave for 2 but waits: intersection 6 is closed. Now its
  // spot may be asked for, and car-a waits for car-b to have left it.
  ASSERT_TRUE(BlockVertex(6, "e2e: lane closed").ok());
  v1::SendCarReply leaving;
  ASSERT_TRUE(SendCar("car-b", 2, &leaving).ok());
  EXPECT_TRUE(leaving.waiting());
  v1::SendCarReply waiting;
  ASSERT_TRUE(SendCar("car-a", 5, &waiting).ok());
  EXPECT_TRUE(waiting.waiting()) << "granted onto an occupied target";
  ASSERT_TRUE(events().WaitAudit("wait", "car-a")) << Logs();
  ASSERT_TRUE(UnblockVertex(6, "e2e: lane open").ok());
  EXPECT_TRUE(RestsAt("car-b", 2)) << Logs();
  EXPECT_TRUE(RestsAt("car-a", 5)) << Logs();
  const auto rows = events().Audit();
  const auto granted = OfKind(rows, "grant", "car-a");
  ASSERT_EQ(granted.size(), 1u) << Logs();
  // Whole-path, car-a is granted only once car-b has released 6 and 5;
  // pipelined, it may be granted behind car-b (rules.h F1) but enters each
  // only after car-b released it. Either way: no arrival before the release.
  for (int v : {5, 6}) {
    std::optional<std::int64_t> released;
    for (const auto& r : OfKind(rows, "release", "car-b")) {
      if (r.vertex_id() == v && !released) released = r.seq();
    }
    ASSERT_TRUE(released) << "car-b never released " << v << Logs();
    for (const auto& r : OfKind(rows, "arrive", "car-a")) {
      if (r.vertex_id() == v) {
        EXPECT_GT(r.seq(), *released) << "car-a entered " << v << " before car-b left it" << Logs();
      }
    }
    if (!Pipelined()) {
      EXPECT_LT(*released, granted[0].seq()) << "car-a granted before car-b released " << v;
    }
  }
}

}  // namespace
}  // namespace valet::testing
