#include "sim_adapter/dss_link.h"

#include <poll.h>
#include <sys/socket.h>

#include <algorithm>
#include <cerrno>
#include <utility>

#include "sim_adapter/message_assembler.h"

namespace valet::dss {
namespace {

// A simulator that stops reading must not make the car buffer without end;
// a few hundred commands is far more than a live connection ever holds.
constexpr size_t kMaxOutboxBytes = 64 * 1024;

const Clock& DefaultClock() {
  static const SteadyClock clock;
  return clock;
}

int ToPollTimeout(std::chrono::milliseconds ms) {
  return static_cast<int>(std::clamp<std::chrono::milliseconds::rep>(ms.count(), 0, 60'000));
}

}  // namespace

Result<std::unique_ptr<DssLink>> DssLink::Start(DssLinkOptions options, const Clock* clock) {
  if (options.robot_id < 0) {
    return Status::InvalidArgument("DssLink: robot id " + std::to_string(options.robot_id) +
                                   " is negative");
  }
  if (options.stale_after <= std::chrono::milliseconds::zero() ||
      options.initial_backoff <= std::chrono::milliseconds::zero() ||
      options.max_backoff < options.initial_backoff ||
      options.connect_timeout <= std::chrono::milliseconds::zero()) {
    return Status::InvalidArgument(
        "DssLink: stale_after, initial_backoff and connect_timeout must be positive and "
        "max_backoff >= initial_backoff");
  }
  return std::unique_ptr<DssLink>(
      new DssLink(std::move(options), clock != nullptr ? clock : &DefaultClock()));
}

DssLink::DssLink(DssLinkOptions options, const Clock* clock)
    : options_(std::move(options)), clock_(clock), reader_([this] { Run(); }) {}

DssLink::~DssLink() {
  {
    MutexLock lock(mu_);
    stopping_ = true;
  }
  wake_.Notify();
  poses_cv_.NotifyAll();
  reader_.join();
}

Status DssLink::Send(const WheelCommand& command) {
  if (command.id != options_.robot_id) {
    return Status::PermissionDenied("DssLink::Send: this link drives robot " +
                                    std::to_string(options_.robot_id) +
                                    ", refusing a command for robot " +
                                    std::to_string(command.id));
  }
  const std::string line = FormatSet(SetCommand{{command}});
  {
    MutexLock lock(mu_);
    if (!connected_) {
      return Status::Unavailable("DssLink::Send: not connected to " + options_.sim.ToString());
    }
    if (outbox_.size() + line.size() > kMaxOutboxBytes) {
      return Status::ResourceExhausted("DssLink::Send: " + options_.sim.ToString() +
                                       " is not reading its commands");
    }
    outbox_ += line;
  }
  wake_.Notify();
  return Status::Ok();
}

Status DssLink::SendWheels(double left, double right, Leds leds) {
  return Send(WheelCommand{options_.robot_id, left, right, leds});
}

PoseSnapshot DssLink::Snapshot() const {
  MutexLock lock(mu_);
  return snapshot_;
}

std::optional<RobotPose> DssLink::OwnPose() const {
  MutexLock lock(mu_);
  return own_pose_;
}

bool DssLink::IsStale() const {
  MutexLock lock(mu_);
  return !own_pose_.has_value() || clock_->Now() - own_pose_at_ > options_.stale_after;
}

bool DssLink::IsConnected() const {
  MutexLock lock(mu_);
  return connected_;
}

std::optional<PoseSnapshot> DssLink::WaitForPoses(uint64_t after_sequence,
                                                  std::chrono::milliseconds timeout) const {
  const auto until = std::chrono::steady_clock::now() + timeout;
  MutexLock lock(mu_);
  while (!stopping_ && snapshot_.sequence <= after_sequence && poses_cv_.WaitUntil(mu_, until)) {
  }
  if (snapshot_.sequence <= after_sequence) return std::nullopt;
  return snapshot_;
}

LinkCounters DssLink::counters() const {
  MutexLock lock(mu_);
  return counters_;
}

void DssLink::SetError(std::string error) {
  MutexLock lock(mu_);
  counters_.last_error = std::move(error);
}

void DssLink::Run() {
  while (true) {
    net::UniqueFd fd = ConnectWithBackoff();
    if (!fd.valid()) return;  // stopping
    Serve(fd.get());
    {
      MutexLock lock(mu_);
      connected_ = false;
      outbox_.clear();
      if (stopping_) return;
    }
  }
}

net::UniqueFd DssLink::ConnectWithBackoff() {
  std::chrono::milliseconds backoff = options_.initial_backoff;
  while (true) {
    {
      MutexLock lock(mu_);
      if (stopping_) return {};
    }
    bool in_progress = false;
    auto fd = net::StartConnect(options_.sim, &in_progress);
    Status status = fd.status();
    if (fd.ok() && in_progress) {
      pollfd fds[2] = {{fd->get(), POLLOUT, 0}, {wake_.read_fd(), POLLIN, 0}};
      const int n = ::poll(fds, 2, ToPollTimeout(options_.connect_timeout));
      if (n == 0) {
        status = Status::DeadlineExceeded("connect " + options_.sim.ToString() + ": timed out");
      } else if (fds[0].revents != 0) {
        status = net::FinishConnect(fd->get());
      } else {
        status = Status::Cancelled("connect interrupted");  // woken: re-check stopping_
      }
    }
    if (status.ok()) {
      MutexLock lock(mu_);
      connected_ = true;
      ++counters_.connects;
      return std::move(fd).value();
    }
    SetError(status.message());
    // Sleep for the backoff, but wake at once when the link is stopped.
    pollfd wake = {wake_.read_fd(), POLLIN, 0};
    ::poll(&wake, 1, ToPollTimeout(backoff));
    wake_.Drain();
    backoff = std::min(backoff * 2, options_.max_backoff);
  }
}

void DssLink::Serve(int fd) {
  MessageAssembler assembler;
  char buf[16 * 1024];
  while (true) {
    bool want_write = false;
    {
      MutexLock lock(mu_);
      if (stopping_) return;
      if (!outbox_.empty()) {
        auto sent = net::SendSome(fd, outbox_);
        if (!sent.ok()) {
          counters_.last_error = sent.status().message();
          return;
        }
        outbox_.erase(0, *sent);
        want_write = !outbox_.empty();
      }
    }
    pollfd fds[2] = {{fd, static_cast<short>(POLLIN | (want_write ? POLLOUT : 0)), 0},
                     {wake_.read_fd(), POLLIN, 0}};
    if (::poll(fds, 2, -1) < 0 && errno != EINTR) {
      SetError("poll failed");
      return;
    }
    if (fds[1].revents != 0) wake_.Drain();
    if ((fds[0].revents & (POLLIN | POLLHUP | POLLERR)) == 0) continue;
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n == 0) {
      SetError(options_.sim.ToString() + " closed the connection");
      return;
    }
    if (n < 0) {
      if (errno == EINTR || errno == EAGAIN || errno == EWOULDBLOCK) continue;
      SetError("recv: connection lost");
      return;
    }
    assembler.Feed(std::string_view(buf, static_cast<size_t>(n)));
    while (auto message = assembler.Next()) {
      if (message->ok()) {
        OnMessage(**message);
      } else {
        MutexLock lock(mu_);
        ++counters_.malformed_messages;
        counters_.last_error = message->status().message();
      }
    }
  }
}

void DssLink::OnMessage(const std::string& text) {
  auto message = ParseServerMessage(text);
  if (!message.ok()) {
    MutexLock lock(mu_);
    ++counters_.malformed_messages;
    counters_.last_error = message.status().message();
    return;
  }
  auto* poses = std::get_if<Poses>(&*message);
  if (poses == nullptr) return;  // a stats answer: not for the car
  PoseSnapshot copy;
  {
    MutexLock lock(mu_);
    snapshot_.sequence += 1;
    snapshot_.received_at = clock_->Now();
    snapshot_.poses = std::move(*poses);
    if (const RobotPose* own = snapshot_.poses.Find(options_.robot_id)) {
      own_pose_ = *own;
      own_pose_at_ = snapshot_.received_at;
    }
    ++counters_.poses_received;
    if (options_.on_poses) copy = snapshot_;
  }
  poses_cv_.NotifyAll();
  if (options_.on_poses) options_.on_poses(copy);
}

}  // namespace valet::dss
