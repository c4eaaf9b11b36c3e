#include "sim_adapter/net.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace valet::net {

UniqueFd& UniqueFd::operator=(UniqueFd&& other) noexcept {
  if (this != &other) {
    Reset();
    fd_ = other.Release();
  }
  return *this;
}

int UniqueFd::Release() {
  int fd = fd_;
  fd_ = -1;
  return fd;
}

void UniqueFd::Reset() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

std::string Endpoint::ToString() const { return host + ":" + std::to_string(port); }

Result<Endpoint> ParseEndpoint(std::string_view text) {
  const size_t colon = text.rfind(':');
  if (colon == std::string_view::npos || colon == 0) {
    return Status::InvalidArgument("address \"" + std::string(text) +
                                   "\" is not HOST:PORT (for example 127.0.0.1:54321)");
  }
  std::string_view port_text = text.substr(colon + 1);
  unsigned port = 0;
  auto [ptr, ec] = std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
  if (ec != std::errc() || ptr != port_text.data() + port_text.size() || port > 65535) {
    return Status::InvalidArgument("address \"" + std::string(text) + "\": port \"" +
                                   std::string(port_text) + "\" is not in 0..65535");
  }
  return Endpoint{std::string(text.substr(0, colon)), static_cast<uint16_t>(port)};
}

Status ErrnoStatus(std::string_view what) {
  const int err = errno;
  return Status::Unavailable(std::string(what) + ": " + std::strerror(err));
}

Status SetNonBlocking(int fd) {
  int flags = ::fcntl(fd, F_GETFL, 0);
  if (flags < 0 || ::fcntl(fd, F_SETFL, flags | O_NONBLOCK) < 0) {
    return ErrnoStatus("fcntl(O_NONBLOCK)");
  }
  return Status::Ok();
}

namespace {

Result<sockaddr_in> Resolve(const Endpoint& endpoint) {
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  const int rc = ::getaddrinfo(endpoint.host.c_str(), nullptr, &hints, &found);
  if (rc != 0 || found == nullptr) {
    return Status::InvalidArgument("cannot resolve host \"" + endpoint.host +
                                   "\": " + ::gai_strerror(rc));
  }
  sockaddr_in addr{};
  std::memcpy(&addr, found->ai_addr, sizeof addr);
  ::freeaddrinfo(found);
  addr.sin_port = htons(endpoint.port);
  return addr;
}

}  // namespace

Result<UniqueFd> ListenTcp(const Endpoint& endpoint, Endpoint* bound) {
  VALET_ASSIGN_OR_RETURN(auto addr, Resolve(endpoint));
  UniqueFd fd(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0));
  if (!fd.valid()) return ErrnoStatus("socket");
  int one = 1;
  ::setsockopt(fd.get(), SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (::bind(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof addr) < 0) {
    return ErrnoStatus("bind " + endpoint.ToString());
  }
  if (::listen(fd.get(), 16) < 0) return ErrnoStatus("listen " + endpoint.ToString());
  VALET_RETURN_IF_ERROR(SetNonBlocking(fd.get()));
  if (bound != nullptr) {
    sockaddr_in actual{};
    socklen_t len = sizeof actual;
    if (::getsockname(fd.get(), reinterpret_cast<sockaddr*>(&actual), &len) < 0) {
      return ErrnoStatus("getsockname");
    }
    char host[INET_ADDRSTRLEN] = {};
    ::inet_ntop(AF_INET, &actual.sin_addr, host, sizeof host);
    *bound = Endpoint{host, ntohs(actual.sin_port)};
  }
  return fd;
}

Result<UniqueFd> StartConnect(const Endpoint& endpoint, bool* in_progress) {
  VALET_ASSIGN_OR_RETURN(auto addr, Resolve(endpoint));
  UniqueFd fd(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0));
  if (!fd.valid()) return ErrnoStatus("socket");
  // Commands are tiny and latency matters more than packet count.
  int one = 1;
  ::setsockopt(fd.get(), IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  *in_progress = false;
  if (::connect(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof addr) < 0) {
    if (errno != EINPROGRESS) return ErrnoStatus("connect " + endpoint.ToString());
    *in_progress = true;
  }
  return fd;
}

Status FinishConnect(int fd) {
  int err = 0;
  socklen_t len = sizeof err;
  if (::getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len) < 0) return ErrnoStatus("getsockopt");
  if (err != 0) {
    errno = err;
    return ErrnoStatus("connect");
  }
  return Status::Ok();
}

Result<size_t> SendSome(int fd, std::string_view data) {
  while (true) {
    ssize_t n = ::send(fd, data.data(), data.size(), MSG_NOSIGNAL);
    if (n >= 0) return static_cast<size_t>(n);
    if (errno == EINTR) continue;
    if (errno == EAGAIN || errno == EWOULDBLOCK) return size_t{0};
    return ErrnoStatus("send");
  }
}

WakePipe::WakePipe() {
  int fds[2];
  if (::pipe2(fds, O_NONBLOCK | O_CLOEXEC) < 0) {
    std::perror("valet: pipe2");
    std::abort();
  }
  read_ = UniqueFd(fds[0]);
  write_ = UniqueFd(fds[1]);
}

void WakePipe::Notify() {
  const char byte = 1;
  // A full pipe already guarantees a wake-up, so a failed write is fine.
  [[maybe_unused]] ssize_t n = ::write(write_.get(), &byte, 1);
}

void WakePipe::Drain() {
  char buf[64];
  while (::read(read_.get(), buf, sizeof buf) > 0) {
  }
}

}  // namespace valet::net
