#include "tests/server/rpc/server_process.h"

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

ServerProcess::~ServerProcess() {
  if (pid_ > 0) Stop(SIGKILL, std::chrono::seconds(10));
  if (stdout_fd_ >= 0) close(stdout_fd_);
}

bool ServerProcess::Start(std::chrono::milliseconds timeout) {
  int pipe_fds[2];
  if (pipe(pipe_fds) != 0) {
    why_ = "pipe failed";
    return false;
  }
  std::vector<std::string> args = {VALET_SERVER_BIN, "--listen", "127.0.0.1:0", "--db",
                                   options_.db, "--log-level", "debug"};
  if (!options_.lot.empty()) {
    args.push_back("--lot");
    args.push_back(options_.lot);
  }
  args.insert(args.end(), options_.extra.begin(), options_.extra.end());
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&actions, pipe_fds[0]);
  posix_spawn_file_actions_addclose(&actions, pipe_fds[1]);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, options_.log.c_str(),
                                   O_WRONLY | O_CREAT | O_APPEND, 0644);
  const int rc = posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(pipe_fds[1]);
  stdout_fd_ = pipe_fds[0];
  if (rc != 0) {
    pid_ = -1;
    why_ = "posix_spawn failed: " + std::to_string(rc);
    return false;
  }

  const std::string prefix = "valet-server listening on ";
  std::string out;
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < until) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        until - std::chrono::steady_clock::now());
    pollfd p{stdout_fd_, POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(left.count()) + 1) <= 0) continue;
    char buf[256];
    const ssize_t n = read(stdout_fd_, buf, sizeof buf);
    if (n <= 0) break;  // the server exited
    out.append(buf, static_cast<std::size_t>(n));
    const auto line_end = out.find('\n');
    if (line_end == std::string::npos) continue;
    const std::string line = out.substr(0, line_end);
    if (line.rfind(prefix, 0) != 0) {
      why_ = "unexpected first line: " + line;
      return false;
    }
    address_ = line.substr(prefix.size());
    return true;
  }
  why_ = "no 'listening on' line; stdout was: " + out + "\nstderr:\n" + Log();
  return false;
}

std::optional<int> ServerProcess::Stop(int signal, std::chrono::milliseconds within) {
  if (pid_ <= 0) return std::nullopt;
  kill(pid_, signal);
  return AwaitExit(within);
}

std::optional<int> ServerProcess::AwaitExit(std::chrono::milliseconds within) {
  if (pid_ <= 0) return std::nullopt;
  const auto until = std::chrono::steady_clock::now() + within;
  while (true) {
    int status = 0;
    const pid_t r = waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      pid_ = -1;
      if (WIFEXITED(status)) return WEXITSTATUS(status);
      return 128 + WTERMSIG(status);
    }
    if (std::chrono::steady_clock::now() >= until) return std::nullopt;
    // A child's exit cannot be waited for with a timeout portably; poll it.
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

std::string ServerProcess::Log() const {
  std::ifstream in(options_.log);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace valet::testing
