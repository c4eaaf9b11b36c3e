#include "tools/valetctl/dashboard/dashboard_api.h"

#include <charconv>
#include <set>

#include "tools/valetctl/proto_rows.h"
#include "tools/valetctl/server_scene.h"
#include "tools/valetctl/svg_render.h"
#include "tools/valetctl/time_text.h"
#include "transport/operator_token.h"

namespace valet::ctl::dashboard {
namespace {

constexpr int kAuditDefault = 100;
constexpr int kAuditMost = 1000;  // a page's worth; the page asks for more with after_seq

Json Rows(const std::vector<Column>& columns, const std::vector<Record>& records) {
  Json out = Json::array();
  for (const Record& r : records) out.push_back(ObjectOf(columns, r));
  return out;
}

// A whole number in `text`, or nullopt.
std::optional<std::int64_t> WholeNumber(const std::string& text) {
  std::int64_t v = 0;
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, v);
  if (text.empty() || ec != std::errc() || ptr != end) return std::nullopt;
  return v;
}

ApiReply BadRequest(std::string message) {
  return ApiReply::Error(400, std::move(message), "INVALID_ARGUMENT");
}

// The JSON object of an action's body, each field checked for its type;
// unknown fields are refused so a typo is not silently ignored.
class Body {
 public:
  static std::optional<Body> Parse(const std::string& text, const std::set<std::string>& allowed,
                                   ApiReply* bad) {
    Body b;
    try {
      b.json_ = nlohmann::json::parse(text.empty() ? "{}" : text);
    } catch (const nlohmann::json::parse_error& e) {
      *bad = BadRequest(std::string("the request body is not JSON (") + e.what() +
                        "); send an object such as {\"reason\": \"...\"}");
      return std::nullopt;
    }
    if (!b.json_.is_object()) {
      *bad = BadRequest("the request body must be a JSON object, not " +
                        std::string(b.json_.type_name()));
      return std::nullopt;
    }
    for (const auto& [key, value] : b.json_.items()) {
      if (allowed.count(key) == 0) {
        std::string list;
        for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
        *bad = BadRequest("unknown field '" + key + "'; this action takes " +
                          (list.empty() ? "no fields" : list));
        return std::nullopt;
      }
    }
    return b;
  }

  // A string field; "" when absent. False (with `bad`) when not a string.
  bool Str(const char* key, std::string* out, ApiReply* bad) const {
    if (!json_.contains(key) || json_[key].is_null()) return true;
    if (!json_[key].is_string()) {
      *bad = BadRequest(std::string(key) + " must be a string");
      return false;
    }
    *out = json_[key].get<std::string>();
    return true;
  }
  // A required vertex id (a positive whole number).
  bool Vertex(std::int32_t* out, ApiReply* bad) const {
    if (!json_.contains("vertex") || !json_["vertex"].is_number_integer()) {
      *bad = BadRequest("vertex must be a vertex id (a whole number), e.g. {\"vertex\": 7}");
      return false;
    }
    const auto v = json_["vertex"].get<std::int64_t>();
    if (v <= 0 || v > INT32_MAX) {
      *bad = BadRequest("vertex must be a vertex id of the lot (1 or more), got " +
                        std::to_string(v));
      return false;
    }
    *out = static_cast<std::int32_t>(v);
    return true;
  }

