// GET /metrics over plain HTTP (cpp-httplib) for Prometheus to scrape:
// the registry's exposition text, on its own thread. Anything else is 404.
#ifndef VALET_SERVER_METRICS_METRICS_HTTP_H_
#define VALET_SERVER_METRICS_METRICS_HTTP_H_

#include <memory>
#include <string>

#include "common/http_listener.h"
#include "common/status.h"
#include "server/metrics/registry.h"

namespace valet::metrics {

class MetricsEndpoint {
 public:
  // Binds `listen` ("HOST:PORT"; port 0 picks a free one) and serves.
  // INVALID_ARGUMENT for an address that is not HOST:PORT, UNAVAILABLE when
  // it cannot be bound. `registry` must outlive the endpoint.
  static Result<std::unique_ptr<MetricsEndpoint>> Start(const std::string& listen,
                                                        const Registry& registry);
  // Destroying it stops serving and joins the thread.

  int port() const { return listener_->port(); }

 private:
  explicit MetricsEndpoint(std::unique_ptr<HttpListener> listener)
      : listener_(std::move(listener)) {}
  std::unique_ptr<HttpListener> listener_;
};

}  // namespace valet::metrics

#endif  // VALET_SERVER_METRICS_METRICS_HTTP_H_
