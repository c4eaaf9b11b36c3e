#include "tools/valetctl/app.h"

#include <unistd.h>

#include <cstdlib>

#include "tools/valetctl/commands.h"
#include "transport/operator_token.h"

namespace valet::ctl {

namespace {

// The TLS files and the operator token, read once: a bad one is a usage
// error before any call is made.
Outcome ResolveConnection(Ctl& ctl) {
  auto tls = transport::LoadClientTls(ctl.options.tls);
  if (!tls.ok()) return Outcome::Usage(tls.status().message());
  ctl.connection.tls = std::move(tls).value();
  const std::string variable(transport::kTokenVariable);
  auto token = transport::ChooseOperatorToken(ctl.options.token_file,
                                              std::getenv(variable.c_str()));
  if (!token.ok()) return Outcome::Usage(token.status().message());
  ctl.connection.token = std::move(token).value();
  return Outcome::Ok();
}

}  // namespace

std::string DefaultReason(const std::string& what) {
  const char* user = std::getenv("USER");
  return what + " by " + (user != nullptr && *user != '\0' ? user : "an operator") + " via valetctl";
}

int RunValetctl(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
  Ctl ctl;
  ctl.out = &out;
  ctl.err = &err;
  CLI::App app{"valetctl: operate a Valet parking lot (valet.v1.Admin) and review its audit log"};
  app.name("valetctl");
  app.fallthrough();  // global flags may follow the subcommand
  app.add_option("--server", ctl.options.server, "valet-server address HOST:PORT, or several HOST:PORT,HOST:PORT (an active and its standbys: calls go to the SERVING one)")
      ->capture_default_str();
  app.add_option("--format", ctl.options.format, "table (aligned, local times), json (one object "
                                                 "per line) or csv (with a header)")
      ->check(CLI::IsMember({"table", "json", "csv"}))
      ->capture_default_str();
  app.add_option("--timeout", ctl.options.timeout_ms, "ms to wait for each server call")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--tls-ca", ctl.options.tls.ca,
                 "PEM CA that signed valet-server's certificate; turns TLS on");
  app.add_option("--tls-cert", ctl.options.tls.cert,
                 "PEM client certificate, for a server with --tls-ca; turns TLS on");
  app.add_option("--tls-key", ctl.options.tls.key, "PEM private key of --tls-cert");
  app.add_option("--tls-server-name", ctl.options.tls.server_name,
                 "name to check in the server's certificate (default: the host of --server)");
  app.add_option("--token-file", ctl.options.token_file,
                 "file holding the operator token (mode 0600), sent as `authorization: Bearer` "
                 "on every call; default $VALET_OPERATOR_TOKEN");
  app.footer(
      "Exit codes: 0 ok, 1 the server (or the audit log) said no (also a missing or wrong "
      "operator token), 2 usage, 3 valet-server unreachable (also a failed TLS handshake).");

  AddQueryCommands(app, ctl);
  AddDispatchCommands(app, ctl);
  AddVertexCommands(app, ctl);
  AddWatchCommand(app, ctl);
  AddAuditCommands(app, ctl);
  AddRenderCommand(app, ctl);
  AddDashboardCommand(app, ctl);
  for (CLI::App* sub : app.get_subcommands({})) sub->fallthrough();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) {  // --help
      app.exit(e, out, err);
      return 0;
    }
    err << "valetctl: " << e.what() << "\nRun valetctl --help (or valetctl COMMAND --help) for "
                                       "the usage.\n";
    return static_cast<int>(Exit::kUsage);
  }
  if (!ctl.action) {
    err << "valetctl: no command given; run valetctl --help\n";
    return static_cast<int>(Exit::kUsage);
  }
  if (const Outcome bad = ResolveConnection(ctl); !bad.ok()) {
    err << "valetctl: " << bad.message << "\n";
    return static_cast<int>(bad.exit);
  }
  const Outcome outcome = ctl.action();
  out.flush();
  if (!outcome.ok()) err << "valetctl: " << outcome.message << "\n";
  return static_cast<int>(outcome.exit);
}

}  // namespace valet::ctl