 private:
  nlohmann::json json_;
};

// What the audit log is told when the operator gives no reason: refused,
// since the page asks for one.
bool NeedReason(const std::string& reason, ApiReply* bad) {
  if (!reason.empty()) return true;
  *bad = BadRequest("reason: say why (it is written to the audit log with the action)");
  return false;
}

// An action's arguments. `fields` names the ones it takes, of car, vertex
// and reason (any other field in the body is refused); a vertex and a
// reason, when taken, are required, a car is "" when absent.
struct ActionArgs {
  std::string car;
  std::int32_t vertex = 0;
  std::string reason;
};

std::optional<ActionArgs> ParseArgs(const std::string& text, const std::set<std::string>& fields,
                                    ApiReply* bad) {
  auto body = Body::Parse(text, fields, bad);
  if (!body) return std::nullopt;
  ActionArgs a;
  if (fields.count("car") != 0 && !body->Str("car", &a.car, bad)) return std::nullopt;
  if (fields.count("vertex") != 0 && !body->Vertex(&a.vertex, bad)) return std::nullopt;
  if (fields.count("reason") != 0 &&
      (!body->Str("reason", &a.reason, bad) || !NeedReason(a.reason, bad))) {
    return std::nullopt;
  }
  return a;
}

Json Ids(const google::protobuf::RepeatedField<std::int32_t>& ids) {
  Json out = Json::array();
  for (std::int32_t v : ids) out.push_back(v);
  return out;
}

Json Strings(const google::protobuf::RepeatedPtrField<std::string>& items) {
  Json out = Json::array();
  for (const std::string& s : items) out.push_back(s);
  return out;
}

}  // namespace

ApiReply ApiReply::Error(int status, std::string message, std::string code) {
  ApiReply r;
  r.status = status;
  r.body["error"] = std::move(message);
  r.body["code"] = std::move(code);
  return r;
}

int HttpStatusOf(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::INVALID_ARGUMENT:
    case grpc::StatusCode::OUT_OF_RANGE: return 400;
    case grpc::StatusCode::UNAUTHENTICATED: return 401;
    case grpc::StatusCode::PERMISSION_DENIED: return 403;
    case grpc::StatusCode::NOT_FOUND: return 404;
    case grpc::StatusCode::ALREADY_EXISTS:
    case grpc::StatusCode::ABORTED:
    case grpc::StatusCode::FAILED_PRECONDITION: return 409;
    case grpc::StatusCode::RESOURCE_EXHAUSTED: return 429;
    case grpc::StatusCode::UNIMPLEMENTED: return 501;
    case grpc::StatusCode::UNAVAILABLE: return 503;
    case grpc::StatusCode::DEADLINE_EXCEEDED: return 504;
    default: return 502;  // the server failed; the dashboard is a gateway
  }
}

ApiReply DashboardApi::Refused(const char* rpc, const grpc::Status& status,
                               bool with_page_token) {
  std::string message = client_.Failed(rpc, status).message;
  if (with_page_token && status.error_code() == grpc::StatusCode::UNAUTHENTICATED) {
    // The CLI's hint names --token-file; on the page the token is typed in.
    message = std::string(rpc) + " refused by valet-server (UNAUTHENTICATED): " +
              status.error_message() + "; enter the operator token on the page to act";
  }
  return ApiReply::Error(HttpStatusOf(status.error_code()), message,
                         std::string(CodeName(status.error_code())));
}

ApiReply DashboardApi::Lot() {
  v1::GetLotReply lot;
  if (auto refused = Fetch("GetLot", &v1::Admin::Stub::GetLot, lot)) return *refused;
  ApiReply r;
  r.body = ObjectOf(LotColumns(), LotRecord(lot));
  return r;
}

ApiReply DashboardApi::Vertices() {
  v1::ListVerticesReply reply;
  if (auto refused = Fetch("ListVertices", &v1::Admin::Stub::ListVertices, reply)) {
    return *refused;
  }
  std::vector<Record> rows;
  for (const auto& v : reply.vertices()) rows.push_back(VertexRecord(v));
  ApiReply r;
  r.body["vertices"] = Rows(VertexColumns(), rows);
  return r;
}

