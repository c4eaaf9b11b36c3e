// Child processes for the valetctl tests: run one to completion capturing
// stdout, stderr and the exit code, or keep one running (valet-server,
// valetctl watch) and wait for what it prints. Waiting is on the pipes, so
// a test proceeds as soon as the line it needs arrives.
#ifndef VALET_TESTS_TOOLS_PROCESS_H_
#define VALET_TESTS_TOOLS_PROCESS_H_

#include <sys/types.h>

#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace valet::testing {

struct ProcessResult {
  int exit_code = -1;  // 128 + signal when killed by one
  std::string out;
  std::string err;
};

// Runs argv[0] (a path) with `argv`, stdin closed; kills it after `timeout`.
ProcessResult RunProcess(const std::vector<std::string>& argv,
                         std::chrono::milliseconds timeout = std::chrono::seconds(60));

class CapturedProcess {
 public:
  explicit CapturedProcess(std::vector<std::string> argv);
  ~CapturedProcess();  // SIGKILLs a child still running
  CapturedProcess(const CapturedProcess&) = delete;
  CapturedProcess& operator=(const CapturedProcess&) = delete;

  bool started() const { return pid_ > 0; }

  // Waits until `done(out, err)` holds for what the child printed so far;
  // false if it does not within `timeout` or the child closed both streams.
  bool WaitFor(const std::function<bool(const std::string& out, const std::string& err)>& done,
               std::chrono::milliseconds timeout = std::chrono::seconds(30));
  bool WaitForOut(const std::string& text, std::chrono::milliseconds t = std::chrono::seconds(30));
  bool WaitForErr(const std::string& text, std::chrono::milliseconds t = std::chrono::seconds(30));

  // Sends `signal` (0: none) and waits up to `within` for the exit code.
  std::optional<int> Stop(int signal, std::chrono::milliseconds within = std::chrono::seconds(30));
  std::string out() const;
  std::string err() const;

 private:
  void ReadLoop();
  pid_t pid_ = -1;
  int out_fd_ = -1;
  int err_fd_ = -1;
  std::thread reader_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::string out_;   // guarded by mu_
  std::string err_;   // guarded by mu_
  bool closed_ = false;  // guarded by mu_: both streams at EOF
};

}  // namespace valet::testing

#endif  // VALET_TESTS_TOOLS_PROCESS_H_
