#include "support/process.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <sstream>

extern char** environ;

namespace valet::support {
namespace {

using SteadyClock = std::chrono::steady_clock;

int ExitCode(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

// This process's environment with `overrides` ("NAME=value") set on top.
std::vector<std::string> Environment(const std::vector<std::string>& overrides) {
  std::vector<std::string> env;
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string_view entry(*e);
    const std::string_view name = entry.substr(0, entry.find('=') + 1);
    bool overridden = false;
    for (const std::string& o : overrides) overridden = overridden || o.rfind(name, 0) == 0;
    if (!overridden) env.emplace_back(entry);
  }
  env.insert(env.end(), overrides.begin(), overrides.end());
  return env;
}

std::vector<char*> Pointers(std::vector<std::string>& strings) {
  std::vector<char*> out;
  for (std::string& s : strings) out.push_back(s.data());
  out.push_back(nullptr);
  return out;
}

}  // namespace

std::unique_ptr<ChildProcess> ChildProcess::Start(Options options, std::string* why) {
  std::unique_ptr<ChildProcess> child(new ChildProcess());
  child->options_ = std::move(options);
  const Options& o = child->options_;
  const bool err_in_memory = o.log.empty();
  // O_CLOEXEC: a sibling spawned meanwhile must not inherit our pipe ends,
  // or its life would hold off our EOF.
  int out[2];
  int err[2] = {-1, -1};
  if (pipe2(out, O_CLOEXEC) != 0 || (err_in_memory && pipe2(err, O_CLOEXEC) != 0)) {
    *why = "pipe failed";
    return nullptr;
  }
  std::vector<std::string> args = {o.binary};
  args.insert(args.end(), o.args.begin(), o.args.end());
  std::vector<std::string> env = Environment(o.env);
  std::vector<char*> argv = Pointers(args);
  std::vector<char*> envp = Pointers(env);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, out[1], STDOUT_FILENO);
  if (err_in_memory) {
    posix_spawn_file_actions_adddup2(&actions, err[1], STDERR_FILENO);
  } else {
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, o.log.c_str(),
                                     O_WRONLY | O_CREAT | O_APPEND, 0644);
  }
  const int rc = posix_spawn(&child->pid_, argv[0], &actions, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  close(out[1]);
  if (err_in_memory) close(err[1]);
  child->out_fd_ = out[0];
  child->err_fd_ = err[0];
  if (rc != 0) {
    child->pid_ = -1;
    *why = "posix_spawn " + args[0] + " failed: " + std::to_string(rc);
    return nullptr;
  }
  child->reader_ = std::thread([c = child.get()] { c->ReadLoop(); });

  const std::string& prefix = o.listening_prefix;
  if (prefix.empty()) return child;
  std::string line;
  {
    std::unique_lock lock(child->mu_);
    child->cv_.wait_for(lock, o.timeout, [&] {
      return child->out_.find('\n') != std::string::npos || child->drained_;
    });
    line = child->out_.substr(0, child->out_.find('\n'));
  }
  if (line.rfind(prefix, 0) != 0) {
    *why = args[0] + " did not say \"" + prefix + "…\"; stdout: \"" + child->Stdout() +
           "\"; stderr:\n" + child->Log();
    return nullptr;
  }
  child->address_ = line.substr(prefix.size());
  return child;
}

ChildProcess::~ChildProcess() {
  if (pid_ > 0) {
    kill(pid_, SIGKILL);
    Reap(/*block=*/true);
  }
  // A grandchild may still hold the pipes: stop reading rather than wait for it.
  stop_reading_ = true;
  if (reader_.joinable()) reader_.join();
  if (out_fd_ >= 0) close(out_fd_);
  if (err_fd_ >= 0) close(err_fd_);
}