ApiReply DashboardApi::Cars() {
  v1::ListCarsReply reply;
  if (auto refused = Fetch("ListCars", &v1::Admin::Stub::ListCars, reply)) return *refused;
  Json cars = Json::array();
  for (const auto& car : reply.cars()) {
    Json row = ObjectOf(CarColumns(), CarRecord(car));
    if (car.has_pose()) {
      row["pose"] = {{"x", car.pose().x()},
                     {"y", car.pose().y()},
                     {"heading_rad", car.pose().heading_rad()},
                     {"next_vertex", car.pose().next_vertex_id()},
                     {"at_ms", car.pose().at_ms()}};
    } else {
      row["pose"] = nullptr;
    }
    cars.push_back(std::move(row));
  }
  ApiReply r;
  r.body["cars"] = std::move(cars);
  return r;
}

ApiReply DashboardApi::Grants() {
  v1::ListGrantsReply reply;
  if (auto refused = Fetch("ListGrants", &v1::Admin::Stub::ListGrants, reply)) return *refused;
  std::vector<Record> rows;
  for (const auto& g : reply.grants()) rows.push_back(GrantRecord(g));
  ApiReply r;
  r.body["grants"] = Rows(GrantColumns(), rows);
  return r;
}

ApiReply DashboardApi::Stats() {
  v1::GetStatsReply reply;
  if (auto refused = Fetch("GetStats", &v1::Admin::Stub::GetStats, reply)) return *refused;
  ApiReply r;
  r.body = ObjectOf(StatsColumns(), StatsRecord(reply));
  return r;
}

ApiReply DashboardApi::Audit(const Params& query) {
  static const std::set<std::string> kKnown = {"car",   "vertex",    "kind", "since",
                                               "until", "after_seq", "limit"};
  for (const auto& [key, value] : query) {
    if (kKnown.count(key) == 0) {
      return BadRequest("unknown audit filter '" + key +
                        "'; use car, vertex, kind, since, until, after_seq, limit");
    }
  }
  auto get = [&](const char* key) -> std::string {
    const auto it = query.find(key);
    return it == query.end() ? "" : it->second;
  };
  v1::QueryAuditRequest request;
  if (const std::string car = get("car"); !car.empty()) request.set_car_id(car);
  if (const std::string kind = get("kind"); !kind.empty()) request.set_kind(kind);
  if (const std::string v = get("vertex"); !v.empty()) {
    const auto id = WholeNumber(v);
    if (!id || *id <= 0 || *id > INT32_MAX) {
      return BadRequest("vertex must be a vertex id (a whole number, 1 or more), got '" + v + "'");
    }
    request.set_vertex_id(static_cast<std::int32_t>(*id));
  }
  const std::int64_t now = NowMs();
  for (const char* key : {"since", "until"}) {
    const std::string text = get(key);
    if (text.empty()) continue;
    auto t = ParseTimePoint(text, now);
    if (!t.ok()) return BadRequest(std::string(key) + ": " + t.status().message());
    if (std::string(key) == "since") {
      request.set_since_ms(*t);
    } else {
      request.set_until_ms(*t);
    }
  }
  if (const std::string a = get("after_seq"); !a.empty()) {
    const auto seq = WholeNumber(a);
    if (!seq || *seq < 0) return BadRequest("after_seq must be an audit seq (0 or more), got '" + a + "'");
    request.set_after_seq(*seq);
  }
  int limit = kAuditDefault;
  if (const std::string l = get("limit"); !l.empty()) {
    const auto n = WholeNumber(l);
    if (!n || *n < 1 || *n > kAuditMost) {
      return BadRequest("limit must be 1.." + std::to_string(kAuditMost) + " rows, got '" + l + "'");
    }
    limit = static_cast<int>(*n);
  }
  request.set_limit(limit);
  grpc::ClientContext c;
  client_.Prepare(c);
  auto reader = client_.stub().QueryAudit(&c, request);
  std::vector<Record> rows;
  std::int64_t last = 0;
  v1::AuditEvent e;
  while (reader->Read(&e)) {
    rows.push_back(AuditRecordRow(e));
    last = e.seq();
  }
  if (auto s = reader->Finish(); !s.ok()) return Refused("QueryAudit", s, false);
  ApiReply r;
  r.body["rows"] = Rows(AuditColumns(), rows);
  // A full page may have more behind it: ask again with after_seq.
  r.body["next_after_seq"] = static_cast<int>(rows.size()) == limit ? Json(last) : Json(nullptr);
  return r;
}

