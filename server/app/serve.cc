#include "server/app/serve.h"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <ctime>
#include <iostream>
#include <mutex>
#include <thread>

#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include "server/lot/lot_file.h"
#include "server/rpc/standby_server.h"
#include "server/rpc/valet_server.h"
#include "server/store/open_store.h"
#include "server/store/pg_lease.h"

namespace valet {
namespace {

sigset_t StopSignals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGUSR1);  // our own: the lot's ordered shutdown is complete
  sigaddset(&set, SIGUSR2);  // our own: the lease is lost, step down (PostgreSQL)
  return set;
}

// Logs go to stderr, one line per event; stdout carries only the
// "listening on" line that scripts and tests wait for.
void SetUpLogging(const std::string& level) {
  auto logger = spdlog::stderr_logger_mt("valet-server");
  logger->set_pattern("%Y-%m-%dT%H:%M:%S.%e %l %v");
  logger->set_level(spdlog::level::from_str(level));
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(logger);
}

// How long past the drain timeout the process may take to end at most
// (docs/operating.md, "Stopping"). A drain normally ends within half a second
// of its timeout; this guard is for whatever nobody foresaw.
constexpr std::chrono::milliseconds kDrainOverrun{2000};

// Whatever the drain waits for — the manager, the ledger's queue, a stream
// — the process ends by `timeout + kDrainOverrun`: SIGTERM always ends. Every
// commit is durable (WAL, synchronous=FULL), so ending here loses nothing a
// restart would not recover; the log says so.
void EndAfterOverrun(std::chrono::milliseconds timeout) {
  std::thread([timeout] {
    std::this_thread::sleep_for(timeout + kDrainOverrun);
    spdlog::error("event=drain_overrun after_ms={} why=\"the drain did not finish; ending the "
                  "process (every commit is durable; the restarted server resumes from it)\"",
                  (timeout + kDrainOverrun).count());
    spdlog::default_logger()->flush();
    _exit(0);
  }).detach();
}

// Why the server ends, in the log (SIGUSR1: the lot's ordered shutdown has
// finished), then the drain, bounded by EndAfterOverrun.
void DrainOn(int signal, std::chrono::milliseconds drain_timeout, rpc::ValetServer& server) {
  if (signal == SIGUSR1) {
    spdlog::info("event=exit why=\"the lot's ordered shutdown is complete\"");
  } else {
    spdlog::info("event=signal signal={}", signal == SIGINT ? "SIGINT" : "SIGTERM");
  }
  EndAfterOverrun(drain_timeout);
  server.Drain();
}

// "127.0.0.1:0" with the port the server bound → "127.0.0.1:41234".
std::string BoundAddress(const std::string& listen, int port) {
  const auto colon = listen.rfind(':');
  const std::string host = colon == std::string::npos ? listen : listen.substr(0, colon);
  return host + ":" + std::to_string(port);
}


