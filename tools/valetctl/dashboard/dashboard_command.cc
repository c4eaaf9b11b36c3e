// dashboard: the operator's live web page, served on a loopback port. It
// talks to valet-server as every valetctl command does (--server, TLS,
// --token-file for its reads) and runs until Ctrl-C or SIGTERM.
#include <pthread.h>
#include <signal.h>

#include <memory>
#include <ostream>

#include "tools/valetctl/commands.h"
#include "tools/valetctl/dashboard/dashboard_api.h"
#include "tools/valetctl/dashboard/http_routes.h"
#include "tools/valetctl/dashboard/live_feed.h"

namespace valet::ctl {
namespace {

struct DashboardArgs {
  std::string listen = "127.0.0.1:8080";
  int poll_ms = 200;
};

Outcome RunDashboard(Ctl& ctl, const DashboardArgs& args) {
  // As watch: SIGINT and SIGTERM are blocked before any gRPC or HTTP thread
  // exists, so every thread inherits the mask and this one takes them.
  sigset_t stop;
  sigemptyset(&stop);
  sigaddset(&stop, SIGINT);
  sigaddset(&stop, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop, nullptr);

  AdminClient client = ctl.Client();
  dashboard::DashboardApi api(client);
  dashboard::LiveFeed feed(client, std::chrono::milliseconds(args.poll_ms));
  auto http = dashboard::DashboardHttp::Start(args.listen, api, feed);
  if (!http.ok()) return Outcome::Usage(http.status().message());
  const std::string where = (*http)->host() + ":" + std::to_string((*http)->port());
  // The first stdout line says where it listens (scripts and tests wait for it).
  *ctl.out << "valetctl dashboard listening on " << where << std::endl;
  *ctl.err << "valetctl: dashboard at http://" << where << "/ for valet-server at "
           << client.address() << "; "
           << (ctl.connection.token ? "it reads with the operator token given"
                                    : "it reads without an operator token")
           << "; actions carry the token typed into the page; Ctrl-C to stop" << std::endl;
  int signal = 0;
  sigwait(&stop, &signal);
  *ctl.err << "valetctl: dashboard stopped (" << (signal == SIGINT ? "SIGINT" : "SIGTERM") << ")"
           << std::endl;
  feed.CloseAll();
  http->reset();
  return Outcome::Ok();
}

}  // namespace

void AddDashboardCommand(CLI::App& app, Ctl& ctl) {
  auto args = std::make_shared<DashboardArgs>();
  auto* cmd = app.add_subcommand(
      "dashboard",
      "serve the live web dashboard (map, events, audit review, actions, numbers) until Ctrl-C");
  cmd->add_option("--listen", args->listen,
                  "HOST:PORT to serve the page on; a loopback address (port 0 picks one)")
      ->capture_default_str();
  cmd->add_option("--poll-ms", args->poll_ms,
                  "ms between two snapshots of the lot sent to the page (200: 5 a second)")
      ->check(CLI::Range(50, 1000))
      ->capture_default_str();
  cmd->callback([&ctl, args] { ctl.action = [&ctl, args] { return RunDashboard(ctl, *args); }; });
}

}  // namespace valet::ctl
