// The handlers of valet.v1.Fleet, one function per RPC, shared state in
// RpcCore. FleetService (fleet_service.h) only forwards to these.
#ifndef VALET_SERVER_RPC_FLEET_HANDLERS_H_
#define VALET_SERVER_RPC_FLEET_HANDLERS_H_

#include <grpcpp/grpcpp.h>

#include <functional>
#include <optional>
#include <string>

#include "server/rpc/drive_outbox.h"
#include "server/rpc/rpc_core.h"
#include "valet/v1/fleet.grpc.pb.h"

namespace valet::rpc {

// drive_handler.cc: the reactor of one Drive stream (gRPC's callback API).
// `certified_car`: with mTLS, the car the peer's certificate names (see
// access_policy.h); the hello must be for that car. nullopt: no check.
grpc::ServerBidiReactor<v1::CarReport, v1::ServerCommand>* StartDrive(
    RpcCore& core, grpc::CallbackServerContext* context, std::optional<std::string> certified_car);
// reserve_handler.cc: the reactor of one ReservePath call. `admit` runs
// first, on the CallWorkers; a refusal ends the call with its status.
grpc::ServerUnaryReactor* StartReservePath(RpcCore& core, grpc::CallbackServerContext* context,
                                           const v1::ReservePathRequest* request,
                                           v1::ReservePathReply* reply,
                                           std::function<grpc::Status()> admit);
// vertex_report_handlers.cc. Neither waits for the ledger: `done` runs on
// the ledger's writer thread once the commit has landed (or on the calling
// thread, when there is nothing to commit), so it must be quick and must
// not call the ledger's blocking forms (Ledger::Reserve's async form).
// A departure (Drive's `departed`, Fleet.ReleaseVertex): the ledger frees
// the vertex and the parking manager hears of it. A car handed over to its
// user that leaves the pick-up vertex is driven away: the ledger would
// refuse to free a car's last vertex, so the manager's Leave ends its holds.
void ReportDeparture(RpcCore& core, const CarSession& session, VertexId vertex,
                     std::function<void(Status)> done);
// An arrival (Drive's `arrived`, Fleet.ReportArrival): the car occupies
// `vertex`; `done`'s bool says whether that completed its grant.
void ReportArrival(RpcCore& core, const CarSession& session, VertexId vertex,
                   std::function<void(Result<bool>)> done);
// The unary calls' reactors; `admitted` is the access check's verdict.
grpc::ServerUnaryReactor* StartReleaseVertex(RpcCore& core, grpc::CallbackServerContext* context,
                                             const v1::ReleaseVertexRequest* request,
                                             grpc::Status admitted);
grpc::ServerUnaryReactor* StartReportArrival(RpcCore& core, grpc::CallbackServerContext* context,
                                             const v1::ReportArrivalRequest* request,
                                             v1::ReportArrivalReply* reply,
                                             grpc::Status admitted);
// map_handler.cc
grpc::Status HandleGetMap(RpcCore& core, const v1::GetMapRequest& request, v1::GetMapReply* reply);

}  // namespace valet::rpc

#endif  // VALET_SERVER_RPC_FLEET_HANDLERS_H_
