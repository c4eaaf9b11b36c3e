#include "tools/valetctl/dashboard/http_routes.h"

#include <httplib.h>

#include <set>

#include "common/random_id.h"
#include "tools/valetctl/dashboard/assets.h"

namespace valet::ctl::dashboard {
namespace {

// How long an idle event stream waits before a keep-alive comment, so
// proxies and the browser see the connection alive.
constexpr std::chrono::seconds kKeepAlive{15};
// Threads serving requests: each open page holds one for its event stream.
constexpr std::size_t kThreads = 24;

void Send(httplib::Response& res, const ApiReply& reply) {
  res.status = reply.status;
  res.set_header("Cache-Control", "no-store");
  res.set_content(reply.body.dump(), "application/json; charset=utf-8");
}

void Refuse(httplib::Response& res, int status, const std::string& message) {
  const char* code = status == 403   ? "FORBIDDEN"
                     : status == 404 ? "NOT_FOUND"
                     : status == 415 ? "UNSUPPORTED_MEDIA_TYPE"
                                     : "BAD_REQUEST";
  Send(res, ApiReply::Error(status, message, code));
}

Params QueryOf(const httplib::Request& req) {
  Params out;
  for (const auto& [k, v] : req.params) out[k] = v;
  return out;
}

bool IsLoopback(const std::string& host) {
  return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

// The dashboard's routes on `s`, bound to `port` on `host`. `host`, `csrf`,
// `api` and `feed` outlive the server.
void SetRoutes(httplib::Server& s, int port, const std::string& host, const std::string& csrf,
               DashboardApi& api, LiveFeed& feed) {
  s.new_task_queue = [] { return new httplib::ThreadPool(kThreads); };

  s.set_pre_routing_handler([&host, &csrf, port](const httplib::Request& req,
                                                 httplib::Response& res) {
    const std::string port_text = std::to_string(port);
    const std::set<std::string> hosts = {"127.0.0.1:" + port_text, "localhost:" + port_text,
                                         "[::1]:" + port_text, host + ":" + port_text};
    const std::string asked = req.get_header_value("Host");
    if (hosts.count(asked) == 0) {
      Refuse(res, 403,
             "Host '" + asked + "' is not this dashboard's address; open http://127.0.0.1:" +
                 port_text + "/");
      return httplib::Server::HandlerResponse::Handled;
    }
    if (req.method != "GET" && req.method != "HEAD") {
      const std::string origin = req.get_header_value("Origin");
      if (!origin.empty() && origin != "http://" + asked) {
        Refuse(res, 403, "Origin '" + origin + "' is not this dashboard (http://" + asked +
                             "): actions are taken only from its own page");
        return httplib::Server::HandlerResponse::Handled;
      }
      if (req.get_header_value(kCsrfHeader) != csrf) {
        Refuse(res, 403, std::string("missing or wrong ") + kCsrfHeader +
                             " header: actions are taken only from the dashboard's own page "
                             "(reload it if the dashboard was restarted)");
        return httplib::Server::HandlerResponse::Handled;
      }
      if (req.get_header_value("Content-Type").rfind("application/json", 0) != 0) {
        Refuse(res, 415, "send the action as Content-Type: application/json");
        return httplib::Server::HandlerResponse::Handled;
      }
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });

  for (const Asset& a : Assets()) {
    const std::string path(a.path);
    auto serve = [a](const httplib::Request&, httplib::Response& res) {
      res.set_header("Cache-Control", "no-cache");
      res.set_header("X-Content-Type-Options", "nosniff");
      res.set_header("Content-Security-Policy",
                     "default-src 'self'; img-src 'self' data:; style-src 'self'; "
                     "frame-ancestors 'none'");
      res.set_content(std::string(a.content), std::string(a.content_type));
    };
    s.Get(path, serve);
    if (path == "/index.html") s.Get("/", serve);
  }

  s.Get("/api/session", [&api, &csrf](const httplib::Request&, httplib::Response& res) {
    Send(res, api.Session(csrf));
  });
  s.Get("/api/lot", [&api](const httplib::Request&, httplib::Response& res) { Send(res, api.Lot()); });
  s.Get("/api/vertices",
        [&api](const httplib::Request&, httplib::Response& res) { Send(res, api.Vertices()); });
  s.Get("/api/cars", [&api](const httplib::Request&, httplib::Response& res) { Send(res, api.Cars()); });
  s.Get("/api/grants",
        [&api](const httplib::Request&, httplib::Response& res) { Send(res, api.Grants()); });
  s.Get("/api/stats", [&api](const httplib::Request&, httplib::Response& res) { Send(res, api.Stats()); });
  s.Get("/api/verify",
        [&api](const httplib::Request&, httplib::Response& res) { Send(res, api.Verify()); });
  s.Get("/api/audit", [&api](const httplib::Request& req, httplib::Response& res) {
    Send(res, api.Audit(QueryOf(req)));
  });
  s.Get("/api/map", [&api](const httplib::Request& req, httplib::Response& res) {
    Send(res, api.Map(QueryOf(req)));
  });
  s.Get("/api/events", [&feed](const httplib::Request&, httplib::Response& res) {
    auto sub = feed.Subscribe();
    res.set_header("Cache-Control", "no-store");
    res.set_chunked_content_provider(
        "text/event-stream", [sub](std::size_t, httplib::DataSink& sink) {
          const auto frame = sub->Next(kKeepAlive);
          if (sub->closed()) {
            sink.done();
            return false;
          }
          const std::string out = frame ? *frame : std::string(": keep-alive\n\n");
          return sink.write(out.data(), out.size());
        });
  });
  s.Post(R"(/api/actions/([a-z_]+))", [&api](const httplib::Request& req, httplib::Response& res) {
    std::optional<std::string> token;
    if (req.has_header(kTokenHeader)) token = req.get_header_value(kTokenHeader);
    Send(res, api.Action(req.matches[1], req.body, token));
  });
  s.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;  // a route's own answer
    if (res.status == 404) {
      Refuse(res, 404, "no such page or API: " + req.method + " " + req.path +
                           " (the API is under /api/; actions are POST /api/actions/NAME)");
    }
  });
}

}  // namespace

Result<std::unique_ptr<DashboardHttp>> DashboardHttp::Start(const std::string& listen,
                                                            DashboardApi& api, LiveFeed& feed) {
  VALET_ASSIGN_OR_RETURN(HostPort at, ParseHostPort(listen, "--listen", "127.0.0.1:8080"));
  const std::string& host = at.host;
  if (!IsLoopback(host)) {
    return Status::InvalidArgument(
        "--listen " + listen +
        " is not a loopback address: the dashboard serves plain HTTP and acts with an operator "
        "token, so it listens on this machine only (127.0.0.1:PORT); from elsewhere reach it "
        "through an SSH tunnel (ssh -L 8080:127.0.0.1:8080 HOST)");
  }
  std::unique_ptr<DashboardHttp> d(new DashboardHttp());
  d->host_ = host;
  d->csrf_ = RandomHexId();
  const DashboardHttp& self = *d;
  auto listener = HttpListener::Start(at, [&self, &api, &feed](httplib::Server& s, int port) {
    SetRoutes(s, port, self.host(), self.csrf_token(), api, feed);
  });
  if (!listener.ok()) {
    return Status::Unavailable(listener.status().message() + "; pick another with --listen");
  }
  d->listener_ = std::move(listener).value();
  return d;
}

}  // namespace valet::ctl::dashboard
