// valet-server's command line. Kept apart from main.cc so serving flags can be
// added here without touching the entry point.
#ifndef VALET_SERVER_APP_OPTIONS_H_
#define VALET_SERVER_APP_OPTIONS_H_

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>

namespace valet {

struct ServerOptions {
  std::filesystem::path lot;  // defaults to the bundled seed-16 lot
  bool check_lot = false;     // validate the lot, print its summary, exit
  std::string listen = "127.0.0.1:50051";  // ADDR:PORT; port 0 picks a free one
  std::filesystem::path db = "valet.db";   // a SQLite file, or a postgresql:// URI (open_store.h)
  std::string log_level = "info";          // trace, debug, info, warn, error, off
  std::chrono::milliseconds drain_timeout{5000};  // SIGTERM: calls get this long to finish
  // auto: a car entering (or stopping) on a drop-off vertex is dropped off by
  // the parking manager at once; operator: only Admin.DropOff does it. The
  // default keeps cars that start on drop-off still until told (the tests
  // and tools that drive cars by hand rely on it); the user story runs with
  // auto.
  std::string dropoff = "operator";
  // The lot's ordered shutdown waits this long for cars in motion to stop.
  std::chrono::milliseconds shutdown_deadline{30000};
  // How the manager serves the pick-up queue (PickupPolicy): nearest (the
  // nearest ready car, staging) or baseline (the older rule, for comparison).
  std::string pickup_policy = "nearest";
  // The manager's periodic check under its events (ManagerOptions::sweep_ms);
  // 0: none.
  std::chrono::milliseconds manager_check{5000};
  // Transport security (docs/operating.md, "Security"); empty = not given.
  // Without --tls-cert/--tls-key the server is plaintext and loopback only.
  std::string tls_cert;         // PEM: the server's certificate (chain)
  std::string tls_key;          // PEM: its private key
  std::string tls_ca;           // PEM: CA of client certificates; requires them (mTLS)
  std::string operator_tokens;  // file of accepted Admin bearer tokens, mode 0600
  std::string metrics_listen;   // HOST:PORT serving GET /metrics; empty: no metrics endpoint
  // On PostgreSQL (several servers, one active; docs/operating.md "High
  // availability"): the address the standbys name for this server when it
  // is active (empty: its bound --listen address), and the lease's length
  // (0: the lot's heartbeat timeout).
  std::string advertise;
  std::chrono::milliseconds lease{0};
};

struct ParsedCommandLine {
  ServerOptions options;
  // Set when parsing already decided the run (--help → 0, a bad flag or a
  // refused flag combination → 2); what the user needs is on stderr.
  std::optional<int> exit_code;
};

ParsedCommandLine ParseServerOptions(int argc, char** argv);

}  // namespace valet

#endif  // VALET_SERVER_APP_OPTIONS_H_
