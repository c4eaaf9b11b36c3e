// valet-server's serving part: the ledger over its SQLite database, the
// Fleet and Admin services, server reflection (v1 and v1alpha) and the
// standard health service, on one listening address. main() only parses flags, starts this,
// waits for a signal and drains it.
#ifndef VALET_SERVER_RPC_VALET_SERVER_H_
#define VALET_SERVER_RPC_VALET_SERVER_H_

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <memory>
#include <string>

#include "common/status.h"
#include "server/ledger/ledger.h"
#include "server/lot/lot.h"
#include "server/manager/manager_loop.h"
#include "server/manager/parking_manager.h"
#include "server/metrics/metrics_http.h"
#include "server/metrics/server_metrics.h"
#include "server/rpc/access_policy.h"
#include "server/rpc/heartbeat_watchdog.h"
#include "server/rpc/manager_port.h"
#include "server/rpc/reflection_v1.h"
#include "server/rpc/rpc_core.h"
#include "server/rpc/services.h"

namespace valet::rpc {

struct ServerConfig {
  // Without TLS only a loopback address is accepted (access_policy.h).
  std::string listen = "127.0.0.1:50051";  // port 0 picks a free one
  std::string db_path = "valet.db";
  std::chrono::milliseconds drain_timeout{5000};  // calls still running after it are cancelled
  int max_message_bytes = 1 << 20;  // larger requests fail with RESOURCE_EXHAUSTED
  RpcLimits limits;
  ManagerOptions manager;  // the parking manager's policy switches
  // TLS, mTLS car identity, operator tokens. Default: plaintext, loopback
  // only, Admin open (what tests and scripts/demo run).
  SecurityConfig security;
  // Called once, from the manager's thread, when the lot's ordered shutdown
  // is complete: the owner should Drain() and end the process (exit 0).
  std::function<void()> on_lot_stopped;
  // Several servers on one PostgreSQL database: the lease epoch this process
  // took (server/store/pg_lease.h); every commit is refused by the database
  // once another process holds a newer one. 0: no lease (one server).
  Epoch fence_epoch = 0;
  // HOST:PORT for GET /metrics (Prometheus text format); empty: not served.
  // The metrics are kept either way (a few atomics).
  std::string metrics_listen;
};

// Plaintext without --tls-cert; TLS with it; with --tls-ca the handshake
// also requires a client certificate (mTLS). Shared with StandbyServer.
Result<std::shared_ptr<grpc::ServerCredentials>> ServingCredentials(const SecurityConfig& s);

class ValetServer {
 public:
  // Opens (creating or migrating) the database, loads the ledger, forgets
  // waiting requests whose calls died with the previous process, gives every
  // known car one heartbeat timeout to reconnect, and starts serving.
  // UNAVAILABLE when the address cannot be bound; INVALID_ARGUMENT when the
  // security settings are refused (CheckServingSecurity) or a PEM file is
  // unusable. `lot` must outlive it.
  static Result<std::unique_ptr<ValetServer>> Start(const Lot& lot, ServerConfig config);
  ~ValetServer();  // drains if Drain() was not called

  int port() const { return port_; }
  int metrics_port() const;  // 0 when --metrics-listen is off

  // Health goes NOT_SERVING, waiting calls and watchers are told the server
  // is going, cars are sent `shutdown`, and in-flight calls get until the
  // drain timeout before they are cancelled. Then the database is closed.
  void Drain();
  // Steps down at once, for a server whose lease is lost: NOT_SERVING,
  // every call cancelled, nothing sent to the cars (they reconnect to the
  // new active), the database closed.
  void Abandon();

 private:
  ValetServer() = default;
  Status Resume();

  Status StartMetrics(const Lot& lot);

  ServerConfig config_;
  // Built in this order, each taking references to the ones before it; the
  // ledger's listener reaches the outlets, which post to the manager's loop,
  // so both outlive the ledger. Drain stops them in its own order.
  std::unique_ptr<metrics::ServerMetrics> metrics_;
  std::unique_ptr<ManagerLoop> manager_;  // started once the ledger is open
  std::unique_ptr<Outlets> outlets_;
  std::unique_ptr<Ledger> ledger_;
  std::unique_ptr<RpcCore> core_;
  std::unique_ptr<ManagerPort> manager_port_;  // the manager's; it uses core_
  AccessPolicy access_;  // read by the services' threads; set before they start
  std::unique_ptr<FleetService> fleet_;
  std::unique_ptr<AdminService> admin_;
  std::shared_ptr<ReflectionV1Service> reflection_v1_;  // shared with the builder's plugin
  std::unique_ptr<HeartbeatWatchdog> watchdog_;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<metrics::MetricsEndpoint> metrics_endpoint_;  // reads core_ and ledger_
  int port_ = 0;
  bool drained_ = false;
};

}  // namespace valet::rpc

#endif  // VALET_SERVER_RPC_VALET_SERVER_H_
