// A car's Drive stream ends while other threads still hold its sink: the
// heartbeat watchdog sweeping a silent car, and the car's own next process
// replacing the old session (issue 15). Both call CommandSink::Cancel on a
// sink the session registry handed out, possibly after the old Drive handler
// has returned and gRPC has freed its ServerContext. The server must survive
// thousands of such endings with no use after free: under ThreadSanitizer or
// AddressSanitizer a touch of the freed context is reported and the server
// exits non-zero, which StopServer catches.
#include <atomic>
#include <thread>

#include "tests/server/rpc/rpc_fixture.h"

namespace valet::testing {
namespace {

class ReconnectStormTest : public RpcTest {};

TEST_F(ReconnectStormTest, ReconnectsWhileTheWatchdogSweeps_NeverTouchAnEndedStream) {
  // A watchdog that sweeps every few milliseconds: cars that stay silent for
  // 40 ms are declared lost and their sinks cancelled, racing the
  // reconnects below.
  ASSERT_NO_FATAL_FAILURE(StartServer(SeedLotWith("heartbeat_timeout_s = 0.04")));
  const std::vector<std::pair<std::string, std::int32_t>> cars = {
      {"car-a", 2}, {"car-b", 3}, {"car-c", 5}, {"car-d", 8}};
  constexpr int kRoundsPerCar = 300;
  std::atomic<int> welcomed{0};
  std::atomic<int> unexpected{0};
  std::mutex why_mu;
  std::string first_unexpected;

  std::vector<std::thread> threads;
  for (const auto& [car, vertex] : cars) {
    threads.emplace_back([&, car = car, vertex = vertex] {
      // The same process (instance id) coming back: the server replaces
      // its old session and cancels the old stream's sink.
      const std::string instance = "storm-" + car;
      std::unique_ptr<CarClient> previous;
      for (int round = 0; round < kRoundsPerCar; ++round) {
        auto client = std::make_unique<CarClient>(channel_, car);
        const grpc::Status s = client->Open(vertex, 0.8, 0, instance);
        if (s.ok()) {
          ++welcomed;
        } else if (s.error_code() != grpc::StatusCode::CANCELLED &&
                   s.error_code() != grpc::StatusCode::ALREADY_EXISTS &&
                   s.error_code() != grpc::StatusCode::FAILED_PRECONDITION) {
          // CANCELLED: the watchdog swept the new session before its welcome
          // arrived (40 ms is short on a loaded machine). ALREADY_EXISTS /
          // FAILED_PRECONDITION: a refusal the car would retry (its previous
          // session not yet swept or released). Any other code (UNAVAILABLE,
          // INTERNAL) means the server broke.
          ++unexpected;
          std::lock_guard lock(why_mu);
          if (first_unexpected.empty()) {
            first_unexpected = car + " round " + std::to_string(round) + ": " +
                               std::to_string(s.error_code()) + " " + s.error_message();
          }
        }
        // Alternate the ways a stream ends under the registry's feet: cut by
        // the car, left for the watchdog, or replaced by the next round.
        switch (round % 3) {
          case 0: client->Cut(); break;
          case 1: std::this_thread::sleep_for(std::chrono::milliseconds(round % 50)); break;
          default: break;
        }
        previous = std::move(client);  // the old one ends after the new hello
      }
    });
  }
  for (auto& t : threads) t.join();

  EXPECT_EQ(unexpected.load(), 0) << first_unexpected;
  // Many hellos were welcomed: the storm exercised real sessions, not only
  // refusals.
  EXPECT_GT(welcomed.load(), static_cast<int>(cars.size()) * kRoundsPerCar / 10);
  // The server still answers after the storm.
  EXPECT_EQ(Cars().size(), cars.size());
}

}  // namespace
}  // namespace valet::testing
