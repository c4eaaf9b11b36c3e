#include "server/rpc/car_resync.h"

#include <spdlog/spdlog.h>

#include <cstdio>

#include "common/caller_text.h"

namespace valet::rpc {

Result<ResyncOutcome> ResyncCar(RpcCore& core, const std::string& car_id, VertexId vertex,
                                const std::string& reason, bool automatic) {
  const std::optional<CarSession> session = core.sessions().FindCar(car_id);
  if (!session || !session->sink || session->lost) {
    // Unknown car first (NOT_FOUND), as the ledger would say it.
    VALET_ASSIGN_OR_RETURN(const LedgerSnapshot snap,
                           core.ledger().ReadSnapshot(SnapshotDetail::kRecords));
    bool known = false;
    for (const CarRecord& c : snap.cars) known |= c.car_id == car_id;
    if (!known) return Status::NotFound("unknown car " + QuoteForMessage(car_id));
    return Status::FailedPrecondition(
        car_id + " is not connected, so it cannot hear a resync; when it reconnects its hello "
        "resyncs it from the vertex its robot stands on");
  }
  ResyncOrder order{.car_id = car_id, .epoch = session->epoch, .vertex = vertex,
                    .pose = session->pose, .reason = reason, .automatic = automatic};
  VALET_ASSIGN_OR_RETURN(auto done, core.ledger().ResyncCar(order));
  char where[96];
  std::snprintf(where, sizeof where, "x=%.2f y=%.2f distance=%.2f", session->pose->x,
                session->pose->y, done.distance);
  std::string released;
  for (VertexId v : done.released) released += (released.empty() ? "" : ",") + std::to_string(v);
  const char* by = automatic ? "server" : "operator";
  spdlog::warn("event=resync car={} vertex={} by={} {} released={} reason=\"{}\"", car_id, vertex,
               by, where, released.empty() ? "-" : released, reason);
  core.sessions().Touch(session->session_id, [&](CarSession& cs) {
    cs.vertex = vertex;
    cs.resync_told = vertex;
  });
  v1::ServerCommand command;
  command.mutable_resync()->set_vertex_id(vertex);
  command.mutable_resync()->set_reason(std::string(automatic ? "server" : "operator") +
                                       " ResyncCar to " + std::to_string(vertex) + ": " + reason);
  if (!core.sessions().Push(car_id, command)) {
    // The ledger has it on `vertex` already; its reconnect resyncs it again
    // from where its robot stands (rules.h, P1).
    spdlog::warn("event=resync_not_told car={} vertex={} why=\"its stream closed\"", car_id,
                 vertex);
  }
  core.ToManager([car_id, vertex, why = std::string(by) + " resync"](ParkingManager& m) {
    m.OnResynced(car_id, vertex, why);
  });
  core.PublishCarEvent(car_id, "resynced",
                       "vertex=" + std::to_string(vertex) + " by=" + by + " " + where +
                           " released=" + (released.empty() ? "-" : released));
  return done;
}

}  // namespace valet::rpc
