// The dashboard's JSON API, without HTTP: each method is one route's answer
// (status and JSON body) computed from valet.v1.Admin calls. http_routes.cc
// maps URLs to these; the unit tests call them through real HTTP.
//
// Errors are answered as {"error": "...", "code": "..."} with a 4xx for what
// the request got wrong (before any call when the dashboard can tell) and
// the status the server's refusal maps to otherwise; the message is the
// server's, so the page shows what valet-server said.
#ifndef VALET_TOOLS_VALETCTL_DASHBOARD_DASHBOARD_API_H_
#define VALET_TOOLS_VALETCTL_DASHBOARD_DASHBOARD_API_H_

#include <map>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "tools/valetctl/admin_client.h"

namespace valet::ctl::dashboard {

using Json = nlohmann::ordered_json;
using Params = std::map<std::string, std::string>;  // the URL's query, decoded

struct ApiReply {
  int status = 200;
  Json body = Json::object();
  static ApiReply Error(int status, std::string message, std::string code);
};

// The HTTP status a gRPC refusal maps to, and its code's name.
int HttpStatusOf(grpc::StatusCode code);
std::string CodeNameOf(grpc::StatusCode code);

class DashboardApi {
 public:
  // `client` is used for every read (its token is the dashboard's own);
  // actions carry the token the page sends (see Action).
  explicit DashboardApi(AdminClient& client) : client_(client) {}

  ApiReply Lot();
  ApiReply Vertices();
  ApiReply Cars();
  ApiReply Grants();
  ApiReply Stats();
  // QueryAudit: car, vertex, kind, since, until (RFC 3339 or "15m" ago),
  // after_seq, limit (1..1000, default 100). `next_after_seq` pages on.
  ApiReply Audit(const Params& query);
  // VerifyAudit's verdict, with the first bad row when there is one.
  ApiReply Verify();
  // The map as SVG now, or with at_ms (ms since the Unix epoch) as the audit
  // log says it was then.
  ApiReply Map(const Params& query);
  // What the page needs to know about its session: the server, whether the
  // dashboard reads with a token, and whether valet-server takes Admin calls
  // without one (then actions need no token).
  ApiReply Session(const std::string& csrf_token);

  // POST /api/actions/NAME with a JSON object `body`: send, resync, dropoff,
  // pickup, pause, resume, shutdown, block, unblock, release. `operator_token` is
  // the X-Valet-Operator-Token header (none: the call carries no token).
  ApiReply Action(const std::string& name, const std::string& body,
                  const std::optional<std::string>& operator_token);

 private:
  ApiReply Refused(const char* rpc, const grpc::Status& status, bool with_page_token);
  template <typename Request, typename Reply>
  using UnaryCall = grpc::Status (v1::Admin::Stub::*)(grpc::ClientContext*, const Request&,
                                                      Reply*);
  // One unary Admin call on a prepared `context`; the error reply to send
  // instead when valet-server refused it.
  template <typename Request, typename Reply>
  std::optional<ApiReply> Call(const char* rpc, UnaryCall<Request, Reply> call,
                               grpc::ClientContext& context, const Request& request, Reply& reply,
                               bool with_page_token) {
    const grpc::Status s = (client_.stub().*call)(&context, request, &reply);
    if (!s.ok()) return Refused(rpc, s, with_page_token);
    return std::nullopt;
  }
  // A read with the dashboard's own token.
  template <typename Request, typename Reply>
  std::optional<ApiReply> Fetch(const char* rpc, UnaryCall<Request, Reply> call, Reply& reply) {
    grpc::ClientContext context;
    client_.Prepare(context);
    return Call(rpc, call, context, Request{}, reply, false);
  }
  // An action with the page's operator token (std::nullopt: none), never
  // the dashboard's own: acting needs the operator who types it.
  template <typename Request, typename Reply>
  std::optional<ApiReply> Act(const char* rpc, UnaryCall<Request, Reply> call,
                              const Request& request, Reply& reply,
                              const std::optional<std::string>& token) {
    grpc::ClientContext context;
    client_.PrepareAs(context, token);
    return Call(rpc, call, context, request, reply, true);
  }

  AdminClient& client_;
};

}  // namespace valet::ctl::dashboard

#endif  // VALET_TOOLS_VALETCTL_DASHBOARD_DASHBOARD_API_H_
