// The one runner for child processes (valet-sim, valet-server, valet-car,
// valetctl, a shell) in tests and in valet-bench's live runs.
// A reader thread drains the child's stdout (and its stderr when no log file
// is given) for its whole life, so a chatty child never blocks on a full
// pipe and everything it printed stays readable. Every wait has a deadline
// and ends as soon as its event happens.
#ifndef VALET_SUPPORT_PROCESS_H_
#define VALET_SUPPORT_PROCESS_H_

#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

namespace valet::support {

class ChildProcess {
 public:
  struct Options {
    // Every member has a default, so a designated initializer names only
    // what it needs (GCC's -Wmissing-field-initializers).
    std::string binary{};            // a path, not looked up in PATH
    std::vector<std::string> args{};
    std::vector<std::string> env{};  // "NAME=value", set on top of this process's environment
    std::string log{};               // stderr is appended to this file; empty: kept in memory
    std::string listening_prefix{};  // e.g. "valet-sim listening on "; empty: do not wait
    std::chrono::milliseconds timeout{30'000};  // for the listening line
  };

  // Spawns it (stdin /dev/null) and, with a listening_prefix, waits for the
  // first stdout line to start with it. nullptr with `why` filled when it
  // did not come up.
  static std::unique_ptr<ChildProcess> Start(Options options, std::string* why);
  ~ChildProcess();  // SIGKILLs it if still running
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  // What followed the prefix on the listening line ("127.0.0.1:PORT").
  const std::string& address() const { return address_; }
  pid_t pid() const { return pid_; }
  bool Alive();
  // Sends `signal` (0: none) and waits up to `within`: the exit code, 128 +
  // signal when killed by one, nullopt when it did not exit in time.
  std::optional<int> Stop(int signal, std::chrono::milliseconds within);
  // Waits up to `within` for it to exit by itself. Once it has, Stdout() and
  // Log() hold everything it wrote.
  std::optional<int> Wait(std::chrono::milliseconds within);

  std::string Stdout() const;  // all of stdout so far, the listening line included
  std::string Log() const;     // stderr so far (the log file's content when one is given)
  // Wait until the text appears on stdout / stderr; false at the deadline or
  // when the child closed the stream without printing it.
  bool WaitForStdout(std::string_view text, std::chrono::milliseconds within);
  bool WaitForLog(std::string_view text, std::chrono::milliseconds within);

 private:
  ChildProcess() = default;
  void ReadLoop();
  std::optional<int> Reap(bool block);
  bool AwaitDrained(std::chrono::steady_clock::time_point until);

  Options options_;
  pid_t pid_ = -1;                // -1 once reaped
  std::optional<int> exit_code_;  // set when reaped
  int out_fd_ = -1;
  int err_fd_ = -1;  // only when stderr is kept in memory
  std::string address_;
  std::thread reader_;
  std::atomic<bool> stop_reading_{false};
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::string out_;        // guarded by mu_
  std::string err_;        // guarded by mu_
  bool drained_ = false;   // guarded by mu_: every piped stream at EOF
};

// A run to completion: stdout, stderr and the exit code.
struct ProcessResult {
  int exit_code = -1;  // 128 + signal when killed by one
  std::string out;
  std::string err;
};

// Runs argv[0] (a path) with argv[1..] and `env` ("NAME=value") on top of
// this process's environment; SIGKILLs it after `timeout` (and says so in err).
ProcessResult RunProcess(const std::vector<std::string>& argv,
                         std::chrono::milliseconds timeout = std::chrono::seconds(60),
                         const std::vector<std::string>& env = {});

}  // namespace valet::support

#endif  // VALET_SUPPORT_PROCESS_H_
