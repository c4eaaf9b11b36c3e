// Test support: runs a real valet-sim process and talks to it over TCP the
// way any dss client would. Every wait has a deadline and returns as soon as
// its event happens; nothing sleeps for a fixed time to synchronise.
#ifndef VALET_TESTS_SIM_ADAPTER_SIM_PROCESS_H_
#define VALET_TESTS_SIM_ADAPTER_SIM_PROCESS_H_

#include <sys/types.h>

#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sim_adapter/message_assembler.h"
#include "sim_adapter/net.h"
#include "sim_adapter/protocol.h"
#include "tests/support/process.h"

namespace valet::testing {

// Generous: only a failing test ever waits this long.
inline constexpr std::chrono::seconds kDeadline{20};

class SimProcess {
 public:
  // Starts valet-sim with `args` (add "--listen 127.0.0.1:0" yourself or let
  // Start do it when no --listen is given) and waits for its listening line.
  // Returns nullopt (and prints why) if it did not come up.
  static std::optional<SimProcess> Start(std::vector<std::string> args);
  // Destruction SIGKILLs it if still running.

  uint16_t port() const { return port_; }
  bool Alive();
  // SIGTERM, then waits; returns the exit code (-1 for a signal or no exit
  // by the deadline) and fills
  // `stdout_rest` with what it printed after the listening line.
  int Terminate(std::string* stdout_rest = nullptr);
  // What it wrote on stderr so far.
  std::string Stderr() const;

 private:
  SimProcess() = default;
  std::unique_ptr<ChildProcess> child_;  // stderr kept in memory
  uint16_t port_ = 0;
};

class SimClient {
 public:
  static std::optional<SimClient> Connect(uint16_t port);

  bool Send(std::string_view bytes);
  void Close() { fd_.Reset(); }
  // The next message from the simulator, or nullopt at the deadline / EOF.
  std::optional<std::string> NextMessage(std::chrono::milliseconds timeout = kDeadline);
  // The next `poses` (skipping anything else); fails the test if it is malformed.
  std::optional<dss::Poses> NextPoses(std::chrono::milliseconds timeout = kDeadline);
  std::optional<dss::StatsReport> NextStats(std::chrono::milliseconds timeout = kDeadline);
  // Reads poses until `done` holds for one of them; returns it.
  std::optional<dss::Poses> PosesUntil(const std::function<bool(const dss::Poses&)>& done,
                                       std::chrono::milliseconds timeout = kDeadline);

 private:
  SimClient() = default;
  net::UniqueFd fd_;
  dss::MessageAssembler assembler_;
};

// Polls `condition` every millisecond until it holds or the deadline passes.
bool Eventually(const std::function<bool()>& condition,
                std::chrono::milliseconds timeout = kDeadline);

}  // namespace valet::testing

#endif  // VALET_TESTS_SIM_ADAPTER_SIM_PROCESS_H_
