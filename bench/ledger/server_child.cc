#include "bench/ledger/server_child.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

extern char** environ;

namespace valet::bench {
namespace {

std::string Tail(const std::string& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  const std::string all = s.str();
  return all.size() > 2000 ? all.substr(all.size() - 2000) : all;
}

}  // namespace

ServerChild::ServerChild(const std::string& binary, const std::string& lot_file,
                         const std::string& db, const std::string& log)
    : log_(log) {
  int fds[2];
  if (pipe(fds) != 0) throw std::runtime_error("valet-server: pipe failed");
  std::vector<std::string> args = {binary, "--listen", "127.0.0.1:0", "--db", db,
                                   "--lot", lot_file, "--log-level", "warn"};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&actions, fds[0]);
  posix_spawn_file_actions_addclose(&actions, fds[1]);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, log.c_str(),
                                   O_WRONLY | O_CREAT | O_APPEND, 0644);
  const int rc = posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(fds[1]);
  stdout_fd_ = fds[0];
  if (rc != 0) {
    pid_ = -1;
    throw std::runtime_error("valet-server: cannot spawn " + binary + ": error " + std::to_string(rc));
  }
  const std::string prefix = "valet-server listening on ";
  std::string out;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < until) {
    pollfd p{stdout_fd_, POLLIN, 0};
    if (poll(&p, 1, 100) <= 0) continue;
    char buf[256];
    const ssize_t n = read(stdout_fd_, buf, sizeof buf);
    if (n <= 0) break;  // it exited
    out.append(buf, static_cast<std::size_t>(n));
    const auto eol = out.find('\n');
    if (eol == std::string::npos) continue;
    if (out.rfind(prefix, 0) == 0) {
      address_ = out.substr(prefix.size(), eol - prefix.size());
      return;
    }
    break;
  }
  const std::string why = "valet-server did not come up; stdout: " + out + "\nstderr: " + Tail(log_);
  Stop();
  throw std::runtime_error(why);
}

ServerChild::~ServerChild() { Stop(); }

void ServerChild::Stop() {
  if (pid_ > 0) {
    kill(pid_, SIGTERM);
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    int status = 0;
    while (waitpid(pid_, &status, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() > until) {
        kill(pid_, SIGKILL);
        waitpid(pid_, &status, 0);
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    pid_ = -1;
  }
  if (stdout_fd_ >= 0) {
    close(stdout_fd_);
    stdout_fd_ = -1;
  }
}

}  // namespace valet::bench
