#include "server/app/serve.h"

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <iostream>
#include <thread>

#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include "server/lot/lot_file.h"
#include "server/rpc/valet_server.h"

namespace valet {
namespace {

sigset_t StopSignals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGUSR1);  // our own: the lot's ordered shutdown is complete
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

// "127.0.0.1:0" with the port the server bound → "127.0.0.1:41234".
std::string BoundAddress(const std::string& listen, int port) {
  const auto colon = listen.rfind(':');
  const std::string host = colon == std::string::npos ? listen : listen.substr(0, colon);
  return host + ":" + std::to_string(port);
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
  if (signal == SIGUSR1) {
    spdlog::info("event=exit why=\"the lot's ordered shutdown is complete\"");
  } else {
    spdlog::info("event=signal signal={}", signal == SIGINT ? "SIGINT" : "SIGTERM");
  }
  EndAfterOverrun(options.drain_timeout);
  (*server)->Drain();
  return 0;
}

}  // namespace valet
