#include "support/sim_client.h"

#include <poll.h>
#include <sys/socket.h>

#include <algorithm>
#include <cerrno>
#include <iostream>

namespace valet::support {
namespace {

using Clock = std::chrono::steady_clock;

int MillisLeft(Clock::time_point deadline) {
  auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
  return static_cast<int>(std::max<std::chrono::milliseconds::rep>(0, left.count()));
}

}  // namespace

std::optional<SimClient> SimClient::Connect(uint16_t port) {
  bool in_progress = false;
  auto fd = net::StartConnect({"127.0.0.1", port}, &in_progress);
  if (!fd.ok()) return std::nullopt;
  if (in_progress) {
    pollfd p = {fd->get(), POLLOUT, 0};
    if (::poll(&p, 1, MillisLeft(Clock::now() + kSimClientWait)) <= 0) return std::nullopt;
    if (!net::FinishConnect(fd->get()).ok()) return std::nullopt;
  }
  SimClient c;
  c.fd_ = std::move(fd).value();
  return c;
}

bool SimClient::Send(std::string_view bytes) {
  const auto deadline = Clock::now() + kSimClientWait;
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

// The next message of `kind` ("poses", "stats"), skipping the others,
// parsed by `parse`; nullopt at the deadline, or (saying why) when it is
// malformed.
template <typename T>
std::optional<T> SimClient::NextOf(std::string_view kind,
                                   Result<T> (*parse)(std::string_view message),
                                   std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (auto m = NextMessage(std::chrono::milliseconds(MillisLeft(deadline)))) {
    if (m->rfind(kind, 0) != 0) continue;
    auto parsed = parse(*m);
    if (!parsed.ok()) {
      std::cerr << "malformed " << kind << " from valet-sim: " << parsed.status().message() << "\n";
      return std::nullopt;
    }
    return std::move(parsed).value();
  }
  return std::nullopt;
}

std::optional<dss::Poses> SimClient::NextPoses(std::chrono::milliseconds timeout) {
  return NextOf<dss::Poses>("poses", &dss::ParsePoses, timeout);
}

std::optional<dss::StatsReport> SimClient::NextStats(std::chrono::milliseconds timeout) {
  return NextOf<dss::StatsReport>("stats", &dss::ParseStats, timeout);
}

std::optional<dss::Poses> SimClient::PosesUntil(const std::function<bool(const dss::Poses&)>& done,
                                                std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (auto p = NextPoses(std::chrono::milliseconds(MillisLeft(deadline)))) {
    if (done(*p)) return p;
  }
  return std::nullopt;
}

}  // namespace valet::support