// Renews the active's lease every third of its length from its own thread.
// When the lease is lost — the database refuses the renewal (another process
// holds a newer epoch, or the lease lapsed: this process was paused), or the
// local deadline passed with the database unreachable — it records why and
// raises SIGUSR2, and the main thread steps down.
class LeaseKeeper {
 public:
  LeaseKeeper(PgLease& lease, Epoch epoch, std::chrono::steady_clock::time_point valid_until)
      : lease_(lease), epoch_(epoch), valid_until_(valid_until), thread_([this] { Run(); }) {}
  ~LeaseKeeper() {
    {
      std::lock_guard lock(mu_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  std::string why() {
    std::lock_guard lock(mu_);
    return why_;
  }

 private:
  void Run() {
    const auto period = std::max(lease_.ttl() / 3, std::chrono::milliseconds(10));
    std::unique_lock lock(mu_);
    while (!stop_) {
      cv_.wait_for(lock, period, [&] { return stop_; });
      if (stop_) return;
      lock.unlock();
      const auto sent = std::chrono::steady_clock::now();
      const bool lapsed_here = sent >= valid_until_;
      std::string lost;
      // Ask the database even when our own clock says the lease ran out: its
      // answer (who holds the lease now) is the one to log.
      Status renewed = lease_.Renew(epoch_);
      if (renewed.ok()) {
        valid_until_ = sent + lease_.ttl();
      } else if (renewed.code() == Code::kAborted) {
        lost = renewed.message();
      } else if (lapsed_here) {
        lost = "the lease lapsed " +
               std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(
                                  sent - valid_until_).count()) +
               " ms ago and the database cannot be asked (" + renewed.message() + ")";
      } else {
        spdlog::warn("event=lease_renew_failed epoch={} why=\"{}\"", epoch_, renewed.message());
      }
      lock.lock();
      if (!lost.empty()) {
        why_ = lost;
        spdlog::error("event=lease_lost epoch={} why=\"{}\"", epoch_, lost);
        kill(getpid(), SIGUSR2);
        return;
      }
    }
  }

  PgLease& lease_;
  const Epoch epoch_;
  std::chrono::steady_clock::time_point valid_until_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::string why_;
  std::thread thread_;  // last: starts once the rest is set
};

// Waits up to `timeout` for a stop signal; 0 when none came.
int WaitForSignal(const sigset_t& set, std::chrono::milliseconds timeout) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(timeout.count() / 1000);
  ts.tv_nsec = static_cast<long>((timeout.count() % 1000) * 1000000);
  const int signal = sigtimedwait(&set, nullptr, &ts);
  return signal > 0 ? signal : 0;
}

// Several valet-server processes on one PostgreSQL database, exactly one
// active (docs/operating.md, "High availability"). Each binds its address
// as a standby (StandbyServer), polls the lease every quarter of its length,
// and when it has lapsed takes it (a new fencing epoch), loads the committed
// state and serves as the active until told to stop or until the lease is
// lost; then it steps down to standby again.
int ServeWithLease(const ServerOptions& options, const Lot& lot, rpc::ServerConfig config) {
  const auto ttl = options.lease.count() > 0
                       ? options.lease
                       : std::chrono::milliseconds(static_cast<std::int64_t>(
                             lot.policy().heartbeat_timeout_s * 1000));
  const auto poll = std::max(ttl / 4, std::chrono::milliseconds(10));
  auto standby = rpc::StandbyServer::Start(config.listen, config.security);
  if (!standby.ok()) {
    std::cerr << "valet-server: " << standby.status().ToString() << "\n";
    return 1;
  }
  // The port is fixed from here on: the active serves where the standby did.
  const std::string bound = BoundAddress(config.listen, (*standby)->port());
  config.listen = bound;
  const std::string advertise = options.advertise.empty() ? bound : options.advertise;
  auto lease = PgLease::Open(config.db_path, advertise, ttl);
  if (!lease.ok()) {
    std::cerr << "valet-server: " << DescribeStore(config.db_path) << ": "
              << lease.status().ToString() << "\n";
    return 1;
  }
  const sigset_t set = StopSignals();
  bool announced_standby = false;
  std::unique_ptr<rpc::StandbyServer> idle = std::move(standby).value();
  while (true) {
    std::optional<Epoch> epoch;
    std::chrono::steady_clock::time_point asked;
    std::string active_seen = "-";
    while (!epoch) {
      asked = std::chrono::steady_clock::now();
      auto got = (*lease)->TryAcquire();
      if (!got.ok()) {
        spdlog::warn("event=lease_check_failed why=\"{}\"", got.status().message());
      } else if (*got) {
        epoch = **got;
        break;
      } else {
        const LeaseView& view = (*lease)->view();
        const std::string active = view.live ? view.holder : "";
        idle->SetActive(active);
        if (active != active_seen) {
          spdlog::info("event=standby listen={} active={} epoch={} lease_ms={}", bound,
                       active.empty() ? "none" : active, view.epoch, ttl.count());
          active_seen = active;
        }
        if (!announced_standby) {
          std::cout << "valet-server standby on " << bound << std::endl;
          announced_standby = true;
        }
      }
      const int signal = WaitForSignal(set, poll);
      if (signal == SIGINT || signal == SIGTERM) {
        spdlog::info("event=signal signal={} role=standby", signal == SIGINT ? "SIGINT" : "SIGTERM");
        return 0;
      }
    }
    idle.reset();  // frees the port for the active's server
    config.fence_epoch = *epoch;
    spdlog::info("event=lease_taken epoch={} advertise={} lease_ms={}", *epoch, advertise,
                 ttl.count());
    auto server = rpc::ValetServer::Start(lot, config);
    if (!server.ok()) {
      spdlog::error("event=active_start_failed epoch={} why=\"{}\"", *epoch,
                    server.status().ToString());
      (void)(*lease)->Release(*epoch);
    } else {
      std::cout << "valet-server listening on " << bound << std::endl;
      int signal = 0;
      std::string lost;
      {
        LeaseKeeper keeper(**lease, *epoch, asked + ttl);
        sigwait(&set, &signal);
        lost = keeper.why();
      }
      if (signal != SIGUSR2) {
        DrainOn(signal, options.drain_timeout, **server);
        // A standby takes over at its next poll instead of a lease later.
        (void)(*lease)->Release(*epoch);
        return 0;
      }
      spdlog::warn("event=step_down epoch={} why=\"{}\"", *epoch, lost);
      (*server)->Abandon();
      server = Status::Aborted("stepped down");
    }
    // Standby again, on the same address (retried: the port is just freed).
    for (int attempt = 0; !idle; ++attempt) {
      auto again = rpc::StandbyServer::Start(bound, config.security);
      if (again.ok()) {
        idle = std::move(again).value();
      } else if (attempt >= 50) {
        std::cerr << "valet-server: " << again.status().ToString() << "\n";
        return 1;
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
    }
  }
}

}  // namespace

void BlockStopSignals() {
  const sigset_t set = StopSignals();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
}

int Serve(const ServerOptions& options) {
  SetUpLogging(options.log_level);
  auto lot = LoadLotFile(options.lot);
  if (!lot.ok()) {
    std::cerr << "valet-server: " << lot.status().ToString() << "\n";
    return 1;
  }
  rpc::ServerConfig config;
  config.listen = options.listen;
  config.db_path = options.db.string();
  config.metrics_listen = options.metrics_listen;
  config.drain_timeout = options.drain_timeout;
  config.manager.auto_dropoff = options.dropoff == "auto";
  config.manager.shutdown_deadline_ms = options.shutdown_deadline.count();
  config.manager.pickup_policy =
      options.pickup_policy == "baseline" ? PickupPolicy::kBaseline : PickupPolicy::kNearest;
  config.manager.sweep_ms = options.manager_check.count();
  config.security.tls_cert = options.tls_cert;
  config.security.tls_key = options.tls_key;
  config.security.tls_ca = options.tls_ca;
  if (!options.operator_tokens.empty()) {
    auto tokens = rpc::LoadOperatorTokens(options.operator_tokens);
    if (!tokens.ok()) {
      std::cerr << "valet-server: --operator-tokens: " << tokens.status().message() << "\n";
      return 1;
    }
    config.security.operator_tokens_file = options.operator_tokens;
    config.security.operator_tokens = std::move(tokens).value();
  }
  // Every thread blocks the stop signals, so this one stays pending until
  // the sigwait below takes it.
  config.on_lot_stopped = [] { kill(getpid(), SIGUSR1); };
  if (IsPostgresSpec(config.db_path)) return ServeWithLease(options, *lot, std::move(config));
  auto server = rpc::ValetServer::Start(*lot, config);
  if (!server.ok()) {
    std::cerr << "valet-server: " << server.status().ToString() << "\n";
    return 1;
  }
  std::cout << "valet-server listening on " << BoundAddress(options.listen, (*server)->port())
            << std::endl;  // flushed: a script may be waiting for this line

  const sigset_t set = StopSignals();
  int signal = 0;
  sigwait(&set, &signal);
  DrainOn(signal, options.drain_timeout, **server);
  return 0;
}

}  // namespace valet
