// valetctl's subcommands, registered on the CLI11 app by group. Each group's
// callbacks pick the action to run; main runs it once parsing succeeded, so
// a usage error never half-runs a command.
#ifndef VALET_TOOLS_VALETCTL_COMMANDS_H_
#define VALET_TOOLS_VALETCTL_COMMANDS_H_

#include <CLI/CLI.hpp>

#include <chrono>
#include <functional>
#include <iosfwd>
#include <string>

#include "tools/valetctl/admin_client.h"
#include "transport/client_channel.h"
#include "tools/valetctl/outcome.h"
#include "tools/valetctl/output.h"

namespace valet::ctl {

struct GlobalOptions {
  std::string server = "127.0.0.1:50051";
  std::string format = "table";
  int timeout_ms = 5000;
  transport::ClientTls tls;  // --tls-ca, --tls-cert, --tls-key, --tls-server-name
  std::string token_file;    // --token-file; else $VALET_OPERATOR_TOKEN
};

struct Ctl {
  GlobalOptions options;
  Connection connection;            // resolved from options before the action runs
  std::function<Outcome()> action;  // set by the chosen subcommand's callback
  std::ostream* out = nullptr;      // results
  std::ostream* err = nullptr;      // notes for people (never results)

  Format format() const { return ParseFormat(options.format).value_or(Format::kTable); }
  AdminClient Client() const {
    return AdminClient(options.server, std::chrono::milliseconds(options.timeout_ms), connection);
  }
};

// Reason written to the audit log when the operator gives none, so the log
// still says who acted.
std::string DefaultReason(const std::string& what);

void AddQueryCommands(CLI::App& app, Ctl& ctl);     // lot, vertices, cars, grants, stats
void AddDispatchCommands(CLI::App& app, Ctl& ctl);  // send, dropoff, pickup, pause, resume, takeover, resync, shutdown
void AddVertexCommands(CLI::App& app, Ctl& ctl);    // block, unblock, release
void AddWatchCommand(CLI::App& app, Ctl& ctl);      // watch
void AddAuditCommands(CLI::App& app, Ctl& ctl);     // audit, audit verify
void AddRenderCommand(CLI::App& app, Ctl& ctl);     // render
void AddDashboardCommand(CLI::App& app, Ctl& ctl);  // dashboard

}  // namespace valet::ctl

#endif  // VALET_TOOLS_VALETCTL_COMMANDS_H_
