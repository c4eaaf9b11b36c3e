// Fleet.ReleaseVertex and Fleet.ReportArrival: the unary forms of Drive's
// departed and arrived reports, checked against the caller's session. Like
// Drive's, they reach the parking manager once the ledger has applied them.
//
// No thread waits for the ledger's commit: the checks run on gRPC's thread
// (they only look things up), and the rest, which only touches the session
// registry, posts to the parking manager and ends the call, runs on the
// ledger's writer thread once the commit lands. With a thread held per
// report, the threads bounded how many reports one commit could carry; a
// hop to the CallWorkers per answer cost the writer more than the commit
// (issue 15, bench/README.md).
#include <memory>
#include <optional>

#include "server/rpc/convert.h"
#include "server/rpc/fleet_handlers.h"

namespace valet::rpc {

void ReportDeparture(RpcCore& core, const CarSession& session, VertexId vertex,
                     std::function<void(Status)> done) {
  const auto latest = core.sessions().FindCar(session.car_id);
  const bool driven_away = latest && latest->session_id == session.session_id &&
                           latest->handed_over && latest->vertex == vertex;
  if (driven_away) {
    core.ToManager([car = session.car_id, vertex](ParkingManager& m) { m.OnDeparted(car, vertex); });
    return done(Status::Ok());
  }
  core.ledger().Release(
      session.car_id, session.epoch, vertex,
      [&core, car = session.car_id, vertex, done = std::move(done)](const Status& released) {
        if (released.ok()) {
          core.ToManager([car, vertex](ParkingManager& m) { m.OnDeparted(car, vertex); });
        }
        done(released);
      });
}

void ReportArrival(RpcCore& core, const CarSession& session, VertexId vertex,
                   std::function<void(Result<bool>)> done) {
  core.ledger().Arrive(
      session.car_id, session.epoch, vertex,
      [&core, session, vertex, done = std::move(done)](const Result<bool>& arrived) {
        if (arrived.ok()) {
          core.sessions().Touch(session.session_id, [&](CarSession& s) {
            s.vertex = vertex;
            s.resync_told.reset();  // it drives again: it took the last resync
          });
          core.ToManager(
              [car = session.car_id, vertex](ParkingManager& m) { m.OnArrived(car, vertex); });
        }
        done(arrived);
      });
}

namespace {

// A unary report's admission: the caller's session, or nullopt with the
// call already ended with why not.
std::optional<CarSession> Admit(RpcCore& core, grpc::ServerUnaryReactor* reactor,
                                const grpc::Status& admitted, const std::string& session_id,
                                std::int64_t epoch) {
  if (!admitted.ok()) {
    reactor->Finish(admitted);
    return std::nullopt;
  }
  auto session = core.sessions().Resolve(session_id, epoch);
  if (!session.ok()) {
    reactor->Finish(ToGrpc(session.status()));
    return std::nullopt;
  }
  return *std::move(session);
}

}  // namespace

grpc::ServerUnaryReactor* StartReleaseVertex(RpcCore& core, grpc::CallbackServerContext* context,
                                             const v1::ReleaseVertexRequest* request,
                                             grpc::Status admitted) {
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  const auto session = Admit(core, reactor, admitted, request->session_id(), request->epoch());
  if (!session) return reactor;
  core.sessions().Touch(session->session_id);
  auto scope = std::make_shared<RpcCore::CallScope>(core);  // a drain waits for the call
  ReportDeparture(core, *session, request->vertex_id(), [reactor, scope](const Status& departed) {
    reactor->Finish(ToGrpc(departed));
  });
  return reactor;
}

grpc::ServerUnaryReactor* StartReportArrival(RpcCore& core, grpc::CallbackServerContext* context,
                                             const v1::ReportArrivalRequest* request,
                                             v1::ReportArrivalReply* reply,
                                             grpc::Status admitted) {
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  const auto session = Admit(core, reactor, admitted, request->session_id(), request->epoch());
  if (!session) return reactor;
  auto scope = std::make_shared<RpcCore::CallScope>(core);  // a drain waits for the call
  ReportArrival(core, *session, request->vertex_id(),
                [reactor, reply, scope](const Result<bool>& arrived) {
                  if (!arrived.ok()) return reactor->Finish(ToGrpc(arrived.status()));
                  reply->set_grant_done(*arrived);
                  reactor->Finish(grpc::Status::OK);
                });
  return reactor;
}

}  // namespace valet::rpc