ApiReply DashboardApi::Verify() {
  v1::VerifyAuditReply v;
  if (auto refused = Fetch("VerifyAudit", &v1::Admin::Stub::VerifyAudit, v)) return *refused;
  ApiReply r;
  r.body["ok"] = v.ok();
  r.body["rows"] = v.rows();
  r.body["last_seq"] = v.last_seq();
  r.body["chain_ok"] = v.chain_ok();
  r.body["chain_break_seq"] = v.chain_break_seq() == 0 ? Json(nullptr) : Json(v.chain_break_seq());
  r.body["chain_break"] = v.chain_break().empty() ? Json(nullptr) : Json(v.chain_break());
  Json violations = Json::array();
  for (const auto& x : v.violations()) violations.push_back({{"seq", x.seq()}, {"what", x.what()}});
  r.body["violations"] = std::move(violations);
  r.body["holds_mismatch"] = Strings(v.holds_mismatch());
  r.body["first_bad_seq"] = v.first_bad_seq() == 0 ? Json(nullptr) : Json(v.first_bad_seq());
  r.body["first_bad_row"] = nullptr;
  if (v.first_bad_seq() > 0) {
    grpc::ClientContext rc;
    client_.Prepare(rc);
    v1::QueryAuditRequest q;
    q.set_after_seq(v.first_bad_seq() - 1);
    q.set_limit(1);
    auto reader = client_.stub().QueryAudit(&rc, q);
    v1::AuditEvent e;
    if (reader->Read(&e)) r.body["first_bad_row"] = ObjectOf(AuditColumns(), AuditRecordRow(e));
    while (reader->Read(&e)) {
    }
    if (auto s = reader->Finish(); !s.ok()) return Refused("QueryAudit", s, false);
  }
  return r;
}

ApiReply DashboardApi::Map(const Params& query) {
  std::optional<std::int64_t> at;
  for (const auto& [key, value] : query) {
    if (key != "at_ms") return BadRequest("unknown map parameter '" + key + "'; use at_ms");
    const auto ms = WholeNumber(value);
    if (!ms || *ms < 0) {
      return BadRequest("at_ms must be a time in ms since the Unix epoch (0 or more), got '" +
                        value + "'");
    }
    at = *ms;
  }
  Outcome failed;
  auto got = SceneOfServer(client_, at, &failed);
  if (!failed.ok()) {
    // SceneOfServer already turned the status into the client's message.
    const bool unreachable = failed.exit == Exit::kUnreachable;
    return ApiReply::Error(unreachable ? 503 : 502, failed.message,
                           unreachable ? "UNAVAILABLE" : "REFUSED");
  }
  if (!got.ok()) return ApiReply::Error(502, got.status().message(), "REPLAY");
  got->scene.source = "valet-server at " + client_.address();
  ApiReply r;
  r.body["svg"] = RenderSvg(got->scene);
  r.body["when"] = got->scene.when;
  r.body["violation"] = got->violation ? Json(*got->violation) : Json(nullptr);
  return r;
}

ApiReply DashboardApi::Session(const std::string& csrf_token) {
  ApiReply r;
  r.body["server"] = client_.address();
  r.body["csrf"] = csrf_token;
  // Does valet-server take Admin calls with no token? One GetStats without
  // one tells (it changes nothing).
  grpc::ClientContext c;
  client_.PrepareAs(c, std::nullopt);
  v1::GetStatsReply stats;
  const grpc::Status s = client_.stub().GetStats(&c, {}, &stats);
  if (s.ok()) {
    r.body["server_needs_token"] = false;
    r.body["note"] = "valet-server takes Admin calls without an operator token (it runs without "
                     "--operator-tokens): every action works without one";
  } else if (s.error_code() == grpc::StatusCode::UNAUTHENTICATED) {
    r.body["server_needs_token"] = true;
    r.body["note"] = "valet-server needs an operator token for every action: without one this "
                     "page is read-only";
  } else {
    r.body["server_needs_token"] = nullptr;
    r.body["note"] = client_.Failed("GetStats", s).message;
  }
  return r;
}

