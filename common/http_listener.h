// One cpp-httplib server on a thread of its own: the /metrics endpoint and
// the dashboard both serve through it.
//
// Why a class of its own: httplib::Server::stop() does nothing until the
// listen loop has started (it acts only once is_running() is true), so a stop
// that comes between the thread's start and its first poll is lost and the
// thread listens forever. HttpListener binds before its thread starts, so
// the port is known and refusals are values, and its Stop() waits for the
// loop to run before stopping it, so Stop is safe at any moment.
#ifndef VALET_COMMON_HTTP_LISTENER_H_
#define VALET_COMMON_HTTP_LISTENER_H_

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <thread>

#include "common/mutex.h"
#include "common/status.h"

namespace httplib {
class Server;
}

namespace valet {

struct HostPort {
  std::string host;  // without the brackets of "[::1]"
  int port = 0;      // 0: any free port
};

// "HOST:PORT", "[::1]:PORT". INVALID_ARGUMENT otherwise, naming `flag` and
// giving `example` ("--listen '…' is not HOST:PORT (for example …)").
Result<HostPort> ParseHostPort(const std::string& listen, std::string_view flag,
                               std::string_view example);

class HttpListener {
 public:
  // Sets the server's routes on a fresh httplib::Server; `port` is the
  // bound one (the chosen one when asked for port 0), known before the
  // first request can arrive.
  using Routes = std::function<void(httplib::Server& server, int port)>;

  // Binds `at` with SO_REUSEADDR only (cpp-httplib's default SO_REUSEPORT
  // would let a second server share a port in use), calls `routes`, then
  // serves on its own thread. UNAVAILABLE "cannot listen on HOST:PORT (…)"
  // when the address cannot be bound.
  static Result<std::unique_ptr<HttpListener>> Start(const HostPort& at, const Routes& routes);
  ~HttpListener();  // Stop()

  HttpListener(const HttpListener&) = delete;
  HttpListener& operator=(const HttpListener&) = delete;

  // Stops serving and joins the thread. Safe at any time after Start, from
  // any thread but the server's own handlers, and more than once.
  void Stop() VALET_EXCLUDES(stop_mu_, mu_);

  int port() const { return port_; }

 private:
  HttpListener() = default;
  void Serve() VALET_EXCLUDES(mu_);

  std::unique_ptr<httplib::Server> server_;
  int port_ = 0;
  std::thread thread_;
  Mutex stop_mu_;  // one Stop at a time: cpp-httplib's stop() must run once
  bool stopped_ VALET_GUARDED_BY(stop_mu_) = false;
  Mutex mu_;
  CondVar returned_cv_;
  bool returned_ VALET_GUARDED_BY(mu_) = false;  // listen_after_bind came back
};

}  // namespace valet

#endif  // VALET_COMMON_HTTP_LISTENER_H_
