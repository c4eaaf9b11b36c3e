#include "tests/tools/process.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

extern char** environ;

namespace valet::testing {
namespace {

// Spawns argv with stdout and stderr on new pipes and stdin on /dev/null.
pid_t Spawn(const std::vector<std::string>& args, int* out_fd, int* err_fd) {
  int out[2];
  int err[2];
  if (pipe(out) != 0) return -1;
  if (pipe(err) != 0) {
    close(out[0]);
    close(out[1]);
    return -1;
  }
  std::vector<std::string> copy = args;
  std::vector<char*> argv;
  for (std::string& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, out[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, err[1], STDERR_FILENO);
  for (int fd : {out[0], out[1], err[0], err[1]}) posix_spawn_file_actions_addclose(&actions, fd);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(out[1]);
  close(err[1]);
  if (rc != 0) {
    close(out[0]);
    close(err[0]);
    return -1;
  }
  *out_fd = out[0];
  *err_fd = err[0];
  return pid;
}

int ExitCodeOf(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

// Reads both pipes until EOF on both or `until`; appends to the strings
// under `lock_and_append`.
template <typename Append>
bool Drain(int out_fd, int err_fd, std::chrono::steady_clock::time_point until, Append append) {
  bool out_open = true;
  bool err_open = true;
  while (out_open || err_open) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        until - std::chrono::steady_clock::now());
    if (left.count() <= 0) return false;
    pollfd fds[2] = {{out_open ? out_fd : -1, POLLIN, 0}, {err_open ? err_fd : -1, POLLIN, 0}};
    if (poll(fds, 2, static_cast<int>(std::min<long>(left.count(), 1000))) < 0) return false;
    for (int i = 0; i < 2; ++i) {
      if (fds[i].fd < 0 || (fds[i].revents & (POLLIN | POLLHUP | POLLERR)) == 0) continue;
      char buf[4096];
      const ssize_t n = read(fds[i].fd, buf, sizeof buf);
      if (n <= 0) {
        (i == 0 ? out_open : err_open) = false;
        continue;
      }
      append(i == 0, std::string_view(buf, static_cast<std::size_t>(n)));
    }
  }
  return true;
}

}  // namespace

ProcessResult RunProcess(const std::vector<std::string>& argv, std::chrono::milliseconds timeout) {
  ProcessResult result;
  int out_fd = -1;
  int err_fd = -1;
  const pid_t pid = Spawn(argv, &out_fd, &err_fd);
  if (pid < 0) {
    result.err = "cannot spawn " + argv.front();
    return result;
  }
  const bool finished =
      Drain(out_fd, err_fd, std::chrono::steady_clock::now() + timeout,
            [&](bool is_out, std::string_view data) { (is_out ? result.out : result.err) += data; });
  if (!finished) {
    kill(pid, SIGKILL);
    result.err += "\n[test: killed after " + std::to_string(timeout.count()) + " ms]";
  }
  close(out_fd);
  close(err_fd);
  int status = 0;
  waitpid(pid, &status, 0);
  result.exit_code = ExitCodeOf(status);
  return result;
}

CapturedProcess::CapturedProcess(std::vector<std::string> argv) {
  pid_ = Spawn(argv, &out_fd_, &err_fd_);
  if (pid_ > 0) reader_ = std::thread([this] { ReadLoop(); });
}

CapturedProcess::~CapturedProcess() {
  if (pid_ > 0) Stop(SIGKILL, std::chrono::seconds(10));
  if (reader_.joinable()) reader_.join();
  if (out_fd_ >= 0) close(out_fd_);
  if (err_fd_ >= 0) close(err_fd_);
}

void CapturedProcess::ReadLoop() {
  // No deadline: the child's exit (EOF on both pipes) ends the loop.
  Drain(out_fd_, err_fd_, std::chrono::steady_clock::time_point::max(),
        [&](bool is_out, std::string_view data) {
          std::lock_guard lock(mu_);
          (is_out ? out_ : err_) += data;
          cv_.notify_all();
        });
  std::lock_guard lock(mu_);
  closed_ = true;
  cv_.notify_all();
}

bool CapturedProcess::WaitFor(
    const std::function<bool(const std::string&, const std::string&)>& done,
    std::chrono::milliseconds timeout) {
  std::unique_lock lock(mu_);
  cv_.wait_for(lock, timeout, [&] { return done(out_, err_) || closed_; });
  return done(out_, err_);
}

bool CapturedProcess::WaitForOut(const std::string& text, std::chrono::milliseconds t) {
  return WaitFor([&](const std::string& o, const std::string&) {
    return o.find(text) != std::string::npos;
  }, t);
}

bool CapturedProcess::WaitForErr(const std::string& text, std::chrono::milliseconds t) {
  return WaitFor([&](const std::string&, const std::string& e) {
    return e.find(text) != std::string::npos;
  }, t);
}

std::optional<int> CapturedProcess::Stop(int signal, std::chrono::milliseconds within) {
  if (pid_ <= 0) return std::nullopt;
  if (signal != 0) kill(pid_, signal);
  // The child's streams close when it exits: wait for that, then reap it.
  bool in_time = true;
  {
    std::unique_lock lock(mu_);
    in_time = cv_.wait_for(lock, within, [&] { return closed_; });
  }
  if (!in_time) kill(pid_, SIGKILL);
  int status = 0;
  waitpid(pid_, &status, 0);
  pid_ = -1;
  if (!in_time) return std::nullopt;
  return ExitCodeOf(status);
}

std::string CapturedProcess::out() const {
  std::lock_guard lock(mu_);
  return out_;
}

std::string CapturedProcess::err() const {
  std::lock_guard lock(mu_);
  return err_;
}

}  // namespace valet::testing
