#include "server/metrics/metrics_http.h"

#include <httplib.h>

namespace valet::metrics {

Result<std::unique_ptr<MetricsEndpoint>> MetricsEndpoint::Start(const std::string& listen,
                                                                const Registry& registry) {
  VALET_ASSIGN_OR_RETURN(HostPort at, ParseHostPort(listen, "--metrics-listen", "127.0.0.1:9464"));
  auto listener = HttpListener::Start(at, [&registry](httplib::Server& s, int) {
    s.Get("/metrics", [&registry](const httplib::Request&, httplib::Response& res) {
      res.set_content(registry.Render(), "text/plain; version=0.0.4; charset=utf-8");
    });
  });
  if (!listener.ok()) {
    return Status::Unavailable(listener.status().message() +
                               "; pick another address for metrics with --metrics-listen");
  }
  return std::unique_ptr<MetricsEndpoint>(new MetricsEndpoint(std::move(listener).value()));
}

}  // namespace valet::metrics
