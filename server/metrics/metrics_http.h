// GET /metrics over plain HTTP (cpp-httplib) for Prometheus to scrape:
// the registry's exposition text, on its own thread. Anything else is 404.
#ifndef VALET_SERVER_METRICS_METRICS_HTTP_H_
#define VALET_SERVER_METRICS_METRICS_HTTP_H_

#include <memory>
#include <string>
#include <thread>

#include "common/status.h"
#include "server/metrics/registry.h"

namespace httplib {
class Server;
}

namespace valet::metrics {

class MetricsEndpoint {
 public:
  // Binds `listen` ("HOST:PORT"; port 0 picks a free one) and serves.
  // INVALID_ARGUMENT for an address that is not HOST:PORT, UNAVAILABLE when
  // it cannot be bound. `registry` must outlive the endpoint.
  static Result<std::unique_ptr<MetricsEndpoint>> Start(const std::string& listen,
                                                        const Registry& registry);
  ~MetricsEndpoint();  // stops serving and joins the thread

  int port() const { return port_; }

 private:
  MetricsEndpoint() = default;
  std::unique_ptr<httplib::Server> server_;
  std::thread thread_;
  int port_ = 0;
};

}  // namespace valet::metrics

#endif  // VALET_SERVER_METRICS_METRICS_HTTP_H_
