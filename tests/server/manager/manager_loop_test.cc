// ManagerLoop: requests are answered in order on the manager's own thread,
// and a timed check runs when its deadline passes without any event.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>

#include "server/manager/manager_loop.h"
#include "tests/server/manager/fake_fleet.h"

namespace valet::manager_testing {
namespace {

Lot OneSpotLot() {
  Policy policy;
  policy.obstruction_timeout_s = 0.05;
  auto lot = Lot::Build("one", {Vertex{1, {0, 0}, Role::kDropoff, {2}},
                                Vertex{2, {10, 0}, Role::kParking, {1}}},
                        policy);
  EXPECT_TRUE(lot.ok()) << lot.status().ToString();
  return std::move(lot).value();
}

std::int64_t SteadyMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

TEST(ManagerLoop, AnswersCallsInOrderAndRunsTheObstructionTimeoutOnItsOwn) {
  const Lot lot = OneSpotLot();
  FakeFleet fleet;
  fleet.Stand("car-a", 2);
  std::atomic<bool> stopped{false};
  {
    ManagerLoop loop(std::make_unique<ParkingManager>(lot, fleet, SteadyMs), SteadyMs);
    loop.Post([](ParkingManager& m) { m.OnEntered("car-a", 1, 2, 0.8, false); });
    EXPECT_EQ(loop.Call<std::optional<Phase>>([](ParkingManager& m) { return m.PhaseOf("car-a"); }),
              Phase::kParked);
    loop.Post([](ParkingManager& m) { m.OnObstruction("car-a", 2, false); });
    // No further event: the loop itself must notice the 50 ms timeout. The
    // bound only limits a broken run.
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (!stopped && std::chrono::steady_clock::now() < until) {
      stopped = loop.Call<bool>([](ParkingManager& m) { return m.stopped(); });
      if (!stopped) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  EXPECT_TRUE(stopped);
  EXPECT_EQ(fleet.lot_stopped, 1);
  EXPECT_TRUE(fleet.WasTold("car-a", CarCommand::kShutdown));
}

}  // namespace
}  // namespace valet::manager_testing
