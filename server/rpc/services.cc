#include "server/rpc/services.h"

#include <chrono>

#include "server/rpc/admin_handlers.h"
#include "server/rpc/fleet_handlers.h"

namespace valet::rpc {

grpc::Status FleetService::AdmitSession(const grpc::ServerContext& context,
                                        const std::string& session_id, std::int64_t epoch) const {
  if (!access_.mtls()) return grpc::Status::OK;
  // A session id names its car for good (SessionRegistry never moves one to
  // another car), so checking it here cannot race with the handler.
  auto session = core_.sessions().Resolve(session_id, epoch);
  if (!session.ok()) return grpc::Status::OK;
  return access_.AdmitCar(context, session->car_id);
}

grpc::Status FleetService::Drive(grpc::ServerContext* context, DriveStream* stream) {
  RpcCore::CallScope call(core_);
  // The car id arrives in the hello: HandleDrive checks it against this.
  return HandleDrive(core_, context, stream, access_.CertifiedCar(*context));
}
grpc::Status FleetService::ReservePath(grpc::ServerContext* context,
                                       const v1::ReservePathRequest* request,
                                       v1::ReservePathReply* reply) {
  RpcCore::CallScope call(core_);
  const auto start = std::chrono::steady_clock::now();
  grpc::Status status = AdmitSession(*context, request->session_id(), request->epoch());
  if (status.ok()) status = HandleReservePath(core_, context, *request, reply);
  if (metrics::ServerMetrics* m = core_.metrics()) {
    if (status.ok()) {
      m->ObserveGrant(std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
                          .count());
    } else {
      m->CountReserveRefused(status.error_code());
    }
  }
  return status;
}
grpc::Status FleetService::ReleaseVertex(grpc::ServerContext* context,
                                         const v1::ReleaseVertexRequest* request,
                                         v1::ReleaseVertexReply* reply) {
  RpcCore::CallScope call(core_);
  grpc::Status admitted = AdmitSession(*context, request->session_id(), request->epoch());
  if (!admitted.ok()) return admitted;
  return HandleReleaseVertex(core_, *request, reply);
}
grpc::Status FleetService::ReportArrival(grpc::ServerContext* context,
                                         const v1::ReportArrivalRequest* request,
                                         v1::ReportArrivalReply* reply) {
  RpcCore::CallScope call(core_);
  grpc::Status admitted = AdmitSession(*context, request->session_id(), request->epoch());
  if (!admitted.ok()) return admitted;
  return HandleReportArrival(core_, *request, reply);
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
grpc::Status AdminService::GetLot(grpc::ServerContext* c, const v1::GetLotRequest* q,
                                  v1::GetLotReply* r) {
  RpcCore::CallScope call(core_);
  grpc::Status denied = access_.AdmitOperator(*c, "GetLot");
  if (!denied.ok()) return denied;
  return HandleGetLot(core_, *q, r);
}
grpc::Status AdminService::ListVertices(grpc::ServerContext* c, const v1::ListVerticesRequest* q,
                                        v1::ListVerticesReply* r) {
  RpcCore::CallScope call(core_);
  grpc::Status denied = access_.AdmitOperator(*c, "ListVertices");
  if (!denied.ok()) return denied;
  return HandleListVertices(core_, *q, r);
}
grpc::Status AdminService::ListCars(grpc::ServerContext* c, const v1::ListCarsRequest* q,
                                    v1::ListCarsReply* r) {
  RpcCore::CallScope call(core_);
  grpc::Status denied = access_.AdmitOperator(*c, "ListCars");
  if (!denied.ok()) return denied;
  return HandleListCars(core_, *q, r);
}
grpc::Status AdminService::ListGrants(grpc::ServerContext* c, const v1::ListGrantsRequest* q,
                                      v1::ListGrantsReply* r) {
  RpcCore::CallScope call(core_);
  grpc::Status denied = access_.AdmitOperator(*c, "ListGrants");
  if (!denied.ok()) return denied;
  return HandleListGrants(core_, *q, r);
}
grpc::Status AdminService::SendCar(grpc::ServerContext* c, const v1::SendCarRequest* q,
                                   v1::SendCarReply* r) {
  RpcCore::CallScope call(core_);
  grpc::Status denied = access_.AdmitOperator(*c, "SendCar");
  if (!denied.ok()) return denied;
  return HandleSendCar(core_, *q, r);
}
grpc::Status AdminService::DropOff(grpc::ServerContext* c, const v1::DropOffRequest* q,
                                   v1::DropOffReply* r) {
  RpcCore::CallScope call(core_);
  grpc::Status denied = access_.AdmitOperator(*c, "DropOff");
  if (!denied.ok()) return denied;
  return HandleDropOff(core_, *q, r);
}
grpc::Status AdminService::RequestPickup(grpc::ServerContext* c, const v1::RequestPickupRequest* q,
                                         v1::RequestPickupReply* r) {
  RpcCore::CallScope call(core_);
  grpc::Status denied = access_.AdmitOperator(*c, "RequestPickup");
  if (!denied.ok()) return denied;
  return HandleRequestPickup(core_, *q, r);
}
grpc::Status AdminService::Shutdown(grpc::ServerContext* c, const v1::ShutdownRequest* q,
                                    v1::ShutdownReply* r) {
  RpcCore::CallScope call(core_);
  grpc::Status denied = access_.AdmitOperator(*c, "Shutdown");
  if (!denied.ok()) return denied;
  return HandleShutdown(core_, *q, r);
}
grpc::Status AdminService::Pause(grpc::ServerContext* c, const v1::PauseRequest* q,
                                 v1::PauseReply* r) {
  RpcCore::CallScope call(core_);
  grpc::Status denied = access_.AdmitOperator(*c, "Pause");
  if (!denied.ok()) return denied;
  return HandlePause(core_, *q, r);
}
grpc::Status AdminService::Resume(grpc::ServerContext* c, const v1::ResumeRequest* q,
                                  v1::ResumeReply* r) {
  RpcCore::CallScope call(core_);
  grpc::Status denied = access_.AdmitOperator(*c, "Resume");
  if (!denied.ok()) return denied;
  return HandleResume(core_, *q, r);
}
grpc::Status AdminService::BlockVertex(grpc::ServerContext* c, const v1::BlockVertexRequest* q,
                                       v1::BlockVertexReply* r) {
  RpcCore::CallScope call(core_);
  grpc::Status denied = access_.AdmitOperator(*c, "BlockVertex");
  if (!denied.ok()) return denied;
  return HandleBlockVertex(core_, *q, r);
}
grpc::Status AdminService::UnblockVertex(grpc::ServerContext* c, const v1::UnblockVertexRequest* q,
                                         v1::UnblockVertexReply* r) {
  RpcCore::CallScope call(core_);
  grpc::Status denied = access_.AdmitOperator(*c, "UnblockVertex");
  if (!denied.ok()) return denied;
  return HandleUnblockVertex(core_, *q, r);
}
grpc::Status AdminService::ForceRelease(grpc::ServerContext* c, const v1::ForceReleaseRequest* q,
                                        v1::ForceReleaseReply* r) {
  RpcCore::CallScope call(core_);
  grpc::Status denied = access_.AdmitOperator(*c, "ForceRelease");
  if (!denied.ok()) return denied;
  return HandleForceRelease(core_, *q, r);
}
grpc::Status AdminService::TakeOverCar(grpc::ServerContext* c, const v1::TakeOverCarRequest* q,
                                       v1::TakeOverCarReply* r) {
  RpcCore::CallScope call(core_);
  grpc::Status denied = access_.AdmitOperator(*c, "TakeOverCar");
  if (!denied.ok()) return denied;
  return HandleTakeOverCar(core_, *q, r);
}
grpc::Status AdminService::GetStats(grpc::ServerContext* c, const v1::GetStatsRequest* q,
                                    v1::GetStatsReply* r) {
  RpcCore::CallScope call(core_);
  grpc::Status denied = access_.AdmitOperator(*c, "GetStats");
  if (!denied.ok()) return denied;
  return HandleGetStats(core_, *q, r);
}
grpc::Status AdminService::VerifyAudit(grpc::ServerContext* c, const v1::VerifyAuditRequest* q,
                                       v1::VerifyAuditReply* r) {
  RpcCore::CallScope call(core_);
  grpc::Status denied = access_.AdmitOperator(*c, "VerifyAudit");
  if (!denied.ok()) return denied;
  return HandleVerifyAudit(core_, *q, r);
}
grpc::Status AdminService::ResyncCar(grpc::ServerContext* c, const v1::ResyncCarRequest* q,
                                     v1::ResyncCarReply* r) {
  RpcCore::CallScope call(core_);
  grpc::Status denied = access_.AdmitOperator(*c, "ResyncCar");
  if (!denied.ok()) return denied;
  return HandleResyncCar(core_, *q, r);
}
grpc::Status AdminService::QueryAudit(grpc::ServerContext* c, const v1::QueryAuditRequest* q,
                                      grpc::ServerWriter<v1::AuditEvent>* w) {
  RpcCore::CallScope call(core_);
  grpc::Status denied = access_.AdmitOperator(*c, "QueryAudit");
  if (!denied.ok()) return denied;
  return HandleQueryAudit(core_, c, *q, w);
}
grpc::Status AdminService::WatchEvents(grpc::ServerContext* c, const v1::WatchEventsRequest* q,
                                       grpc::ServerWriter<v1::Event>* w) {
  RpcCore::CallScope call(core_);
  grpc::Status denied = access_.AdmitOperator(*c, "WatchEvents");
  if (!denied.ok()) return denied;
  return HandleWatchEvents(core_, c, *q, w);
}

}  // namespace valet::rpc
