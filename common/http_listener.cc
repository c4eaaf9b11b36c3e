#include "common/http_listener.h"

#include <httplib.h>
#include <sys/socket.h>

#include <charconv>
#include <chrono>

namespace valet {

Result<HostPort> ParseHostPort(const std::string& listen, std::string_view flag,
                               std::string_view example) {
  const std::size_t colon = listen.rfind(':');
  int port = -1;
  if (colon != std::string::npos && colon > 0) {
    const char* begin = listen.data() + colon + 1;
    const char* end = listen.data() + listen.size();
    auto [ptr, ec] = std::from_chars(begin, end, port);
    if (ec != std::errc() || ptr != end || begin == end) port = -1;
  }
  if (port < 0 || port > 65535) {
    return Status::InvalidArgument(std::string(flag) + " '" + listen +
                                   "' is not HOST:PORT (for example " + std::string(example) +
                                   ")");
  }
  std::string host = listen.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);  // [::1]:9464
  }
  return HostPort{std::move(host), port};
}

Result<std::unique_ptr<HttpListener>> HttpListener::Start(const HostPort& at,
                                                          const Routes& routes) {
  std::unique_ptr<HttpListener> l(new HttpListener());
  l->server_ = std::make_unique<httplib::Server>();
  httplib::Server& s = *l->server_;
  // cpp-httplib sets SO_REUSEPORT by default, which lets a second server
  // bind a port already in use and share its requests; SO_REUSEADDR alone
  // allows a restart while old connections linger, and refuses a live one.
  s.set_socket_options([](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
  const bool bound = at.port == 0 ? (l->port_ = s.bind_to_any_port(at.host)) > 0
                                  : s.bind_to_port(at.host, at.port);
  if (!bound) {
    const bool v6 = at.host.find(':') != std::string::npos;
    return Status::Unavailable("cannot listen on " + (v6 ? "[" + at.host + "]" : at.host) + ":" +
                               std::to_string(at.port) + " (in use, or not this host's address)");
  }
  if (at.port != 0) l->port_ = at.port;
  routes(s, l->port_);
  HttpListener* self = l.get();
  l->thread_ = std::thread([self] { self->Serve(); });
  return l;
}

void HttpListener::Serve() {
  server_->listen_after_bind();
  MutexLock lock(mu_);
  returned_ = true;
  returned_cv_.NotifyAll();
}

void HttpListener::Stop() {
  MutexLock stop_lock(stop_mu_);
  if (stopped_) return;
  stopped_ = true;
  if (!thread_.joinable()) return;  // Start failed before serving
  {
    MutexLock lock(mu_);
    // stop() is lost before the loop runs (is_running() false), and the
    // loop gives no signal when it starts: look again every millisecond
    // until it runs, then stop it once. A loop that ended by itself (a
    // failed poll) needs no stop.
    bool stop_sent = false;
    while (!returned_) {
      if (!stop_sent && server_->is_running()) {
        server_->stop();
        stop_sent = true;
      }
      returned_cv_.WaitFor(mu_, std::chrono::milliseconds(1));
    }
  }
  thread_.join();
}

HttpListener::~HttpListener() { Stop(); }

}  // namespace valet
