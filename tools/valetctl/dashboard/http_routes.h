// The dashboard's HTTP server (cpp-httplib): the embedded page, the JSON API
// (DashboardApi), the live feed as server-sent events (/api/events), and
// the guards every request passes:
//   - Host must name this dashboard (127.0.0.1, localhost or [::1] and its
//     port), so a page on another site cannot reach it by DNS rebinding;
//   - a POST needs the X-Valet-Csrf header with this process's random token
//     (the page reads it from /api/session; another site's page cannot set a
//     custom header without a CORS preflight this server never answers), a
//     JSON content type, and an Origin, when sent, of this dashboard.
#ifndef VALET_TOOLS_VALETCTL_DASHBOARD_HTTP_ROUTES_H_
#define VALET_TOOLS_VALETCTL_DASHBOARD_HTTP_ROUTES_H_

#include <memory>
#include <string>

#include "common/http_listener.h"
#include "common/status.h"
#include "tools/valetctl/dashboard/dashboard_api.h"
#include "tools/valetctl/dashboard/live_feed.h"

namespace valet::ctl::dashboard {

class DashboardHttp {
 public:
  // Binds `listen` (HOST:PORT on a loopback address; port 0 picks one) and
  // serves from a thread of its own. INVALID_ARGUMENT for a bad or
  // non-loopback address, UNAVAILABLE when it cannot bind.
  static Result<std::unique_ptr<DashboardHttp>> Start(const std::string& listen, DashboardApi& api,
                                                      LiveFeed& feed);
  // Destroying it stops serving (safe at any time, even right after Start).

  int port() const { return listener_->port(); }
  const std::string& host() const { return host_; }
  const std::string& csrf_token() const { return csrf_; }

 private:
  DashboardHttp() = default;
  std::string host_;
  std::string csrf_;
  std::unique_ptr<HttpListener> listener_;  // last: stops before the rest goes
};

// Header names the page sends.
inline constexpr const char* kCsrfHeader = "X-Valet-Csrf";
inline constexpr const char* kTokenHeader = "X-Valet-Operator-Token";

}  // namespace valet::ctl::dashboard

#endif  // VALET_TOOLS_VALETCTL_DASHBOARD_HTTP_ROUTES_H_
