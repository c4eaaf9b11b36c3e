// Fleet.ReleaseVertex and Fleet.ReportArrival: the unary forms of Drive's
// departed and arrived reports, checked against the caller's session.
#include "server/rpc/convert.h"
#include "server/rpc/fleet_handlers.h"

namespace valet::rpc {

grpc::Status HandleReleaseVertex(RpcCore& core, const v1::ReleaseVertexRequest& request,
                                 v1::ReleaseVertexReply* /*reply*/) {
  auto session = core.sessions().Resolve(request.session_id(), request.epoch());
  if (!session.ok()) return ToGrpc(session.status());
  core.sessions().Touch(session->session_id);
  return ToGrpc(core.ledger().Release(session->car_id, session->epoch, request.vertex_id()));
}

grpc::Status HandleReportArrival(RpcCore& core, const v1::ReportArrivalRequest& request,
                                 v1::ReportArrivalReply* reply) {
  auto session = core.sessions().Resolve(request.session_id(), request.epoch());
  if (!session.ok()) return ToGrpc(session.status());
  // The grant is done when this is its target; decide before it completes.
  bool target = false;
  for (const GrantRecord& g : core.ledger().Snapshot().active_grants) {
    if (g.car_id == session->car_id && g.path.back() == request.vertex_id()) target = true;
  }
  Status arrived = core.ledger().Arrive(session->car_id, session->epoch, request.vertex_id());
  if (!arrived.ok()) return ToGrpc(arrived);
  core.sessions().Touch(session->session_id,
                        [&](CarSession& s) { s.vertex = request.vertex_id(); });
  reply->set_grant_done(target);
  return grpc::Status::OK;
}

}  // namespace valet::rpc
