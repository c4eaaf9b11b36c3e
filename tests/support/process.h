// Test support: a child process (valet-sim, valet-server, valet-car) with
// its stderr in a file and, when asked, its "… listening on HOST:PORT" line
// awaited. Every wait has a deadline and ends as soon as its event happens.
#ifndef VALET_TESTS_SUPPORT_PROCESS_H_
#define VALET_TESTS_SUPPORT_PROCESS_H_

#include <sys/types.h>

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace valet::testing {

class ChildProcess {
 public:
  struct Options {
    std::string binary;
    std::vector<std::string> args;
    std::string log;               // stderr goes here (appended); required
    std::string listening_prefix;  // e.g. "valet-sim listening on "; empty: do not wait
    std::chrono::milliseconds timeout{30'000};
  };

  // Spawns it and, with a listening_prefix, waits for the first stdout line
  // to start with it. nullptr with `why` filled when it did not come up.
  static std::unique_ptr<ChildProcess> Start(Options options, std::string* why);
  ~ChildProcess();  // SIGKILLs it if still running
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  // What followed the prefix on the listening line ("127.0.0.1:PORT").
  const std::string& address() const { return address_; }
  pid_t pid() const { return pid_; }
  bool Alive();
  // Sends `signal`, waits up to `within`: the exit code, 128 + signal when
  // killed by one, nullopt when it did not exit in time.
  std::optional<int> Stop(int signal, std::chrono::milliseconds within);
  // Waits up to `within` for it to exit by itself.
  std::optional<int> Wait(std::chrono::milliseconds within);
  std::string Log() const;

 private:
  ChildProcess() = default;
  Options options_;
  pid_t pid_ = -1;
  int stdout_fd_ = -1;
  std::string address_;
};

}  // namespace valet::testing

#endif  // VALET_TESTS_SUPPORT_PROCESS_H_
