#include "server/metrics/metrics_http.h"

#include <httplib.h>
#include <sys/socket.h>

#include <charconv>

namespace valet::metrics {

Result<std::unique_ptr<MetricsEndpoint>> MetricsEndpoint::Start(const std::string& listen,
                                                                const Registry& registry) {
  const std::size_t colon = listen.rfind(':');
  int port = -1;
  if (colon != std::string::npos && colon > 0) {
    const char* begin = listen.data() + colon + 1;
    const char* end = listen.data() + listen.size();
    auto [ptr, ec] = std::from_chars(begin, end, port);
    if (ec != std::errc() || ptr != end || begin == end) port = -1;
  }
  if (port < 0 || port > 65535) {
    return Status::InvalidArgument("--metrics-listen '" + listen +
                                   "' is not HOST:PORT (for example 127.0.0.1:9464)");
  }
  std::string host = listen.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);  // [::1]:9464
  }
  std::unique_ptr<MetricsEndpoint> e(new MetricsEndpoint());
  e->server_ = std::make_unique<httplib::Server>();
  // cpp-httplib sets SO_REUSEPORT by default, which lets a second server
  // bind a port already in use and share its scrapes; SO_REUSEADDR alone
  // allows a restart while old connections linger, and refuses a live one.
  e->server_->set_socket_options([](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
  e->server_->Get("/metrics", [&registry](const httplib::Request&, httplib::Response& res) {
    res.set_content(registry.Render(), "text/plain; version=0.0.4; charset=utf-8");
  });
  const bool bound = port == 0 ? (e->port_ = e->server_->bind_to_any_port(host)) > 0
                               : e->server_->bind_to_port(host, port);
  if (!bound) {
    return Status::Unavailable("cannot listen on " + listen +
                               " for metrics (in use, or not this host's address); pick another "
                               "with --metrics-listen");
  }
  if (port != 0) e->port_ = port;
  httplib::Server* server = e->server_.get();
  e->thread_ = std::thread([server] { server->listen_after_bind(); });
  return e;
}

MetricsEndpoint::~MetricsEndpoint() {
  if (server_) server_->stop();
  if (thread_.joinable()) thread_.join();
}

}  // namespace valet::metrics