void ChildProcess::ReadLoop() {
  bool out_open = true;
  bool err_open = err_fd_ >= 0;
  while ((out_open || err_open) && !stop_reading_) {
    pollfd fds[2] = {{out_open ? out_fd_ : -1, POLLIN, 0}, {err_open ? err_fd_ : -1, POLLIN, 0}};
    // The timeout only bounds how long the destructor waits to stop us.
    if (poll(fds, 2, 100) < 0) break;
    for (int i = 0; i < 2; ++i) {
      if (fds[i].fd < 0 || (fds[i].revents & (POLLIN | POLLHUP | POLLERR)) == 0) continue;
      char buf[16384];
      const ssize_t n = read(fds[i].fd, buf, sizeof buf);
      if (n <= 0) {
        (i == 0 ? out_open : err_open) = false;
        continue;
      }
      std::lock_guard lock(mu_);
      (i == 0 ? out_ : err_).append(buf, static_cast<std::size_t>(n));
      cv_.notify_all();
    }
  }
  std::lock_guard lock(mu_);
  drained_ = true;
  cv_.notify_all();
}

std::optional<int> ChildProcess::Reap(bool block) {
  if (pid_ > 0) {
    int status = 0;
    if (waitpid(pid_, &status, block ? 0 : WNOHANG) == pid_) {
      pid_ = -1;
      exit_code_ = ExitCode(status);
    }
  }
  return exit_code_;
}

bool ChildProcess::AwaitDrained(SteadyClock::time_point until) {
  std::unique_lock lock(mu_);
  return cv_.wait_until(lock, until, [&] { return drained_; });
}

bool ChildProcess::Alive() { return pid_ > 0 && !Reap(/*block=*/false).has_value(); }

std::optional<int> ChildProcess::Wait(std::chrono::milliseconds within) {
  const auto until = SteadyClock::now() + within;
  while (!Reap(/*block=*/false)) {
    if (pid_ <= 0) return std::nullopt;  // never started
    if (SteadyClock::now() >= until) return std::nullopt;
    // A child's exit cannot be awaited with a timeout portably; poll it.
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  // It exited: its pipes reach EOF as soon as the reader has taken the rest.
  // Grace past `within` for that, so a child that exited in time is not
  // reported late; only a grandchild holding the pipes uses it up.
  AwaitDrained(std::max(until, SteadyClock::now() + std::chrono::seconds(2)));
  return exit_code_;
}

std::optional<int> ChildProcess::Stop(int signal, std::chrono::milliseconds within) {
  if (pid_ > 0 && signal != 0) kill(pid_, signal);
  return Wait(within);
}

std::string ChildProcess::Stdout() const {
  std::lock_guard lock(mu_);
  return out_;
}

std::string ChildProcess::Log() const {
  if (options_.log.empty()) {
    std::lock_guard lock(mu_);
    return err_;
  }
  std::ifstream in(options_.log);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

bool ChildProcess::WaitForStdout(std::string_view text, std::chrono::milliseconds within) {
  std::unique_lock lock(mu_);
  cv_.wait_for(lock, within,
               [&] { return out_.find(text) != std::string::npos || drained_; });
  return out_.find(text) != std::string::npos;
}

bool ChildProcess::WaitForLog(std::string_view text, std::chrono::milliseconds within) {
  if (options_.log.empty()) {
    std::unique_lock lock(mu_);
    cv_.wait_for(lock, within,
                 [&] { return err_.find(text) != std::string::npos || drained_; });
    return err_.find(text) != std::string::npos;
  }
  // The child writes the file itself: nothing to be woken by, so poll it.
  const auto until = SteadyClock::now() + within;
  while (Log().find(text) == std::string::npos) {
    if (SteadyClock::now() >= until || !Alive()) return Log().find(text) != std::string::npos;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

ProcessResult RunProcess(const std::vector<std::string>& argv, std::chrono::milliseconds timeout,
                         const std::vector<std::string>& env) {
  ProcessResult result;
  std::string why;
  auto child = ChildProcess::Start(
      {.binary = argv.front(), .args = {argv.begin() + 1, argv.end()}, .env = env}, &why);
  if (!child) {
    result.err = why;
    return result;
  }
  std::optional<int> code = child->Wait(timeout);
  const bool killed = !code;
  if (killed) code = child->Stop(SIGKILL, std::chrono::seconds(10));
  result.exit_code = code.value_or(-1);
  result.out = child->Stdout();
  result.err = child->Log();
  if (killed) result.err += "\n[test: killed after " + std::to_string(timeout.count()) + " ms]";
  return result;
}

}  // namespace valet::support
