// What every RPC handler shares: the lot, the ledger, the parking manager's
// loop, the sessions, the grant board, the event hub (these three and the
// metrics are the Outlets, built before the ledger opens), the call
// workers, and the server's own state (draining, lot shut down). Built
// whole, once the ledger is open; nothing in it is set later. Handlers only
// ever change reservations through the Ledger; audit queries go through an
// AuditSource on its own read connection.
#ifndef VALET_SERVER_RPC_RPC_CORE_H_
#define VALET_SERVER_RPC_RPC_CORE_H_

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "common/mutex.h"
#include "common/status.h"
#include "server/audit/audit_source.h"
#include "server/ledger/ledger.h"
#include "server/lot/lot.h"
#include "server/manager/manager_loop.h"
#include "server/metrics/server_metrics.h"
#include "server/rpc/call_workers.h"
#include "server/rpc/outlets.h"
#include "server/rpc/waiting_calls.h"

namespace valet::rpc {

// The parking manager's clock: monotonic milliseconds.
inline std::int64_t ManagerNowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

struct RpcLimits {
  std::size_t max_watchers = 64;         // WatchEvents streams at once
  std::size_t watcher_queue = 10000;     // events a watcher may lag behind
  std::size_t max_text = 500;            // characters of a reason or detail
  std::int32_t default_audit_rows = 1000;
  std::int32_t max_audit_rows = 100000;
  // Threads running the blocking part of Fleet calls (CallWorkers): each
  // waits for a ledger commit at most, so a few serve any number of cars.
  // Reservations, arrivals and departures hold none while their commit is
  // made (the ledger's asynchronous forms), so these no longer bound a
  // group commit; hellos, stream ends and exceptions still wait on them.
  int call_workers = 32;
};

using AuditSourceFactory = std::function<Result<std::unique_ptr<AuditSource>>()>;

class RpcCore {
 public:
  // `lot`, `outlets` and `ledger` must outlive it. `on_lot_stopped` is
  // called once, when the lot's ordered shutdown is complete (LotStopped).
  RpcCore(const Lot& lot, Outlets& outlets, Ledger& ledger, AuditSourceFactory open_audit,
          RpcLimits limits, std::function<void()> on_lot_stopped);
  RpcCore(const RpcCore&) = delete;
  RpcCore& operator=(const RpcCore&) = delete;

  metrics::ServerMetrics& metrics() { return outlets_.metrics(); }
  ManagerLoop& manager() { return outlets_.manager(); }
  // Hands a car report to the parking manager, after the ledger applied it.
  void ToManager(std::function<void(ParkingManager&)> event) {
    outlets_.manager().Post(std::move(event));
  }

  const Lot& lot() const { return lot_; }
  Ledger& ledger() { return ledger_; }
  SessionRegistry& sessions() { return outlets_.sessions(); }
  GrantBoard& board() { return outlets_.board(); }
  CallWorkers& workers() { return workers_; }
  WaitingCalls& waits() { return waits_; }
  // After the gRPC server has stopped: runs what the calls left queued (a
  // stream's end posted after its Finish), then stops the threads. Before
  // the manager and the ledger go.
  void StopCalls();
  EventHub& events() { return outlets_.events(); }
  const RpcLimits& limits() const { return limits_; }
  Result<std::unique_ptr<AuditSource>> OpenAudit() { return open_audit_(); }
  std::chrono::steady_clock::time_point started() const { return started_; }

  // OK when new work (reservations, dispatches) is accepted; UNAVAILABLE
  // while the server drains; FAILED_PRECONDITION after Admin.Shutdown.
  Status AcceptingWork() const;
  bool draining() const { return draining_.load(); }
  void BeginDrain();
  // Admin.Shutdown: no new grants from now on. False if it already was.
  bool ShutDownLot(const std::string& reason);
  // The ordered shutdown is complete: every car is being told `shutdown`,
  // so their streams closing is expected (no quarantine). Calls the
  // constructor's `on_lot_stopped` once (the process then exits).
  void LotStopped();
  bool lot_stopped() const { return lot_stopped_.load(); }

  // Counts a Fleet/Admin call while it runs, so a drain can tell when every
  // call has finished (gRPC's own shutdown also waits for idle connections
  // to close, which a client may never do).
  class CallScope {
   public:
    explicit CallScope(RpcCore& core);
    ~CallScope();
    CallScope(const CallScope&) = delete;
    CallScope& operator=(const CallScope&) = delete;

   private:
    RpcCore& core_;
  };
  // True when no call is running, or became so before `deadline`.
  bool WaitIdle(std::chrono::steady_clock::time_point deadline);

  void PublishCarEvent(const std::string& car_id, const std::string& what,
                       const std::string& detail) {
    outlets_.PublishCarEvent(car_id, what, detail);
  }

  // INVALID_ARGUMENT when `text` (named `field`) is too long, or empty and `required`.
  Status CheckText(const std::string& field, const std::string& text, bool required) const;

 private:
  const Lot& lot_;
  Outlets& outlets_;
  Ledger& ledger_;
  AuditSourceFactory open_audit_;
  RpcLimits limits_;
  const std::function<void()> on_lot_stopped_;
  CallWorkers workers_;
  WaitingCalls waits_;  // after workers_, which it uses
  std::atomic<bool> draining_{false};
  std::atomic<bool> lot_shut_down_{false};
  std::atomic<bool> lot_stopped_{false};
  mutable Mutex mu_;
  std::string shutdown_reason_ VALET_GUARDED_BY(mu_);
  CondVar idle_cv_;
  int calls_ VALET_GUARDED_BY(mu_) = 0;
  const std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
};

}  // namespace valet::rpc

#endif  // VALET_SERVER_RPC_RPC_CORE_H_
