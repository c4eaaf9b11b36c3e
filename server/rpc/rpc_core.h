// What every RPC handler shares: the lot, the ledger, the sessions, the
// grant board, the event hub, and the server's own state (draining, lot
// shut down). Handlers only ever change reservations through the Ledger;
// audit queries go through an AuditSource on its own read connection.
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

#include "common/status.h"
#include "server/audit/audit_source.h"
#include "server/ledger/ledger.h"
#include "server/lot/lot.h"
#include "server/manager/manager_loop.h"
#include "server/metrics/server_metrics.h"
#include "server/rpc/call_workers.h"
#include "server/rpc/event_hub.h"
#include "server/rpc/grant_board.h"
#include "server/rpc/session_registry.h"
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
  // They also bound a group commit: with 8, a thousand cars' arrivals and
  // reservations queued for them (grant p50 350 ms against 130 ms with 64,
  // bench/README.md swarm).
  int call_workers = 32;
};

using AuditSourceFactory = std::function<Result<std::unique_ptr<AuditSource>>()>;

class RpcCore {
 public:
  RpcCore(const Lot& lot, AuditSourceFactory open_audit, RpcLimits limits = {});

  // The ledger's listener, wired to the grant board, the event hub and the
  // log. Give it to Ledger::Open, then SetLedger.
  LedgerListener Listener();
  void SetLedger(Ledger* ledger) { ledger_ = ledger; }
  // Counted from the listener and the Fleet calls; set once, before Listener().
  void SetMetrics(metrics::ServerMetrics* metrics) { metrics_ = metrics; }
  metrics::ServerMetrics* metrics() { return metrics_; }

  // The parking manager's loop (set once at start, before serving).
  void SetManager(ManagerLoop* manager) { manager_ = manager; }
  ManagerLoop& manager() { return *manager_; }
  // Hands a car report to the parking manager, after the ledger applied it.
  void ToManager(std::function<void(ParkingManager&)> event) {
    if (manager_ != nullptr) manager_->Post(std::move(event));
  }

  const Lot& lot() const { return lot_; }
  Ledger& ledger() { return *ledger_; }
  SessionRegistry& sessions() { return sessions_; }
  GrantBoard& board() { return board_; }
  CallWorkers& workers() { return workers_; }
  WaitingCalls& waits() { return waits_; }
  // After the gRPC server has stopped: runs what the calls left queued (a
  // stream's end posted after its Finish), then stops the threads. Before
  // the manager and the ledger go.
  void StopCalls();
  EventHub& events() { return events_; }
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
  // callback given to SetOnLotStopped once (the process then exits).
  void LotStopped();
  bool lot_stopped() const { return lot_stopped_.load(); }
  void SetOnLotStopped(std::function<void()> then) { on_lot_stopped_ = std::move(then); }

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
                       const std::string& detail);

  // INVALID_ARGUMENT when `text` (named `field`) is too long, or empty and `required`.
  Status CheckText(const std::string& field, const std::string& text, bool required) const;

 private:
  const Lot& lot_;
  AuditSourceFactory open_audit_;
  RpcLimits limits_;
  Ledger* ledger_ = nullptr;
  ManagerLoop* manager_ = nullptr;
  metrics::ServerMetrics* metrics_ = nullptr;
  std::function<void()> on_lot_stopped_;  // set before serving
  SessionRegistry sessions_;
  GrantBoard board_;
  CallWorkers workers_;
  WaitingCalls waits_;  // after board_ and workers_, which it uses
  EventHub events_;
  std::atomic<bool> draining_{false};
  std::atomic<bool> lot_shut_down_{false};
  std::atomic<bool> lot_stopped_{false};
  mutable std::mutex mu_;
  std::string shutdown_reason_;  // guarded by mu_
  std::condition_variable idle_cv_;
  int calls_ = 0;                // guarded by mu_
  const std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
};

}  // namespace valet::rpc

#endif  // VALET_SERVER_RPC_RPC_CORE_H_
