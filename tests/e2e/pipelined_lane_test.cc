// Issue 14 with real processes: four valet-car processes on valet-sim sent,
// one after the other, down the one shared lane of lots/lane-11 (west spots
// 1-4, lane 5 - 6 - 7, east spots 8-11), all in the same direction.
// Pipelined (the default), each car is granted behind the one ahead and
// starts moving before that one has left the lane, let alone reached its
// target; whole-path (the suite's .whole_path run), it starts only once the
// one ahead has left the lane. Either way every car arrives, and TearDown checks valet-sim's
// stats: no contact, robot centres never closer than two radii.
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "tests/e2e/lot_harness.h"

namespace valet::testing {
namespace {

class PipelinedLaneTest : public LotHarness {};

TEST_F(PipelinedLaneTest, FourCarsFollowEachOtherDownOneLaneAndAllArrive) {
  Options options;
  options.lot = "lane-11";
  // The west spots of lots/lane-11.graph, facing the lane.
  StartLot({{10, 20, 0}, {10, 40, 0}, {10, 60, 0}, {10, 80, 0}}, options);
  const std::vector<std::pair<std::string, int>> missions = {
      {"car-0", 8}, {"car-1", 9}, {"car-2", 10}, {"car-3", 11}};
  for (int i = 0; i < 4; ++i) StartCar(i, {missions[i].first});
  for (const auto& [car, target] : missions) {
    v1::SendCarReply reply;
    const grpc::Status sent = SendCar(car, target, &reply);
    ASSERT_TRUE(sent.ok()) << car << ": " << sent.error_message();
    // Pipelined, the lane is claimed behind the car ahead: granted at once.
    if (Pipelined()) {
      EXPECT_FALSE(reply.waiting()) << car;
    }
  }
  for (const auto& [car, target] : missions) EXPECT_TRUE(RestsAt(car, target)) << car << Logs();

  // From the audit log: when each car first moved (its first arrival), when
  // it left the lane (its release of 7, the lane's last vertex) and when it
  // reached its target (the arrival that ended its grant).
  std::map<std::string, std::int64_t> first_move, left_lane, arrived;
  for (const auto& e : events().Audit()) {
    if (e.kind() == "arrive") {
      first_move.emplace(e.car_id(), e.seq());
      if (e.detail().find("grant_done=1") != std::string::npos) arrived[e.car_id()] = e.seq();
    }
    if (e.kind() == "release" && e.vertex_id() == 7) left_lane.emplace(e.car_id(), e.seq());
  }
  for (std::size_t i = 1; i < missions.size(); ++i) {
    const std::string& ahead = missions[i - 1].first;
    const std::string& car = missions[i].first;
    ASSERT_TRUE(first_move.count(car) && left_lane.count(ahead) && arrived.count(ahead))
        << events().Describe();
    if (Pipelined()) {
      EXPECT_LT(first_move[car], left_lane[ahead])
          << car << " did not move before " << ahead << " left the lane\n" << events().Describe();
      EXPECT_LT(first_move[car], arrived[ahead])
          << car << " did not move before " << ahead << " arrived\n" << events().Describe();
    } else {
      EXPECT_GT(first_move[car], left_lane[ahead])
          << car << " moved before " << ahead << " left the lane\n" << events().Describe();
    }
  }
  if (Pipelined()) {
    // Every hand-over of the lane is audited, naming both cars (rules.h F3).
    int handoffs = 0;
    for (const auto& e : events().Audit()) handoffs += e.kind() == "handoff" ? 1 : 0;
    EXPECT_GE(handoffs, 3) << events().Describe();
  }
}

}  // namespace
}  // namespace valet::testing
