// valet-server as a child process (over the tests' ChildProcess) on an
// ephemeral port with a database in a temp dir: what the integration tests
// talk to, exactly as an operator runs it.
#ifndef VALET_TESTS_SERVER_RPC_SERVER_PROCESS_H_
#define VALET_TESTS_SERVER_RPC_SERVER_PROCESS_H_

#include <sys/types.h>

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tests/support/process.h"

namespace valet::testing {

class ServerProcess {
 public:
  struct Options {
    std::string lot;                 // lot file; default the bundled seed-16
    std::string db;                  // database file (required)
    std::string log;                 // where stderr goes (required)
    std::vector<std::string> extra;  // more flags
  };

  explicit ServerProcess(Options options) : options_(std::move(options)) {}
  // Destruction SIGKILLs a server still running.

  // Spawns it and waits (up to `timeout`) for "valet-server listening on
  // HOST:PORT". False, with why(), if it exits or says nothing in time.
  bool Start(std::chrono::milliseconds timeout = std::chrono::seconds(30));
  const std::string& address() const { return address_; }
  const std::string& why() const { return why_; }
  pid_t pid() const { return child_ ? child_->pid() : -1; }

  // Sends `signal` and waits up to `within` for the exit. The exit code
  // (128 + signal when killed by one), or nullopt when it did not exit in time.
  std::optional<int> Stop(int signal, std::chrono::milliseconds within);
  // Waits up to `within` for the server to exit on its own; its exit code
  // as Stop gives it, or nullopt.
  std::optional<int> AwaitExit(std::chrono::milliseconds within);
  std::string Log() const;  // the server's stderr so far

 private:
  Options options_;
  std::unique_ptr<ChildProcess> child_;
  std::string address_;
  std::string why_;
};

}  // namespace valet::testing

#endif  // VALET_TESTS_SERVER_RPC_SERVER_PROCESS_H_
