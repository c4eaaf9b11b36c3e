#include "server/app/options.h"

#include <cstdint>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "server/rpc/access_policy.h"

namespace valet {

ParsedCommandLine ParseServerOptions(int argc, char** argv) {
  ParsedCommandLine parsed;
  std::string lot = std::string(VALET_SOURCE_DIR) + "/lots/seed-16.toml";
  CLI::App app{"valet-server: the Valet parking-lot reservation server"};
  app.add_option("--lot", lot, "lot file (TOML) naming the graph, roles and policy")->capture_default_str();
  app.add_flag("--check-lot", parsed.options.check_lot, "load and validate the lot, print its summary, exit");
  ServerOptions& o = parsed.options;
  app.add_option("--listen", o.listen, "address to serve on; port 0 picks a free one and prints it")
      ->capture_default_str();
  std::string db = o.db.string();
  app.add_option("--db", db, "the ledger's store: a SQLite file (created if missing) or a PostgreSQL URI postgresql://USER@HOST:PORT/DB")->capture_default_str();
  app.add_option("--log-level", o.log_level, "log verbosity")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->capture_default_str();
  std::int64_t drain_ms = o.drain_timeout.count();
  app.add_option("--drain-timeout-ms", drain_ms,
                 "on SIGINT/SIGTERM, how long running calls get before they are cancelled")
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{600000}))
      ->capture_default_str();
  app.add_option("--dropoff", o.dropoff,
                 "auto: a car entering on a drop-off vertex is dropped off at once; "
                 "operator: only Admin.DropOff drops a car off")
      ->check(CLI::IsMember({"auto", "operator"}))
      ->capture_default_str();
  std::int64_t shutdown_ms = o.shutdown_deadline.count();
  app.add_option("--shutdown-deadline-ms", shutdown_ms,
                 "ordered shutdown: how long cars in motion get to come to rest before the "
                 "server exits anyway, naming them")
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{3600000}))
      ->capture_default_str();
  app.add_option("--pickup-policy", o.pickup_policy,
                 "nearest: the ready car that reaches a free pick-up vertex soonest, and cars "
                 "staged beside busy pick-up vertices; baseline: the longest-parked car, no "
                 "staging (the older rule, for comparison)")
      ->check(CLI::IsMember({"nearest", "baseline"}))
      ->capture_default_str();
  std::int64_t check_ms = o.manager_check.count();
  app.add_option("--manager-check-ms", check_ms,
                 "while a pick-up is queued or a car awaits space, the manager looks again at "
                 "least this often, for what no event announced (0: never)")
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{3600000}))
      ->capture_default_str();
  app.add_option("--tls-cert", o.tls_cert,
                 "PEM certificate (chain) of the server; with --tls-key turns TLS on");
  app.add_option("--tls-key", o.tls_key, "PEM private key of --tls-cert");
  app.add_option("--tls-ca", o.tls_ca,
                 "PEM CA: require client certificates signed by it (mTLS); a car's identity "
                 "is its certificate's common name");
  app.add_option("--operator-tokens", o.operator_tokens,
                 "file of accepted Admin tokens, one a line (# comments), mode 0600; "
                 "Admin calls then need `authorization: Bearer TOKEN`");
  app.add_option("--metrics-listen", o.metrics_listen,
                 "HOST:PORT to serve Prometheus metrics on (GET /metrics, plain HTTP), e.g. "
                 "127.0.0.1:9464; port 0 picks a free one. Off when not given");
  app.add_option("--advertise", o.advertise,
                 "on a postgresql:// --db: the HOST:PORT standbys name to clients while this "
                 "server is active (default: the bound --listen address)");
  std::int64_t lease_ms = 0;
  app.add_option("--lease-ms", lease_ms,
                 "on a postgresql:// --db: how long the active's lease lasts unrenewed; a "
                 "standby takes over within it plus a quarter of it (default: the lot's "
                 "heartbeat timeout)")
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{600000}));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // CLI11 reports --help and bad flags by exception; exit() prints the
    // message and gives the exit code (0 for --help).
    parsed.exit_code = app.exit(e) == 0 ? 0 : 2;
  }
  parsed.options.lot = lot;
  parsed.options.db = db;
  parsed.options.drain_timeout = std::chrono::milliseconds(drain_ms);
  parsed.options.lease = std::chrono::milliseconds(lease_ms);
  parsed.options.shutdown_deadline = std::chrono::milliseconds(shutdown_ms);
  parsed.options.manager_check = std::chrono::milliseconds(check_ms);
  if (!parsed.exit_code && !o.check_lot) {
    rpc::SecurityConfig security;
    security.tls_cert = o.tls_cert;
    security.tls_key = o.tls_key;
    security.tls_ca = o.tls_ca;
    const Status refused =
        rpc::CheckServingSecurity(o.listen, security, !o.operator_tokens.empty());
    if (!refused.ok()) {
      std::cerr << "valet-server: " << refused.message() << "\n";
      parsed.exit_code = 2;
    }
  }
  return parsed;
}

}  // namespace valet
