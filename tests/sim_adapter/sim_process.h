// Test support: runs a real valet-sim process; tests talk to it with
// SimClient (support/sim_client.h), the way any dss client would. Every
// wait has a deadline and returns as soon as its event happens; nothing
// sleeps for a fixed time to synchronise.
#ifndef VALET_TESTS_SIM_ADAPTER_SIM_PROCESS_H_
#define VALET_TESTS_SIM_ADAPTER_SIM_PROCESS_H_

#include <sys/types.h>

#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "support/sim_client.h"
#include "tests/support/process.h"  // testing::ChildProcess, which its includers use

namespace valet::testing {

// Generous: only a failing test ever waits this long.
inline constexpr std::chrono::seconds kDeadline{20};

// The dss client tests talk to valet-sim with (valet-bench uses it too).
using support::SimClient;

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

// Polls `condition` every millisecond until it holds or the deadline passes.
bool Eventually(const std::function<bool()>& condition,
                std::chrono::milliseconds timeout = kDeadline);

}  // namespace valet::testing

#endif  // VALET_TESTS_SIM_ADAPTER_SIM_PROCESS_H_
