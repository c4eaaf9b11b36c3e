// Where what the ledger announces goes out: the grant board (waiting calls
// and dispatches), the sessions (the cars' Drive streams), the event hub
// (watchers), the server's metrics and the parking manager's loop (stalls
// and deadlocks, which make_room may resolve). Built before the ledger,
// which takes its Listener() when it opens; RpcCore is built after, around
// the open ledger, and hands these to the handlers.
#ifndef VALET_SERVER_RPC_OUTLETS_H_
#define VALET_SERVER_RPC_OUTLETS_H_

#include <atomic>
#include <cstddef>
#include <string>

#include "server/ledger/grant_board.h"
#include "server/ledger/ledger.h"
#include "server/manager/manager_loop.h"
#include "server/metrics/server_metrics.h"
#include "server/rpc/event_hub.h"
#include "server/rpc/session_registry.h"

namespace valet::rpc {

class Outlets {
 public:
  // `max_watchers` WatchEvents streams at once, each at most
  // `watcher_queue` events behind. `metrics` and `manager` must outlive it.
  Outlets(metrics::ServerMetrics& metrics, ManagerLoop& manager, std::size_t max_watchers,
          std::size_t watcher_queue);
  Outlets(const Outlets&) = delete;
  Outlets& operator=(const Outlets&) = delete;

  // The ledger's listener, wired to all of the above and to the log.
  LedgerListener Listener();

  SessionRegistry& sessions() { return sessions_; }
  GrantBoard& board() { return board_; }
  EventHub& events() { return events_; }
  metrics::ServerMetrics& metrics() { return metrics_; }
  ManagerLoop& manager() { return manager_; }

  void PublishCarEvent(const std::string& car_id, const std::string& what,
                       const std::string& detail);

 private:
  metrics::ServerMetrics& metrics_;
  ManagerLoop& manager_;
  SessionRegistry sessions_;
  GrantBoard board_;
  EventHub events_;
  // An OnLotChanged is queued for the manager and has not run yet: a burst
  // of rows (a force-release of a hundred cars) makes one decision, not a
  // hundred.
  std::atomic<bool> lot_change_queued_ = false;
};

}  // namespace valet::rpc

#endif  // VALET_SERVER_RPC_OUTLETS_H_
