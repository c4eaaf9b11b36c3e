// ManagerLoop: requests are answered in order on the manager's own thread,
// a timed check runs when its deadline passes without any event, and what
// is posted before the manager is started reaches it once it is.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <string>
#include <vector>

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
    ManagerLoop loop(SteadyMs);
    loop.Start(std::make_unique<ParkingManager>(lot, fleet, SteadyMs));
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

TEST(ManagerLoop, HandsWhatWasPostedBeforeStartToTheManagerInOrder) {
  const Lot lot = OneSpotLot();
  FakeFleet fleet;
  fleet.Stand("car-a", 2);
  std::vector<std::string> seen;  // only the manager's thread touches it
  ManagerLoop loop(SteadyMs);
  loop.Post([&seen](ParkingManager& m) {
    seen.push_back(m.PhaseOf("car-a") ? "known" : "unknown");
  });
  loop.Post([](ParkingManager& m) { m.OnEntered("car-a", 1, 2, 0.8, false); });
  loop.Post([&seen](ParkingManager& m) {
    seen.push_back(m.PhaseOf("car-a") == Phase::kParked ? "parked" : "not parked");
  });
  loop.Start(std::make_unique<ParkingManager>(lot, fleet, SteadyMs));
  EXPECT_EQ(loop.Call<std::vector<std::string>>([&seen](ParkingManager&) { return seen; }),
            (std::vector<std::string>{"unknown", "parked"}));
  loop.Stop();
  bool heard_after_stop = false;
  loop.Post([&heard_after_stop](ParkingManager&) { heard_after_stop = true; });
  loop.Stop();
  EXPECT_FALSE(heard_after_stop);
}

}  // namespace
}  // namespace valet::manager_testing
