// DssLink: a car's TCP connection to dss (or valet-sim).
//
// One reader thread owns the socket: it connects, reconnects with exponential
// backoff when the simulator goes away, parses every `poses` message into the
// latest snapshot of all robots, and writes the commands queued by Send().
// A link is bound to one robot and refuses to command any other, because a
// car commands its own robot only (sim_adapter/README.md,
// "Protocol as implemented").
//
// The control loop is meant to be driven by pose updates: WaitForPoses()
// blocks until a newer snapshot arrives, or `on_poses` is called for each.
#ifndef VALET_SIM_ADAPTER_DSS_LINK_H_
#define VALET_SIM_ADAPTER_DSS_LINK_H_

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "common/mutex.h"
#include "common/status.h"
#include "sim_adapter/clock.h"
#include "sim_adapter/net.h"
#include "sim_adapter/protocol.h"

namespace valet::dss {

struct PoseSnapshot {
  uint64_t sequence = 0;           // poses messages received so far; 0: none yet
  Clock::time_point received_at{};  // by the link's clock
  Poses poses;
};

struct DssLinkOptions {
  net::Endpoint sim{"127.0.0.1", 54321};
  int robot_id = 0;
  // The own robot's pose is stale when no `poses` listing it arrived for this long.
  std::chrono::milliseconds stale_after{500};
  std::chrono::milliseconds initial_backoff{50};
  std::chrono::milliseconds max_backoff{2000};
  std::chrono::milliseconds connect_timeout{2000};
  // Called on the reader thread after each `poses` message; must be quick and
  // must not destroy the link.
  std::function<void(const PoseSnapshot&)> on_poses;
};

struct LinkCounters {
  uint64_t connects = 0;            // successful connections
  uint64_t poses_received = 0;
  uint64_t malformed_messages = 0;  // rejected by the parser, then skipped
  std::string last_error;           // latest connect/parse problem, for logs
};

class DssLink {
 public:
  // Checks the options and starts the reader thread, which connects in the
  // background. `clock` (default: the steady clock) must outlive the link.
  static Result<std::unique_ptr<DssLink>> Start(DssLinkOptions options,
                                                const Clock* clock = nullptr);
  ~DssLink();  // stops the thread and closes the socket
  DssLink(const DssLink&) = delete;
  DssLink& operator=(const DssLink&) = delete;

  int robot_id() const { return options_.robot_id; }

  // Sends `set 1 <command>`. PERMISSION_DENIED when command.id is not this
  // link's robot; UNAVAILABLE while disconnected. Nothing is kept for a later
  // connection: an old command must never move a car after a reconnect.
  Status Send(const WheelCommand& command);
  Status SendWheels(double left, double right, Leds leds = {});

  PoseSnapshot Snapshot() const;
  // The own robot's latest pose, if it has ever been listed.
  std::optional<RobotPose> OwnPose() const;
  // True when the own robot has not been listed within stale_after (or ever).
  bool IsStale() const;
  bool IsConnected() const;

  // Waits until a snapshot newer than `after_sequence` exists and returns it;
  // nullopt when `timeout` (real time) passes first.
  std::optional<PoseSnapshot> WaitForPoses(uint64_t after_sequence,
                                           std::chrono::milliseconds timeout) const;

  LinkCounters counters() const;

 private:
  DssLink(DssLinkOptions options, const Clock* clock);
  void Run();
  // Returns a connected socket, or an invalid one when stopping.
  net::UniqueFd ConnectWithBackoff();
  void Serve(int fd);  // until the peer goes away or the link stops
  void OnMessage(const std::string& text);
  void SetError(std::string error);

  const DssLinkOptions options_;
  const Clock* const clock_;
  net::WakePipe wake_;

  mutable Mutex mu_;
  mutable CondVar poses_cv_;
  bool stopping_ VALET_GUARDED_BY(mu_) = false;
  bool connected_ VALET_GUARDED_BY(mu_) = false;
  std::string outbox_ VALET_GUARDED_BY(mu_);  // bytes not yet written
  PoseSnapshot snapshot_ VALET_GUARDED_BY(mu_);
  std::optional<RobotPose> own_pose_ VALET_GUARDED_BY(mu_);
  Clock::time_point own_pose_at_ VALET_GUARDED_BY(mu_){};
  LinkCounters counters_ VALET_GUARDED_BY(mu_);

  std::thread reader_;  // last: starts after every field above exists
};

}  // namespace valet::dss

#endif  // VALET_SIM_ADAPTER_DSS_LINK_H_
