#include "server/rpc/services.h"


#include "server/rpc/admin_handlers.h"
#include "server/rpc/fleet_handlers.h"

namespace valet::rpc {

grpc::Status FleetService::AdmitSession(const grpc::ServerContextBase& context,
                                        const std::string& session_id, std::int64_t epoch) const {
  if (!access_.mtls()) return grpc::Status::OK;
  // A session id names its car for good (SessionRegistry never moves one to
  // another car), so checking it here cannot race with the handler.
  auto session = core_.sessions().Resolve(session_id, epoch);
  if (!session.ok()) return grpc::Status::OK;
  return access_.AdmitCar(context, session->car_id);
}

grpc::ServerBidiReactor<v1::CarReport, v1::ServerCommand>* FleetService::Drive(
    grpc::CallbackServerContext* context) {
  // The car id arrives in the hello: the reactor checks it against this.
  return StartDrive(core_, context, access_.CertifiedCar(*context));
}
grpc::ServerUnaryReactor* FleetService::ReservePath(grpc::CallbackServerContext* context,
                                                    const v1::ReservePathRequest* request,
                                                    v1::ReservePathReply* reply) {
  return StartReservePath(core_, context, request, reply, [this, context, request] {
    return AdmitSession(*context, request->session_id(), request->epoch());
  });
}
grpc::ServerUnaryReactor* FleetService::ReleaseVertex(grpc::CallbackServerContext* context,
                                                      const v1::ReleaseVertexRequest* request,
                                                      v1::ReleaseVertexReply* /*reply*/) {
  return StartReleaseVertex(core_, context, request,
                            AdmitSession(*context, request->session_id(), request->epoch()));
}
grpc::ServerUnaryReactor* FleetService::ReportArrival(grpc::CallbackServerContext* context,
                                                      const v1::ReportArrivalRequest* request,
                                                      v1::ReportArrivalReply* reply) {
  return StartReportArrival(core_, context, request, reply,
                            AdmitSession(*context, request->session_id(), request->epoch()));
}
// The map names no car, so any peer that may connect (under mTLS: any
// certificate of the CA) may read it.
grpc::Status FleetService::GetMap(grpc::ServerContext*, const v1::GetMapRequest* request,
                                  v1::GetMapReply* reply) {
  RpcCore::CallScope call(core_);
  return HandleGetMap(core_, *request, reply);
}

// Every Admin call needs an operator token when the server has any; a car
// reads the lot with Fleet.GetMap instead.
template <typename Handle>
grpc::Status AdminService::Admitted(const grpc::ServerContext& context, std::string_view rpc,
                                    Handle handle) {
  RpcCore::CallScope call(core_);
  grpc::Status denied = access_.AdmitOperator(context, rpc);
  if (!denied.ok()) return denied;
  return handle();
}

grpc::Status AdminService::GetLot(grpc::ServerContext* c, const v1::GetLotRequest* q,
                                  v1::GetLotReply* r) {
  return Admitted(*c, "GetLot", [&] { return HandleGetLot(core_, *q, r); });
}
grpc::Status AdminService::ListVertices(grpc::ServerContext* c, const v1::ListVerticesRequest* q,
                                        v1::ListVerticesReply* r) {
  return Admitted(*c, "ListVertices", [&] { return HandleListVertices(core_, *q, r); });
}
grpc::Status AdminService::ListCars(grpc::ServerContext* c, const v1::ListCarsRequest* q,
                                    v1::ListCarsReply* r) {
  return Admitted(*c, "ListCars", [&] { return HandleListCars(core_, *q, r); });
}
grpc::Status AdminService::ListGrants(grpc::ServerContext* c, const v1::ListGrantsRequest* q,
                                      v1::ListGrantsReply* r) {
  return Admitted(*c, "ListGrants", [&] { return HandleListGrants(core_, *q, r); });
}
grpc::Status AdminService::SendCar(grpc::ServerContext* c, const v1::SendCarRequest* q,
                                   v1::SendCarReply* r) {
  return Admitted(*c, "SendCar", [&] { return HandleSendCar(core_, *q, r); });
}
grpc::Status AdminService::DropOff(grpc::ServerContext* c, const v1::DropOffRequest* q,
                                   v1::DropOffReply* r) {
  return Admitted(*c, "DropOff", [&] { return HandleDropOff(core_, *q, r); });
}
grpc::Status AdminService::RequestPickup(grpc::ServerContext* c, const v1::RequestPickupRequest* q,
                                         v1::RequestPickupReply* r) {
  return Admitted(*c, "RequestPickup", [&] { return HandleRequestPickup(core_, *q, r); });
}
grpc::Status AdminService::Shutdown(grpc::ServerContext* c, const v1::ShutdownRequest* q,
                                    v1::ShutdownReply* r) {
  return Admitted(*c, "Shutdown", [&] { return HandleShutdown(core_, *q, r); });
}
grpc::Status AdminService::Pause(grpc::ServerContext* c, const v1::PauseRequest* q,
                                 v1::PauseReply* r) {
  return Admitted(*c, "Pause", [&] { return HandlePause(core_, *q, r); });
}
grpc::Status AdminService::Resume(grpc::ServerContext* c, const v1::ResumeRequest* q,
                                  v1::ResumeReply* r) {
  return Admitted(*c, "Resume", [&] { return HandleResume(core_, *q, r); });
}
grpc::Status AdminService::BlockVertex(grpc::ServerContext* c, const v1::BlockVertexRequest* q,
                                       v1::BlockVertexReply* r) {
  return Admitted(*c, "BlockVertex", [&] { return HandleBlockVertex(core_, *q, r); });
}
grpc::Status AdminService::UnblockVertex(grpc::ServerContext* c, const v1::UnblockVertexRequest* q,
                                         v1::UnblockVertexReply* r) {
  return Admitted(*c, "UnblockVertex", [&] { return HandleUnblockVertex(core_, *q, r); });
}
grpc::Status AdminService::ForceRelease(grpc::ServerContext* c, const v1::ForceReleaseRequest* q,
                                        v1::ForceReleaseReply* r) {
  return Admitted(*c, "ForceRelease", [&] { return HandleForceRelease(core_, *q, r); });
}
grpc::Status AdminService::TakeOverCar(grpc::ServerContext* c, const v1::TakeOverCarRequest* q,
                                       v1::TakeOverCarReply* r) {
  return Admitted(*c, "TakeOverCar", [&] { return HandleTakeOverCar(core_, *q, r); });
}
grpc::Status AdminService::GetStats(grpc::ServerContext* c, const v1::GetStatsRequest* q,
                                    v1::GetStatsReply* r) {
  return Admitted(*c, "GetStats", [&] { return HandleGetStats(core_, *q, r); });
}
grpc::Status AdminService::VerifyAudit(grpc::ServerContext* c, const v1::VerifyAuditRequest* q,
                                       v1::VerifyAuditReply* r) {
  return Admitted(*c, "VerifyAudit", [&] { return HandleVerifyAudit(core_, *q, r); });
}
grpc::Status AdminService::ResyncCar(grpc::ServerContext* c, const v1::ResyncCarRequest* q,
                                     v1::ResyncCarReply* r) {
  return Admitted(*c, "ResyncCar", [&] { return HandleResyncCar(core_, *q, r); });
}
grpc::Status AdminService::QueryAudit(grpc::ServerContext* c, const v1::QueryAuditRequest* q,
                                      grpc::ServerWriter<v1::AuditEvent>* w) {
  return Admitted(*c, "QueryAudit", [&] { return HandleQueryAudit(core_, c, *q, w); });
}
grpc::Status AdminService::WatchEvents(grpc::ServerContext* c, const v1::WatchEventsRequest* q,
                                       grpc::ServerWriter<v1::Event>* w) {
  return Admitted(*c, "WatchEvents", [&] { return HandleWatchEvents(core_, c, *q, w); });
}

}  // namespace valet::rpc
