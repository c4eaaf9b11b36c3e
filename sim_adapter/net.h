// Small POSIX socket helpers shared by DssLink and valet-sim: an owning file
// descriptor, "host:port" endpoints, a listening socket, a non-blocking
// connect, and a self-pipe that wakes a poll() loop. IPv4 only, like dss.
#ifndef VALET_SIM_ADAPTER_NET_H_
#define VALET_SIM_ADAPTER_NET_H_

#include <cstdint>
#include <string>
#include <string_view>

#include "common/status.h"

namespace valet::net {

// Owns a file descriptor; closes it on destruction.
class UniqueFd {
 public:
  UniqueFd() = default;
  explicit UniqueFd(int fd) : fd_(fd) {}
  UniqueFd(UniqueFd&& other) noexcept : fd_(other.Release()) {}
  UniqueFd& operator=(UniqueFd&& other) noexcept;
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;
  ~UniqueFd() { Reset(); }

  int get() const { return fd_; }
  bool valid() const { return fd_ >= 0; }
  int Release();
  void Reset();

 private:
  int fd_ = -1;
};

struct Endpoint {
  std::string host;
  uint16_t port = 0;
  std::string ToString() const;
};

// "127.0.0.1:54321", "localhost:0". The port is required.
Result<Endpoint> ParseEndpoint(std::string_view text);

// A Status for a failed system call: "<what>: <strerror(errno)>".
Status ErrnoStatus(std::string_view what);

Status SetNonBlocking(int fd);

// A non-blocking listening socket bound to `endpoint` (port 0 picks a free
// port). `bound` receives the address actually bound.
Result<UniqueFd> ListenTcp(const Endpoint& endpoint, Endpoint* bound);

// Starts a non-blocking connect. When `*in_progress` is set, wait for the
// socket to become writable, then call FinishConnect.
Result<UniqueFd> StartConnect(const Endpoint& endpoint, bool* in_progress);
Status FinishConnect(int fd);

// Writes as much of `data` as the socket takes now; returns bytes written
// (0 when it would block) or an error when the peer is gone.
Result<size_t> SendSome(int fd, std::string_view data);

// Wakes a thread blocked in poll(): it polls read_fd(); others call Notify().
class WakePipe {
 public:
  WakePipe();  // aborts if the process is out of file descriptors
  int read_fd() const { return read_.get(); }
  void Notify();  // async-signal-safe
  void Drain();

 private:
  UniqueFd read_;
  UniqueFd write_;
};

}  // namespace valet::net

#endif  // VALET_SIM_ADAPTER_NET_H_
