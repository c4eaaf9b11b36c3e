#include "tests/sim_adapter/sim_process.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

namespace valet::testing {
namespace {

using Clock = std::chrono::steady_clock;

int MillisLeft(Clock::time_point deadline) {
  auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
  return static_cast<int>(std::max<std::chrono::milliseconds::rep>(0, left.count()));
}

// Reads one '\n'-terminated line from `fd` by the deadline.
std::optional<std::string> ReadLine(int fd, Clock::time_point deadline) {
  std::string line;
  while (true) {
    pollfd p = {fd, POLLIN, 0};
    if (::poll(&p, 1, MillisLeft(deadline)) <= 0) return std::nullopt;
    char c;
    const ssize_t n = ::read(fd, &c, 1);
    if (n <= 0) return std::nullopt;
    if (c == '\n') return line;
    line.push_back(c);
  }
}

}  // namespace

std::optional<SimProcess> SimProcess::Start(std::vector<std::string> args) {
  bool has_listen = false;
  for (const auto& a : args) has_listen = has_listen || a == "--listen";
  if (!has_listen) {
    args.push_back("--listen");
    args.push_back("127.0.0.1:0");
  }
  char tmpl[] = "/tmp/valet-sim-stderr-XXXXXX";
  const int err_fd = ::mkstemp(tmpl);
  int out[2];
  if (err_fd < 0 || ::pipe2(out, O_CLOEXEC) < 0) return std::nullopt;
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(out[1], STDOUT_FILENO);
    ::dup2(err_fd, STDERR_FILENO);
    std::vector<char*> argv;
    std::string binary = VALET_SIM_BINARY;
    argv.push_back(binary.data());
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(binary.c_str(), argv.data());
    std::_Exit(127);
  }
  ::close(out[1]);
  ::close(err_fd);
  SimProcess sim;
  sim.pid_ = pid;
  sim.stdout_fd_ = out[0];
  sim.stderr_path_ = tmpl;
  auto line = ReadLine(sim.stdout_fd_, Clock::now() + kDeadline);
  const std::string prefix = "valet-sim listening on 127.0.0.1:";
  if (!line || line->rfind(prefix, 0) != 0) {
    std::cerr << "valet-sim did not start: stdout \"" << line.value_or("<nothing>")
              << "\", stderr \"" << sim.Stderr() << "\"\n";
    return std::nullopt;
  }
  sim.port_ = static_cast<uint16_t>(std::stoi(line->substr(prefix.size())));
  return sim;
}

SimProcess::SimProcess(SimProcess&& other) noexcept
    : pid_(other.pid_),
      stdout_fd_(other.stdout_fd_),
      stderr_path_(std::move(other.stderr_path_)),
      port_(other.port_) {
  other.pid_ = -1;
  other.stdout_fd_ = -1;
  other.stderr_path_.clear();
}

SimProcess::~SimProcess() {
  if (pid_ > 0) {
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
  }
  if (stdout_fd_ >= 0) ::close(stdout_fd_);
  if (!stderr_path_.empty()) ::unlink(stderr_path_.c_str());
}

bool SimProcess::Alive() {
  if (pid_ <= 0) return false;
  return ::waitpid(pid_, nullptr, WNOHANG) == 0;
}

int SimProcess::Terminate(std::string* stdout_rest) {
  if (pid_ <= 0) return -1;
  ::kill(pid_, SIGTERM);
  std::string rest;
  // Read stdout to EOF (the process closes it on exit), then reap.
  const auto deadline = Clock::now() + kDeadline;
  while (auto line = ReadLine(stdout_fd_, deadline)) rest += *line + "\n";
  int status = 0;
  ::waitpid(pid_, &status, 0);
  pid_ = -1;
  if (stdout_rest != nullptr) *stdout_rest = rest;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string SimProcess::Stderr() const {
  std::ifstream in(stderr_path_);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::optional<SimClient> SimClient::Connect(uint16_t port) {
  bool in_progress = false;
  auto fd = net::StartConnect({"127.0.0.1", port}, &in_progress);
  if (!fd.ok()) return std::nullopt;
  if (in_progress) {
    pollfd p = {fd->get(), POLLOUT, 0};
    if (::poll(&p, 1, MillisLeft(Clock::now() + kDeadline)) <= 0) return std::nullopt;
    if (!net::FinishConnect(fd->get()).ok()) return std::nullopt;
  }
  SimClient c;
  c.fd_ = std::move(fd).value();
  return c;
}

bool SimClient::Send(std::string_view bytes) {
  const auto deadline = Clock::now() + kDeadline;
  while (!bytes.empty()) {
    auto sent = net::SendSome(fd_.get(), bytes);
    if (!sent.ok()) return false;
    bytes.remove_prefix(*sent);
    if (!bytes.empty()) {
      pollfd p = {fd_.get(), POLLOUT, 0};
      if (::poll(&p, 1, MillisLeft(deadline)) <= 0) return false;
    }
  }
  return true;
}

std::optional<std::string> SimClient::NextMessage(std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  char buf[8192];
  while (true) {
    if (auto m = assembler_.Next()) {
      if (m->ok()) return **m;
      continue;
    }
    pollfd p = {fd_.get(), POLLIN, 0};
    if (::poll(&p, 1, MillisLeft(deadline)) <= 0) return std::nullopt;
    const ssize_t n = ::recv(fd_.get(), buf, sizeof buf, 0);
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
    if (n <= 0) return std::nullopt;
    assembler_.Feed(std::string_view(buf, static_cast<size_t>(n)));
  }
}

std::optional<dss::Poses> SimClient::NextPoses(std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (auto m = NextMessage(std::chrono::milliseconds(MillisLeft(deadline)))) {
    if (m->rfind("poses", 0) != 0) continue;
    auto poses = dss::ParsePoses(*m);
    if (!poses.ok()) {
      std::cerr << "malformed poses from valet-sim: " << poses.status().message() << "\n";
      return std::nullopt;
    }
    return *poses;
  }
  return std::nullopt;
}

std::optional<dss::StatsReport> SimClient::NextStats(std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (auto m = NextMessage(std::chrono::milliseconds(MillisLeft(deadline)))) {
    if (m->rfind("stats", 0) != 0) continue;
    auto stats = dss::ParseStats(*m);
    if (!stats.ok()) {
      std::cerr << "malformed stats from valet-sim: " << stats.status().message() << "\n";
      return std::nullopt;
    }
    return *stats;
  }
  return std::nullopt;
}

std::optional<dss::Poses> SimClient::PosesUntil(const std::function<bool(const dss::Poses&)>& done,
                                                std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (auto p = NextPoses(std::chrono::milliseconds(MillisLeft(deadline)))) {
    if (done(*p)) return p;
  }
  return std::nullopt;
}

bool Eventually(const std::function<bool()>& condition, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (!condition()) {
    if (Clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

}  // namespace valet::testing