ApiReply DashboardApi::Action(const std::string& name, const std::string& text,
                              const std::optional<std::string>& operator_token) {
  ApiReply bad;
  std::optional<std::string> token;
  if (operator_token) {
    auto t = transport::ParseOperatorToken(*operator_token, "the X-Valet-Operator-Token header");
    if (!t.ok()) return BadRequest(t.status().message());
    token = std::move(*t);
  }
  ApiReply r;
  if (name == "send") {
    auto args = ParseArgs(text, {"car", "vertex", "reason"}, &bad);
    if (!args) return bad;
    if (args->car.empty()) {
      return BadRequest("car: name the car to send, e.g. {\"car\": \"car-1\"}");
    }
    v1::SendCarRequest req;
    req.set_car_id(args->car);
    req.set_target_vertex_id(args->vertex);
    req.set_reason(args->reason);
    v1::SendCarReply reply;
    if (auto refused = Act("SendCar", &v1::Admin::Stub::SendCar, req, reply, token)) {
      return *refused;
    }
    const bool granted = reply.has_grant() && reply.grant().grant_id() != 0;
    Json waiting_for = Json::array();
    for (const auto& w : reply.waiting_for()) waiting_for.push_back(w.description());
    r.body = {{"car", args->car},
              {"target", args->vertex},
              {"request", reply.request_id()},
              {"outcome", granted ? "granted" : "waiting"},
              {"grant", granted ? Json(reply.grant().grant_id()) : Json(nullptr)},
              {"path", granted ? Ids(reply.grant().path()) : Json::array()},
              {"waiting_for", std::move(waiting_for)}};
    return r;
  }
  if (name == "resync") {
    auto args = ParseArgs(text, {"car", "vertex", "reason"}, &bad);
    if (!args) return bad;
    if (args->car.empty()) {
      return BadRequest("car: name the car to resync, e.g. {\"car\": \"car-1\"}");
    }
    v1::ResyncCarRequest req;
    req.set_car_id(args->car);
    req.set_vertex_id(args->vertex);
    req.set_reason(args->reason);
    v1::ResyncCarReply reply;
    if (auto refused = Act("ResyncCar", &v1::Admin::Stub::ResyncCar, req, reply, token)) {
      return *refused;
    }
    r.body = {{"car", args->car},
              {"vertex", args->vertex},
              {"released", Ids(reply.released())},
              {"distance", reply.distance()},
              {"reason", args->reason}};
    return r;
  }
  if (name == "dropoff") {
    auto args = ParseArgs(text, {"car"}, &bad);
    if (!args) return bad;
    if (args->car.empty()) return BadRequest("car: name the car standing on a drop-off vertex");
    v1::DropOffRequest req;
    req.set_car_id(args->car);
    v1::DropOffReply reply;
    if (auto refused = Act("DropOff", &v1::Admin::Stub::DropOff, req, reply, token)) {
      return *refused;
    }
    r.body = {{"car", args->car},
              {"decision", reply.decision()},
              {"target", reply.target_vertex_id() == 0 ? Json(nullptr)
                                                       : Json(reply.target_vertex_id())}};
    return r;
  }
  if (name == "pickup") {
    auto args = ParseArgs(text, {"car"}, &bad);
    if (!args) return bad;
    v1::RequestPickupRequest req;
    req.set_car_id(args->car);
    v1::RequestPickupReply reply;
    if (auto refused = Act("RequestPickup", &v1::Admin::Stub::RequestPickup, req, reply, token)) {
      return *refused;
    }
    r.body = {{"pickup", reply.pickup_id()},
              {"car", reply.car_id().empty() ? Json(nullptr) : Json(reply.car_id())},
              {"pickup_vertex", reply.pickup_vertex_id() == 0 ? Json(nullptr)
                                                              : Json(reply.pickup_vertex_id())},
              {"queued", reply.queued()},
              {"position", reply.queued() ? Json(reply.position()) : Json(nullptr)}};
    return r;
  }
  if (name == "pause" || name == "resume") {
    auto args = ParseArgs(text, {"car", "reason"}, &bad);
    if (!args) return bad;
    Json cars;
    if (name == "pause") {
      v1::PauseRequest req;
      req.set_car_id(args->car);
      req.set_reason(args->reason);
      v1::PauseReply reply;
      if (auto refused = Act("Pause", &v1::Admin::Stub::Pause, req, reply, token)) return *refused;
      cars = Strings(reply.cars());
    } else {
      v1::ResumeRequest req;
      req.set_car_id(args->car);
      req.set_reason(args->reason);
      v1::ResumeReply reply;
      if (auto refused = Act("Resume", &v1::Admin::Stub::Resume, req, reply, token)) {
        return *refused;
      }
      cars = Strings(reply.cars());
    }
    r.body = {{name == "pause" ? "paused" : "resumed", std::move(cars)}, {"reason", args->reason}};
    return r;
  }
  if (name == "shutdown") {
    auto args = ParseArgs(text, {"reason"}, &bad);
    if (!args) return bad;
    v1::ShutdownRequest req;
    req.set_reason(args->reason);
    v1::ShutdownReply reply;
    if (auto refused = Act("Shutdown", &v1::Admin::Stub::Shutdown, req, reply, token)) {
      return *refused;
    }
    r.body = {{"cars_told", reply.cars_told()},
              {"requests_withdrawn", reply.requests_withdrawn()},
              {"stopping", Strings(reply.stopping())},
              {"deadline", Rfc3339Utc(reply.deadline_ms())},
              {"reason", args->reason}};
    return r;
  }
  if (name == "block" || name == "unblock" || name == "release") {
    auto args = ParseArgs(text, {"vertex", "reason"}, &bad);
    if (!args) return bad;
    r.body = {{"vertex", args->vertex}, {"reason", args->reason}};
    if (name == "block") {
      v1::BlockVertexRequest req;
      req.set_vertex_id(args->vertex);
      req.set_reason(args->reason);
      v1::BlockVertexReply reply;
      if (auto refused = Act("BlockVertex", &v1::Admin::Stub::BlockVertex, req, reply, token)) {
        return *refused;
      }
      r.body["blocked"] = true;
    } else if (name == "unblock") {
      v1::UnblockVertexRequest req;
      req.set_vertex_id(args->vertex);
      req.set_reason(args->reason);
      v1::UnblockVertexReply reply;
      if (auto refused = Act("UnblockVertex", &v1::Admin::Stub::UnblockVertex, req, reply, token)) {
        return *refused;
      }
      r.body["blocked"] = false;
    } else {
      v1::ForceReleaseRequest req;
      req.set_vertex_id(args->vertex);
      req.set_reason(args->reason);
      v1::ForceReleaseReply reply;
      if (auto refused = Act("ForceRelease", &v1::Admin::Stub::ForceRelease, req, reply, token)) {
        return *refused;
      }
      r.body["was_holder"] = reply.was_holder();
    }
    return r;
  }
  return ApiReply::Error(404,
                         "no action '" + name +
                             "'; the actions are send, resync, dropoff, pickup, pause, resume, "
                             "shutdown, block, unblock, release",
                         "NOT_FOUND");
}

}  // namespace valet::ctl::dashboard
