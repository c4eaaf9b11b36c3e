#include "server/rpc/services.h"

#include "server/rpc/admin_handlers.h"
#include "server/rpc/fleet_handlers.h"

namespace valet::rpc {

grpc::Status FleetService::Drive(grpc::ServerContext* context, DriveStream* stream) {
  RpcCore::CallScope call(core_);
  return HandleDrive(core_, context, stream);
}
grpc::Status FleetService::ReservePath(grpc::ServerContext* context,
                                       const v1::ReservePathRequest* request,
                                       v1::ReservePathReply* reply) {
  RpcCore::CallScope call(core_);
  return HandleReservePath(core_, context, *request, reply);
}
grpc::Status FleetService::ReleaseVertex(grpc::ServerContext*, const v1::ReleaseVertexRequest* request,
                                         v1::ReleaseVertexReply* reply) {
  RpcCore::CallScope call(core_);
  return HandleReleaseVertex(core_, *request, reply);
}
grpc::Status FleetService::ReportArrival(grpc::ServerContext*, const v1::ReportArrivalRequest* request,
                                         v1::ReportArrivalReply* reply) {
  RpcCore::CallScope call(core_);
  return HandleReportArrival(core_, *request, reply);
}

grpc::Status AdminService::GetLot(grpc::ServerContext*, const v1::GetLotRequest* q,
                                  v1::GetLotReply* r) {
  RpcCore::CallScope call(core_);
  return HandleGetLot(core_, *q, r);
}
grpc::Status AdminService::ListVertices(grpc::ServerContext*, const v1::ListVerticesRequest* q,
                                        v1::ListVerticesReply* r) {
  RpcCore::CallScope call(core_);
  return HandleListVertices(core_, *q, r);
}
grpc::Status AdminService::ListCars(grpc::ServerContext*, const v1::ListCarsRequest* q,
                                    v1::ListCarsReply* r) {
  RpcCore::CallScope call(core_);
  return HandleListCars(core_, *q, r);
}
grpc::Status AdminService::ListGrants(grpc::ServerContext*, const v1::ListGrantsRequest* q,
                                      v1::ListGrantsReply* r) {
  RpcCore::CallScope call(core_);
  return HandleListGrants(core_, *q, r);
}
grpc::Status AdminService::SendCar(grpc::ServerContext*, const v1::SendCarRequest* q,
                                   v1::SendCarReply* r) {
  RpcCore::CallScope call(core_);
  return HandleSendCar(core_, *q, r);
}
grpc::Status AdminService::DropOff(grpc::ServerContext*, const v1::DropOffRequest* q,
                                   v1::DropOffReply* r) {
  RpcCore::CallScope call(core_);
  return HandleDropOff(core_, *q, r);
}
grpc::Status AdminService::RequestPickup(grpc::ServerContext*, const v1::RequestPickupRequest* q,
                                         v1::RequestPickupReply* r) {
  RpcCore::CallScope call(core_);
  return HandleRequestPickup(core_, *q, r);
}
grpc::Status AdminService::Shutdown(grpc::ServerContext*, const v1::ShutdownRequest* q,
                                    v1::ShutdownReply* r) {
  RpcCore::CallScope call(core_);
  return HandleShutdown(core_, *q, r);
}
grpc::Status AdminService::Pause(grpc::ServerContext*, const v1::PauseRequest* q,
                                 v1::PauseReply* r) {
  RpcCore::CallScope call(core_);
  return HandlePause(core_, *q, r);
}
grpc::Status AdminService::Resume(grpc::ServerContext*, const v1::ResumeRequest* q,
                                  v1::ResumeReply* r) {
  RpcCore::CallScope call(core_);
  return HandleResume(core_, *q, r);
}
grpc::Status AdminService::BlockVertex(grpc::ServerContext*, const v1::BlockVertexRequest* q,
                                       v1::BlockVertexReply* r) {
  RpcCore::CallScope call(core_);
  return HandleBlockVertex(core_, *q, r);
}
grpc::Status AdminService::UnblockVertex(grpc::ServerContext*, const v1::UnblockVertexRequest* q,
                                         v1::UnblockVertexReply* r) {
  RpcCore::CallScope call(core_);
  return HandleUnblockVertex(core_, *q, r);
}
grpc::Status AdminService::ForceRelease(grpc::ServerContext*, const v1::ForceReleaseRequest* q,
                                        v1::ForceReleaseReply* r) {
  RpcCore::CallScope call(core_);
  return HandleForceRelease(core_, *q, r);
}
grpc::Status AdminService::QueryAudit(grpc::ServerContext* c, const v1::QueryAuditRequest* q,
                                      grpc::ServerWriter<v1::AuditEvent>* w) {
  RpcCore::CallScope call(core_);
  return HandleQueryAudit(core_, c, *q, w);
}
grpc::Status AdminService::WatchEvents(grpc::ServerContext* c, const v1::WatchEventsRequest* q,
                                       grpc::ServerWriter<v1::Event>* w) {
  RpcCore::CallScope call(core_);
  return HandleWatchEvents(core_, c, *q, w);
}
grpc::Status AdminService::GetStats(grpc::ServerContext*, const v1::GetStatsRequest* q,
                                    v1::GetStatsReply* r) {
  RpcCore::CallScope call(core_);
  return HandleGetStats(core_, *q, r);
}
grpc::Status AdminService::VerifyAudit(grpc::ServerContext*, const v1::VerifyAuditRequest* q,
                                       v1::VerifyAuditReply* r) {
  RpcCore::CallScope call(core_);
  return HandleVerifyAudit(core_, *q, r);
}

}  // namespace valet::rpc
