// Marks cars lost when they fall silent: no report (heartbeat included) for
// longer than the lot's heartbeat_timeout_s. A lost car's holds are
// quarantined by the ledger — it may still be driving its grant — and its
// stream is ended so the car knows to reconnect.
#ifndef VALET_SERVER_RPC_HEARTBEAT_WATCHDOG_H_
#define VALET_SERVER_RPC_HEARTBEAT_WATCHDOG_H_

#include <chrono>
#include <thread>

#include "common/mutex.h"

#include "server/rpc/rpc_core.h"

namespace valet::rpc {

class HeartbeatWatchdog {
 public:
  // Checks every `timeout`/4 (at most every 100 ms).
  HeartbeatWatchdog(RpcCore& core, std::chrono::milliseconds timeout);
  ~HeartbeatWatchdog();  // stops the thread

  HeartbeatWatchdog(const HeartbeatWatchdog&) = delete;
  HeartbeatWatchdog& operator=(const HeartbeatWatchdog&) = delete;

 private:
  void Loop();
  void Sweep();

  RpcCore& core_;
  const std::chrono::milliseconds timeout_;
  const std::chrono::milliseconds period_;
  Mutex mu_;
  CondVar cv_;
  bool stopping_ VALET_GUARDED_BY(mu_) = false;
  std::thread thread_;
};

}  // namespace valet::rpc

#endif  // VALET_SERVER_RPC_HEARTBEAT_WATCHDOG_H_
