// The generated service bases, each method forwarding to its handler. The
// one thing decided here is access (access_policy.h), once per method:
// Fleet calls are checked against the car's certificate, Admin calls
// against the operator tokens. Everything else is in fleet_handlers.h and
// admin_handlers.h.
#ifndef VALET_SERVER_RPC_SERVICES_H_
#define VALET_SERVER_RPC_SERVICES_H_

#include <string_view>

#include "server/rpc/access_policy.h"
#include "server/rpc/rpc_core.h"
#include "valet/v1/admin.grpc.pb.h"
#include "valet/v1/fleet.grpc.pb.h"

namespace valet::rpc {

// Drive, ReservePath and the arrival and departure reports are on gRPC's
// callback API: no thread is any car's, and none waits for a commit.
// GetMap, which only reads, stays synchronous.
using FleetServiceBase = v1::Fleet::WithCallbackMethod_Drive<
    v1::Fleet::WithCallbackMethod_ReservePath<v1::Fleet::WithCallbackMethod_ReleaseVertex<
        v1::Fleet::WithCallbackMethod_ReportArrival<v1::Fleet::Service>>>>;

class FleetService final : public FleetServiceBase {
 public:
  // `access` must outlive the service.
  FleetService(RpcCore& core, const AccessPolicy& access) : core_(core), access_(access) {}
  // The generated synchronous forms, which the callback bases seal.
  using FleetServiceBase::Drive;
  using FleetServiceBase::ReservePath;
  using FleetServiceBase::ReleaseVertex;
  using FleetServiceBase::ReportArrival;
  grpc::ServerBidiReactor<v1::CarReport, v1::ServerCommand>* Drive(
      grpc::CallbackServerContext* context) override;
  grpc::ServerUnaryReactor* ReservePath(grpc::CallbackServerContext* context,
                                        const v1::ReservePathRequest* request,
                                        v1::ReservePathReply* reply) override;
  grpc::ServerUnaryReactor* ReleaseVertex(grpc::CallbackServerContext* context,
                                          const v1::ReleaseVertexRequest* request,
                                          v1::ReleaseVertexReply* reply) override;
  grpc::ServerUnaryReactor* ReportArrival(grpc::CallbackServerContext* context,
                                          const v1::ReportArrivalRequest* request,
                                          v1::ReportArrivalReply* reply) override;
  grpc::Status GetMap(grpc::ServerContext* context, const v1::GetMapRequest* request,
                      v1::GetMapReply* reply) override;

 private:
  // With mTLS: PERMISSION_DENIED unless the session's car is the
  // certificate's. An unknown or stale session passes, for the handler to
  // refuse in its own words.
  grpc::Status AdmitSession(const grpc::ServerContextBase& context, const std::string& session_id,
                            std::int64_t epoch) const;

  RpcCore& core_;
  const AccessPolicy& access_;
};

class AdminService final : public v1::Admin::Service {
 public:
  AdminService(RpcCore& core, const AccessPolicy& access) : core_(core), access_(access) {}
  grpc::Status GetLot(grpc::ServerContext*, const v1::GetLotRequest*, v1::GetLotReply*) override;
  grpc::Status ListVertices(grpc::ServerContext*, const v1::ListVerticesRequest*,
                            v1::ListVerticesReply*) override;
  grpc::Status ListCars(grpc::ServerContext*, const v1::ListCarsRequest*,
                        v1::ListCarsReply*) override;
  grpc::Status ListGrants(grpc::ServerContext*, const v1::ListGrantsRequest*,
                          v1::ListGrantsReply*) override;
  grpc::Status SendCar(grpc::ServerContext*, const v1::SendCarRequest*, v1::SendCarReply*) override;
  grpc::Status DropOff(grpc::ServerContext*, const v1::DropOffRequest*, v1::DropOffReply*) override;
  grpc::Status RequestPickup(grpc::ServerContext*, const v1::RequestPickupRequest*,
                             v1::RequestPickupReply*) override;
  grpc::Status Shutdown(grpc::ServerContext*, const v1::ShutdownRequest*,
                        v1::ShutdownReply*) override;
  grpc::Status Pause(grpc::ServerContext*, const v1::PauseRequest*, v1::PauseReply*) override;
  grpc::Status Resume(grpc::ServerContext*, const v1::ResumeRequest*, v1::ResumeReply*) override;
  grpc::Status BlockVertex(grpc::ServerContext*, const v1::BlockVertexRequest*,
                           v1::BlockVertexReply*) override;
  grpc::Status UnblockVertex(grpc::ServerContext*, const v1::UnblockVertexRequest*,
                             v1::UnblockVertexReply*) override;
  grpc::Status ForceRelease(grpc::ServerContext*, const v1::ForceReleaseRequest*,
                            v1::ForceReleaseReply*) override;
  grpc::Status TakeOverCar(grpc::ServerContext*, const v1::TakeOverCarRequest*,
                           v1::TakeOverCarReply*) override;
  grpc::Status QueryAudit(grpc::ServerContext*, const v1::QueryAuditRequest*,
                          grpc::ServerWriter<v1::AuditEvent>*) override;
  grpc::Status WatchEvents(grpc::ServerContext*, const v1::WatchEventsRequest*,
                           grpc::ServerWriter<v1::Event>*) override;
  grpc::Status GetStats(grpc::ServerContext*, const v1::GetStatsRequest*,
                        v1::GetStatsReply*) override;
  grpc::Status VerifyAudit(grpc::ServerContext*, const v1::VerifyAuditRequest*,
                           v1::VerifyAuditReply*) override;
  grpc::Status ResyncCar(grpc::ServerContext*, const v1::ResyncCarRequest*,
                         v1::ResyncCarReply*) override;

 private:
  // The preamble of every Admin call: counts it as running (RpcCore::CallScope,
  // which a drain waits for), admits the caller as an operator for `rpc`
  // (AccessPolicy::AdmitOperator) and only then runs `handle`, whose status
  // it returns; the refusal otherwise. Defined in services.cc, its only user.
  template <typename Handle>
  grpc::Status Admitted(const grpc::ServerContext& context, std::string_view rpc, Handle handle);

  RpcCore& core_;
  const AccessPolicy& access_;
};

}  // namespace valet::rpc

#endif  // VALET_SERVER_RPC_SERVICES_H_
