#include "tests/support/process.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <thread>

extern char** environ;

namespace valet::testing {
namespace {

using SteadyClock = std::chrono::steady_clock;

int MillisLeft(SteadyClock::time_point until) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - SteadyClock::now());
  return static_cast<int>(std::max<std::chrono::milliseconds::rep>(0, left.count()));
}

int ExitCode(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

}  // namespace

std::unique_ptr<ChildProcess> ChildProcess::Start(Options options, std::string* why) {
  std::unique_ptr<ChildProcess> child(new ChildProcess());
  child->options_ = std::move(options);
  int out[2];
  if (pipe2(out, O_CLOEXEC) != 0) {
    *why = "pipe failed";
    return nullptr;
  }
  std::vector<std::string> args = {child->options_.binary};
  args.insert(args.end(), child->options_.args.begin(), child->options_.args.end());
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, out[1], STDOUT_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, child->options_.log.c_str(),
                                   O_WRONLY | O_CREAT | O_APPEND, 0644);
  const int rc = posix_spawn(&child->pid_, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(out[1]);
  child->stdout_fd_ = out[0];
  if (rc != 0) {
    child->pid_ = -1;
    *why = "posix_spawn " + args[0] + " failed: " + std::to_string(rc);
    return nullptr;
  }
  const std::string& prefix = child->options_.listening_prefix;
  if (prefix.empty()) return child;
  std::string text;
  const auto until = SteadyClock::now() + child->options_.timeout;
  while (text.find('\n') == std::string::npos) {
    pollfd p{child->stdout_fd_, POLLIN, 0};
    if (poll(&p, 1, MillisLeft(until)) <= 0) break;
    char buf[256];
    const ssize_t n = read(child->stdout_fd_, buf, sizeof buf);
    if (n <= 0) break;  // it exited
    text.append(buf, static_cast<std::size_t>(n));
  }
  const std::string line = text.substr(0, text.find('\n'));
  if (line.rfind(prefix, 0) != 0) {
    *why = args[0] + " did not say \"" + prefix + "…\"; stdout: \"" + text + "\"; stderr:\n" +
           child->Log();
    return nullptr;
  }
  child->address_ = line.substr(prefix.size());
  return child;
}

ChildProcess::~ChildProcess() {
  if (pid_ > 0) Stop(SIGKILL, std::chrono::seconds(10));
  if (stdout_fd_ >= 0) close(stdout_fd_);
}

bool ChildProcess::Alive() {
  if (pid_ <= 0) return false;
  int status = 0;
  if (waitpid(pid_, &status, WNOHANG) == pid_) {
    pid_ = -1;
    return false;
  }
  return true;
}

std::optional<int> ChildProcess::Wait(std::chrono::milliseconds within) {
  if (pid_ <= 0) return std::nullopt;
  const auto until = SteadyClock::now() + within;
  while (true) {
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      return ExitCode(status);
    }
    if (SteadyClock::now() >= until) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));  // polling for the exit
  }
}

std::optional<int> ChildProcess::Stop(int signal, std::chrono::milliseconds within) {
  if (pid_ <= 0) return std::nullopt;
  kill(pid_, signal);
  return Wait(within);
}

std::string ChildProcess::Log() const {
  std::ifstream in(options_.log);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace valet::testing
