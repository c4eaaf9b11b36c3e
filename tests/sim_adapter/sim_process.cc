#include "tests/sim_adapter/sim_process.h"

#include <poll.h>
#include <signal.h>
#include <sys/socket.h>

#include <algorithm>
#include <cerrno>
#include <iostream>
#include <thread>

namespace valet::testing {
namespace {

using Clock = std::chrono::steady_clock;

int MillisLeft(Clock::time_point deadline) {
  auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
  return static_cast<int>(std::max<std::chrono::milliseconds::rep>(0, left.count()));
}

}  // namespace

std::optional<SimProcess> SimProcess::Start(std::vector<std::string> args) {
  bool has_listen = false;
  for (const auto& a : args) has_listen = has_listen || a == "--listen";
  if (!has_listen) {
    args.push_back("--listen");
    args.push_back("127.0.0.1:0");
  }
  const std::string prefix = "valet-sim listening on 127.0.0.1:";
  std::string why;
  SimProcess sim;
  sim.child_ = ChildProcess::Start({.binary = VALET_SIM_BINARY,
                                    .args = std::move(args),
                                    .listening_prefix = prefix,
                                    .timeout = kDeadline},
                                   &why);
  if (!sim.child_) {
    std::cerr << "valet-sim did not start: " << why << "\n";
    return std::nullopt;
  }
  sim.port_ = static_cast<uint16_t>(std::stoi(sim.child_->address()));
  return sim;
}

bool SimProcess::Alive() { return child_ && child_->Alive(); }

int SimProcess::Terminate(std::string* stdout_rest) {
  if (!child_) return -1;
  const std::optional<int> code = child_->Stop(SIGTERM, kDeadline);
  if (stdout_rest != nullptr) {
    const std::string out = child_->Stdout();
    *stdout_rest = out.substr(std::min(out.size(), out.find('\n') + 1));
  }
  return code && *code < 128 ? *code : -1;
}

std::string SimProcess::Stderr() const { return child_ ? child_->Log() : std::string(); }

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
