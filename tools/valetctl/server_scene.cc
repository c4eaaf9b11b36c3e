#include "tools/valetctl/server_scene.h"

#include "tools/valetctl/proto_rows.h"
#include "tools/valetctl/time_text.h"

namespace valet::ctl {
namespace {

// The most rows one QueryAudit call may return (the server's limit).
constexpr int kAuditPage = 100000;

template <typename Reply, typename Call>
bool Unary(AdminClient& client, const char* rpc, Call call, Reply* reply, Outcome* failed) {
  grpc::ClientContext c;
  client.Prepare(c);
  if (auto s = call(client.stub(), &c, reply); !s.ok()) {
    *failed = client.Failed(rpc, s);
    return false;
  }
  return true;
}

}  // namespace

void PastState::Feed(const AuditRecord& row) {
  replay.Feed(row);
  grants.Feed(row);
  last_seq = row.seq;
}

std::vector<HoldRecord> PastState::Holds() const {
  std::vector<HoldRecord> out;
  for (const auto& [v, h] : replay.holds()) out.push_back(h);
  return out;
}

std::string AsOf(std::int64_t at_ms, const PastState& past) {
  return "as of " + LocalHumanTime(at_ms) + " (audit log replayed through seq " +
         std::to_string(past.last_seq) + ")";
}

std::optional<std::string> FirstViolation(const PastState& past) {
  if (past.replay.violations().empty()) return std::nullopt;
  return "the audit log does not replay cleanly (first at seq " +
         std::to_string(past.replay.violations().front().seq) + ": " +
         past.replay.violations().front().what + ")";
}

Result<ServerScene> SceneOfServer(AdminClient& client, const std::optional<std::int64_t>& at,
                                  Outcome* failed) {
  v1::GetLotReply lot;
  v1::ListVerticesReply vertices;
  if (!Unary(client, "GetLot",
             [](v1::Admin::Stub& s, grpc::ClientContext* c, v1::GetLotReply* r) {
               return s.GetLot(c, {}, r);
             },
             &lot, failed) ||
      !Unary(client, "ListVertices",
             [](v1::Admin::Stub& s, grpc::ClientContext* c, v1::ListVerticesReply* r) {
               return s.ListVertices(c, {}, r);
             },
             &vertices, failed)) {
    return Status::Cancelled("");
  }
  if (!at) {
    v1::ListCarsReply cars;
    v1::ListGrantsReply grants;
    if (!Unary(client, "ListCars",
               [](v1::Admin::Stub& s, grpc::ClientContext* c, v1::ListCarsReply* r) {
                 return s.ListCars(c, {}, r);
               },
               &cars, failed) ||
        !Unary(client, "ListGrants",
               [](v1::Admin::Stub& s, grpc::ClientContext* c, v1::ListGrantsReply* r) {
                 return s.ListGrants(c, {}, r);
               },
               &grants, failed)) {
      return Status::Cancelled("");
    }
    const std::int64_t now = NowMs();
    ServerScene out{SceneFromServer(lot, vertices, cars, grants, now), std::nullopt};
    out.scene.when = "now (" + LocalHumanTime(now) + ")";
    return out;
  }
  PastState past;
  while (true) {
    grpc::ClientContext c;
    client.Prepare(c);
    v1::QueryAuditRequest request;
    request.set_until_ms(*at + 1);  // rows with at_ms <= at
    request.set_after_seq(past.last_seq);
    request.set_limit(kAuditPage);
    auto reader = client.stub().QueryAudit(&c, request);
    v1::AuditEvent e;
    int rows = 0;
    while (reader->Read(&e)) {
      auto row = FromProto(e);
      if (!row.ok()) {
        *failed = Outcome::Refused(row.status().message());
        return Status::Cancelled("");
      }
      past.Feed(*row);
      ++rows;
    }
    if (auto s = reader->Finish(); !s.ok()) {
      *failed = client.Failed("QueryAudit", s);
      return Status::Cancelled("");
    }
    if (rows < kAuditPage) break;
  }
  VALET_ASSIGN_OR_RETURN(auto scene,
                         WithHolds(GeometryOf(lot, vertices), past.Holds(), past.grants));
  scene.when = AsOf(*at, past);
  return ServerScene{std::move(scene), FirstViolation(past)};
}

}  // namespace valet::ctl
