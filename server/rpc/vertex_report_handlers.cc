// Fleet.ReleaseVertex and Fleet.ReportArrival: the unary forms of Drive's
// departed and arrived reports, checked against the caller's session. Like
// Drive's, they reach the parking manager once the ledger has applied them.
#include "server/rpc/convert.h"
#include "server/rpc/fleet_handlers.h"

namespace valet::rpc {

Status ReportDeparture(RpcCore& core, const CarSession& session, VertexId vertex) {
  const auto latest = core.sessions().FindCar(session.car_id);
  const bool driven_away = latest && latest->session_id == session.session_id &&
                           latest->handed_over && latest->vertex == vertex;
  if (!driven_away) {
    VALET_RETURN_IF_ERROR(core.ledger().Release(session.car_id, session.epoch, vertex));
  }
  core.ToManager([car = session.car_id, vertex](ParkingManager& m) { m.OnDeparted(car, vertex); });
  return Status::Ok();
}

grpc::Status HandleReleaseVertex(RpcCore& core, const v1::ReleaseVertexRequest& request,
                                 v1::ReleaseVertexReply* /*reply*/) {
  auto session = core.sessions().Resolve(request.session_id(), request.epoch());
  if (!session.ok()) return ToGrpc(session.status());
  core.sessions().Touch(session->session_id);
  return ToGrpc(ReportDeparture(core, *session, request.vertex_id()));
}

grpc::Status HandleReportArrival(RpcCore& core, const v1::ReportArrivalRequest& request,
                                 v1::ReportArrivalReply* reply) {
  auto session = core.sessions().Resolve(request.session_id(), request.epoch());
  if (!session.ok()) return ToGrpc(session.status());
  bool grant_done = false;
  Status arrived =
      core.ledger().Arrive(session->car_id, session->epoch, request.vertex_id(), &grant_done);
  if (!arrived.ok()) return ToGrpc(arrived);
  core.sessions().Touch(session->session_id,
                        [&](CarSession& s) { s.vertex = request.vertex_id(); });
  core.ToManager([car = session->car_id, v = request.vertex_id()](ParkingManager& m) {
    m.OnArrived(car, v);
  });
  reply->set_grant_done(grant_done);
  return grpc::Status::OK;
}

}  // namespace valet::rpc
