// The handlers of valet.v1.Admin, one function per RPC, grouped in files by
// what they touch: queries (admin_query_handlers.cc), dispatch and fleet-wide
// commands (admin_dispatch_handlers.cc), vertex overrides
// (admin_vertex_handlers.cc), the audit log and live events
// (admin_audit_handlers.cc), the audit log's check (admin_verify_handler.cc).
// AdminService only forwards to these.
#ifndef VALET_SERVER_RPC_ADMIN_HANDLERS_H_
#define VALET_SERVER_RPC_ADMIN_HANDLERS_H_

#include <grpcpp/grpcpp.h>
#include <grpcpp/support/sync_stream.h>

#include "server/rpc/rpc_core.h"
#include "valet/v1/admin.grpc.pb.h"

namespace valet::rpc {

grpc::Status HandleGetLot(RpcCore& core, const v1::GetLotRequest& request, v1::GetLotReply* reply);
grpc::Status HandleListVertices(RpcCore& core, const v1::ListVerticesRequest& request,
                                v1::ListVerticesReply* reply);
grpc::Status HandleListCars(RpcCore& core, const v1::ListCarsRequest& request,
                            v1::ListCarsReply* reply);
grpc::Status HandleListGrants(RpcCore& core, const v1::ListGrantsRequest& request,
                              v1::ListGrantsReply* reply);
grpc::Status HandleGetStats(RpcCore& core, const v1::GetStatsRequest& request,
                            v1::GetStatsReply* reply);

grpc::Status HandleSendCar(RpcCore& core, const v1::SendCarRequest& request,
                           v1::SendCarReply* reply);
grpc::Status HandleDropOff(RpcCore& core, const v1::DropOffRequest& request,
                           v1::DropOffReply* reply);
grpc::Status HandleRequestPickup(RpcCore& core, const v1::RequestPickupRequest& request,
                                 v1::RequestPickupReply* reply);
grpc::Status HandleShutdown(RpcCore& core, const v1::ShutdownRequest& request,
                            v1::ShutdownReply* reply);
grpc::Status HandlePause(RpcCore& core, const v1::PauseRequest& request, v1::PauseReply* reply);
grpc::Status HandleResume(RpcCore& core, const v1::ResumeRequest& request,
                          v1::ResumeReply* reply);

grpc::Status HandleBlockVertex(RpcCore& core, const v1::BlockVertexRequest& request,
                               v1::BlockVertexReply* reply);
grpc::Status HandleUnblockVertex(RpcCore& core, const v1::UnblockVertexRequest& request,
                                 v1::UnblockVertexReply* reply);
grpc::Status HandleForceRelease(RpcCore& core, const v1::ForceReleaseRequest& request,
                                v1::ForceReleaseReply* reply);
// admin_takeover_handler.cc
grpc::Status HandleTakeOverCar(RpcCore& core, const v1::TakeOverCarRequest& request,
                               v1::TakeOverCarReply* reply);

// admin_resync_handler.cc
grpc::Status HandleResyncCar(RpcCore& core, const v1::ResyncCarRequest& request,
                             v1::ResyncCarReply* reply);

grpc::Status HandleQueryAudit(RpcCore& core, grpc::ServerContext* context,
                              const v1::QueryAuditRequest& request,
                              grpc::ServerWriter<v1::AuditEvent>* writer);
grpc::Status HandleWatchEvents(RpcCore& core, grpc::ServerContext* context,
                               const v1::WatchEventsRequest& request,
                               grpc::ServerWriter<v1::Event>* writer);
// admin_verify_handler.cc
grpc::Status HandleVerifyAudit(RpcCore& core, const v1::VerifyAuditRequest& request,
                               v1::VerifyAuditReply* reply);

}  // namespace valet::rpc

#endif  // VALET_SERVER_RPC_ADMIN_HANDLERS_H_
