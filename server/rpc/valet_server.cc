#include "server/rpc/valet_server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>
#include <spdlog/spdlog.h>

#include <sys/stat.h>

#include "common/credential_files.h"
#include "grpc/health/v1/health.pb.h"
#include "server/metrics/process_metrics.h"
#include "server/rpc/reflection_v1.h"
#include "server/store/open_store.h"
#include "server/store/pg_store.h"

namespace valet::rpc {
namespace {

double FileBytes(const std::string& path) {
  struct stat st {};
  return stat(path.c_str(), &st) == 0 ? static_cast<double>(st.st_size) : 0;
}

}  // namespace

// Plaintext without --tls-cert; TLS with it; with --tls-ca the handshake
// also requires a client certificate signed by that CA (mTLS), so a client
// without one never reaches a handler.
Result<std::shared_ptr<grpc::ServerCredentials>> ServingCredentials(const SecurityConfig& s) {
  if (!s.tls()) return grpc::InsecureServerCredentials();
  VALET_ASSIGN_OR_RETURN(auto cert, ReadPemFile("--tls-cert", s.tls_cert));
  VALET_ASSIGN_OR_RETURN(auto key, ReadPemFile("--tls-key", s.tls_key));
  grpc::SslServerCredentialsOptions options(
      s.mtls() ? GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY
               : GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE);
  options.pem_key_cert_pairs.push_back({key, cert});
  if (s.mtls()) {
    VALET_ASSIGN_OR_RETURN(auto ca, ReadPemFile("--tls-ca", s.tls_ca));
    options.pem_root_certs = ca;
  }
  return grpc::SslServerCredentials(options);
}


// The scrape-time metrics, read from the sessions and the ledger when
// Prometheus asks, and the endpoint if --metrics-listen is given.
Status ValetServer::StartMetrics(const Lot& lot) {
  metrics::Registry& r = metrics_->registry();
  RpcCore* core = core_.get();
  Ledger* ledger = ledger_.get();
  r.AddCollectedGauge("valet_cars", "cars the server knows of, by state (a car may be in several)",
                      [core] {
    double connected = 0, lost = 0, paused = 0, obstructed = 0, faulted = 0;
    for (const CarSession& c : core->sessions().All()) {
      connected += c.sink != nullptr && !c.lost ? 1 : 0;
      lost += c.lost ? 1 : 0;
      paused += c.paused ? 1 : 0;
      obstructed += c.obstructed ? 1 : 0;
      faulted += c.faulted ? 1 : 0;
    }
    return std::vector<metrics::Sample>{{{{"state", "connected"}}, connected},
                                        {{{"state", "lost"}}, lost},
                                        {{{"state", "paused"}}, paused},
                                        {{{"state", "obstructed"}}, obstructed},
                                        {{{"state", "faulted"}}, faulted}};
  });
  r.AddCollectedGauge("valet_connected_cars", "cars with an open Drive stream", [core] {
    return std::vector<metrics::Sample>{{{}, static_cast<double>(core->sessions().connected())}};
  });
  r.AddCollectedGauge("valet_waiting_requests", "reservation requests waiting for a grant",
                      [ledger] {
    return std::vector<metrics::Sample>{
        {{}, static_cast<double>(ledger->Snapshot().waiting.size())}};
  });
  r.AddCollectedGauge("valet_holds", "vertices held, by kind", [ledger] {
    std::map<std::string, double> by_kind = {
        {"reserved", 0}, {"occupied", 0}, {"quarantined", 0}, {"blocked", 0}};
    for (const HoldRecord& h : ledger->Snapshot().holds) by_kind[std::string(HoldKindName(h.kind))]++;
    std::vector<metrics::Sample> out;
    for (const auto& [kind, n] : by_kind) out.push_back({{{"kind", kind}}, n});
    return out;
  });
  const std::string db = config_.db_path;
  // A SQLite file's size; PostgreSQL reports its own (pg_database_size).
  if (!IsPostgresSpec(db)) {
    r.AddCollectedGauge("valet_database_size_bytes", "size of the ledger's SQLite database file",
                        [db] { return std::vector<metrics::Sample>{{{}, FileBytes(db)}}; });
    r.AddCollectedGauge("valet_database_wal_size_bytes", "size of its write-ahead log",
                        [db] { return std::vector<metrics::Sample>{{{}, FileBytes(db + "-wal")}}; });
  }
  metrics::AddProcessMetrics(r);
  const std::string lot_name = lot.name();
  r.AddCollectedGauge("valet_build_info", "always 1; the version and the lot served as labels",
                      [lot_name] {
    return std::vector<metrics::Sample>{{{{"version", VALET_VERSION}, {"lot", lot_name}}, 1}};
  });
  if (config_.metrics_listen.empty()) return Status::Ok();
  VALET_ASSIGN_OR_RETURN(auto endpoint, metrics::MetricsEndpoint::Start(config_.metrics_listen, r));
  metrics_endpoint_ = std::move(endpoint);
  spdlog::info("event=metrics_serving listen={} port={}", config_.metrics_listen,
               metrics_endpoint_->port());
  return Status::Ok();
}

int ValetServer::metrics_port() const {
  return metrics_endpoint_ ? metrics_endpoint_->port() : 0;
}

Result<std::unique_ptr<ValetServer>> ValetServer::Start(const Lot& lot, ServerConfig config) {
  std::unique_ptr<ValetServer> s(new ValetServer());
  s->config_ = std::move(config);
  const SecurityConfig& security = s->config_.security;
  VALET_RETURN_IF_ERROR(CheckServingSecurity(s->config_.listen, security,
                                             !security.operator_tokens.empty()));
  VALET_ASSIGN_OR_RETURN(auto credentials, ServingCredentials(security));
  s->access_ = AccessPolicy(security);
  // A postgresql:// URI selects PostgreSQL, anything else a SQLite file.
  // The active of several servers on one database fences its commits with
  // its lease epoch (pg_store.h).
  auto store = [&]() -> Result<std::unique_ptr<Store>> {
    if (s->config_.fence_epoch == 0 || !IsPostgresSpec(s->config_.db_path)) {
      return OpenStore(s->config_.db_path);
    }
    VALET_ASSIGN_OR_RETURN(auto pg, PgStore::Open(s->config_.db_path));
    pg->SetFence(s->config_.fence_epoch);
    return std::unique_ptr<Store>(std::move(pg));
  }();
  if (!store.ok()) return store.status().WithContext(DescribeStore(s->config_.db_path));
  const std::string db = s->config_.db_path;
  const RpcLimits& limits = s->config_.limits;
  s->metrics_ = std::make_unique<metrics::ServerMetrics>();
  s->manager_ = std::make_unique<ManagerLoop>(ManagerNowMs);
  s->outlets_ = std::make_unique<Outlets>(*s->metrics_, *s->manager_, limits.max_watchers,
                                          limits.watcher_queue);
  LedgerOptions options;
  options.listener = s->outlets_->Listener();
  options.metrics = s->metrics_->ledger();
  auto ledger = Ledger::Open(lot, std::move(store).value(), std::move(options));
  if (!ledger.ok()) return ledger.status().WithContext(DescribeStore(db));
  s->ledger_ = std::move(ledger).value();
  s->core_ = std::make_unique<RpcCore>(
      lot, *s->outlets_, *s->ledger_,
      [db]() -> Result<std::unique_ptr<AuditSource>> { return OpenAuditSource(db); }, limits,
      s->config_.on_lot_stopped);
  VALET_RETURN_IF_ERROR(s->Resume());
  s->manager_port_ = std::make_unique<ManagerPort>(*s->core_);
  auto manager =
      std::make_unique<ParkingManager>(lot, *s->manager_port_, ManagerNowMs, s->config_.manager);
  // Missions and the pick-up queue as the last process left them (issue 16);
  // before serving, so every car's reconnection finds its mission. What the
  // ledger announced since it opened (stalls) is queued for it meanwhile.
  manager->Resume(s->ledger_->manager_at_open());
  s->manager_->Start(std::move(manager));

  grpc::EnableDefaultHealthCheckService(true);
  // gRPC's default health service is not built from generated code, so its
  // descriptor reaches the generated pool (where reflection looks) only
  // through health.pb.cc; naming one of its symbols keeps the linker from
  // dropping that object.
  (void)grpc::health::v1::HealthCheckRequest::descriptor();
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();  // v1alpha
  s->reflection_v1_ = std::make_shared<ReflectionV1Service>();
  s->fleet_ = std::make_unique<FleetService>(*s->core_, s->access_);
  s->admin_ = std::make_unique<AdminService>(*s->core_, s->access_);
  grpc::ServerBuilder builder;
  builder.AddListeningPort(s->config_.listen, credentials, &s->port_);
  builder.RegisterService(s->fleet_.get());
  builder.RegisterService(s->admin_.get());
  builder.SetMaxReceiveMessageSize(s->config_.max_message_bytes);
  builder.SetOption(MakeReflectionV1Option(s->reflection_v1_));
  s->server_ = builder.BuildAndStart();
  if (!s->server_ || s->port_ == 0) {
    if (security.tls()) {
      return Status::Unavailable(
          "cannot listen on " + s->config_.listen + " with TLS: the address is in use or not an "
          "address:port, or --tls-key " + security.tls_key + " is not the private key of "
          "--tls-cert " + security.tls_cert);
    }
    return Status::Unavailable("cannot listen on " + s->config_.listen +
                               " (in use, or not an address:port); pick another with --listen");
  }
  VALET_RETURN_IF_ERROR(CheckServicesResolvable(s->reflection_v1_->services()));
  grpc::HealthCheckServiceInterface* health = s->server_->GetHealthCheckService();

  health->SetServingStatus(true);
  health->SetServingStatus("valet.v1.Fleet", true);
  health->SetServingStatus("valet.v1.Admin", true);

  VALET_RETURN_IF_ERROR(s->StartMetrics(lot));
  const auto timeout = std::chrono::milliseconds(
      static_cast<std::int64_t>(lot.policy().heartbeat_timeout_s * 1000));
  s->watchdog_ = std::make_unique<HeartbeatWatchdog>(*s->core_, timeout);
  spdlog::info("event=serving listen={} port={} lot={} db={} dropoff={} shutdown_deadline_ms={} "
               "pickup_policy={} manager_check_ms={}",
               s->config_.listen, s->port_, lot.name(), DescribeStore(db),
               s->config_.manager.auto_dropoff ? "auto" : "operator",
               s->config_.manager.shutdown_deadline_ms,
               s->config_.manager.pickup_policy == PickupPolicy::kBaseline ? "baseline" : "nearest",
               s->config_.manager.sweep_ms);
  spdlog::info("{}", DescribeSecurity(s->config_.listen, security));
  if (security.operator_tokens.empty()) {
    spdlog::warn("event=admin_open why=\"no --operator-tokens: any client that can connect may "
                 "call valet.v1.Admin\"");
  }
  if (security.tls() && !security.mtls()) {
    spdlog::warn("event=cars_unauthenticated why=\"no --tls-ca: any client may open a session "
                 "as any car\"");
  }
  return s;
}

Status ValetServer::Resume() {
  const LedgerSnapshot snap = ledger_->Snapshot();
  for (const RequestRecord& r : snap.waiting) {
    for (const CarRecord& c : snap.cars) {
      if (c.car_id != r.car_id) continue;
      VALET_RETURN_IF_ERROR(ledger_->Withdraw(c.car_id, c.epoch, r.request_id,
                                              "server restarted; the waiting call is gone"));
    }
  }
  int expected = 0;
  for (const CarRecord& c : snap.cars) {
    if (!c.active || c.lost) continue;
    core_->sessions().ExpectReconnect(c.car_id, c.epoch);
    ++expected;
  }
  spdlog::info("event=resumed cars_expected={} waiting_withdrawn={} holds={} grants={} last_seq={}",
               expected, snap.waiting.size(), snap.holds.size(), snap.active_grants.size(),
               snap.last_seq);
  return Status::Ok();
}

void ValetServer::Drain() {
  if (drained_) return;
  drained_ = true;
  spdlog::info("event=draining timeout_ms={}", config_.drain_timeout.count());
  server_->GetHealthCheckService()->SetServingStatus(false);
  core_->BeginDrain();
  // Before the cars hear `shutdown`: whatever they report from now on, and
  // whatever is still queued for the manager, starts no mission and writes
  // no row. Otherwise a car reaching battery_charged during the drain would
  // be dispatched, refused and retried in a busy loop that never lets the
  // process end.
  manager_->BeginDrain();
  v1::ServerCommand off;
  off.mutable_shutdown()->set_reason("valet-server is shutting down; reconnect when it is back");
  for (const auto& [car, sink] : core_->sessions().Sinks()) sink->Push(off);
  // Calls finish on their own (cars close their streams when told); those
  // still running at the deadline are cancelled by a Shutdown due almost at
  // once, which also closes idle client connections. The short grace lets
  // the replies of calls that just returned (an Admin.Shutdown that
  // completed the lot's ordered shutdown) reach their callers.
  const bool idle = core_->WaitIdle(std::chrono::steady_clock::now() + config_.drain_timeout);
  spdlog::info("event=drain_calls_done all_finished={}", idle ? 1 : 0);
  server_->Shutdown(std::chrono::system_clock::now() + std::chrono::milliseconds(200));
  server_->Wait();
  core_->StopCalls();  // the ends of streams still queued; they use the manager and the ledger
  metrics_endpoint_.reset();  // its scrapes read the sessions and the ledger
  watchdog_.reset();
  manager_->Stop();  // handles what the streams posted last; may still use the ledger
  ledger_.reset();   // finishes queued tasks; closes the database
  spdlog::info("event=stopped");
}

void ValetServer::Abandon() {
  if (drained_) return;
  drained_ = true;
  spdlog::warn("event=abandoning why=\"this server is no longer the active: every call is "
               "cancelled, cars reconnect to the active\"");
  server_->GetHealthCheckService()->SetServingStatus(false);
  core_->BeginDrain();
  manager_->BeginDrain();
  // No `shutdown` to the cars: that would end them. Their streams break and
  // they reconnect, to whichever server is active now.
  server_->Shutdown(std::chrono::system_clock::now());
  server_->Wait();
  core_->StopCalls();
  metrics_endpoint_.reset();
  watchdog_.reset();
  manager_->Stop();
  ledger_.reset();  // whatever it still tries to commit is refused by the fence
  spdlog::info("event=stopped why=\"stepped down\"");
}

ValetServer::~ValetServer() {
  if (server_) {
    Drain();
  } else if (manager_) {
    // Start failed before serving: the manager's thread may be running, and
    // it uses the ledger, which goes first.
    manager_->Stop();
  }
}

}  // namespace valet::rpc
