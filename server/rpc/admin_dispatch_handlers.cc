// Admin commands to cars: dispatch (SendCar), the lot's ordered shutdown,
// pause and resume. Commands travel on each car's Drive stream; every one is
// audited with the operator's reason.
#include <spdlog/spdlog.h>

#include "server/rpc/admin_handlers.h"
#include "server/rpc/car_planning.h"
#include "server/rpc/convert.h"

namespace valet::rpc {
namespace {

v1::ServerCommand NavigateCommand(const Grant& grant, const std::string& reason) {
  v1::ServerCommand cmd;
  ToProto(grant, cmd.mutable_navigate()->mutable_grant());
  cmd.mutable_navigate()->set_reason(reason);
  return cmd;
}

// The connected session of a car the ledger knows, or why it has none.
Result<CarSession> ConnectedCar(RpcCore& core, const std::string& car_id) {
  if (car_id.empty()) return Status::InvalidArgument("car_id is empty");
  bool known = false;
  for (const CarRecord& c : core.ledger().Snapshot().cars) known = known || c.car_id == car_id;
  if (!known) return Status::NotFound("unknown car '" + car_id + "'; see ListCars");
  auto session = core.sessions().FindCar(car_id);
  if (!session || !session->sink || session->lost) {
    return Status::FailedPrecondition(car_id + " is not connected (no open Fleet.Drive stream); "
                                               "it cannot be told anything until it reconnects");
  }
  return *session;
}

// Pause and Resume: one car, or every connected car when car_id is empty.
Result<std::vector<std::string>> TellCars(RpcCore& core, const std::string& car_id,
                                          const std::string& reason, const std::string& kind,
                                          const v1::ServerCommand& cmd, bool paused) {
  VALET_RETURN_IF_ERROR(core.CheckText("reason", reason, true));
  std::vector<std::string> cars;
  if (car_id.empty()) {
    for (const auto& [id, sink] : core.sessions().Sinks()) cars.push_back(id);
  } else {
    auto session = ConnectedCar(core, car_id);
    if (!session.ok()) return session.status();
    cars.push_back(car_id);
  }
  VALET_RETURN_IF_ERROR(core.ledger().Record(
      kind, car_id.empty() ? std::nullopt : std::optional(car_id), std::nullopt,
      "reason=" + reason + " cars=" + std::to_string(cars.size())));
  std::vector<std::string> told;
  for (const std::string& id : cars) {
    core.sessions().Update(id, [&](CarSession& s) { s.paused = paused; });
    if (core.sessions().Push(id, cmd)) told.push_back(id);
  }
  return told;
}

}  // namespace

grpc::Status HandleSendCar(RpcCore& core, const v1::SendCarRequest& request,
                           v1::SendCarReply* reply) {
  if (Status bad = core.CheckText("reason", request.reason(), false); !bad.ok()) return ToGrpc(bad);
  auto session = ConnectedCar(core, request.car_id());
  if (!session.ok()) return ToGrpc(session.status());
  if (Status accepting = core.AcceptingWork(); !accepting.ok()) return ToGrpc(accepting);
  const LedgerSnapshot snap = core.ledger().Snapshot();
  auto from = StandingVertex(snap, session->car_id, session->vertex);
  if (!from.ok()) return ToGrpc(from.status());
  auto path = PlanForCar(core.lot(), snap, session->car_id, *from, request.target_vertex_id());
  if (!path.ok()) return ToGrpc(path.status());
  auto outcome =
      core.ledger().Reserve(ReserveRequest{session->car_id, session->epoch, *path, true});
  if (!outcome.ok()) return ToGrpc(outcome.status());
  const std::string why = "operator SendCar to " + std::to_string(request.target_vertex_id()) +
                          (request.reason().empty() ? "" : ": " + request.reason());
  reply->set_request_id(outcome->request_id);
  if (outcome->kind == ReserveOutcome::Kind::kGranted) {
    ToProto(outcome->grant, reply->mutable_grant());
    core.sessions().Push(session->car_id, NavigateCommand(outcome->grant, why));
    return grpc::Status::OK;
  }
  reply->set_waiting(true);
  for (const Conflict& c : outcome->conflicts) ToProto(c, reply->add_waiting_for());
  // Runs on the ledger's writer thread when granted: only queue the command.
  SessionRegistry* sessions = &core.sessions();
  const std::string car = session->car_id;
  core.board().WhenGranted(outcome->request_id, [sessions, car, why](const Grant& grant) {
    if (!sessions->Push(car, NavigateCommand(grant, why))) {
      spdlog::warn("event=navigate_undelivered car={} grant={} why=\"not connected; the car "
                   "gets the grant in its next welcome\"", car, grant.grant_id);
    }
  });
  return grpc::Status::OK;
}

grpc::Status HandleDropOff(RpcCore& /*core*/, const v1::DropOffRequest& /*request*/,
                           v1::DropOffReply* /*reply*/) {
  return {grpc::StatusCode::UNIMPLEMENTED,
          "DropOff needs the parking manager (issue 6), which is not built yet; move the car "
          "with SendCar meanwhile"};
}

grpc::Status HandleRequestPickup(RpcCore& /*core*/, const v1::RequestPickupRequest& /*request*/,
                                 v1::RequestPickupReply* /*reply*/) {
  return {grpc::StatusCode::UNIMPLEMENTED,
          "RequestPickup needs the parking manager (issue 6), which is not built yet; send the "
          "car to a pickup vertex with SendCar meanwhile"};
}

grpc::Status HandleShutdown(RpcCore& core, const v1::ShutdownRequest& request,
                            v1::ShutdownReply* reply) {
  if (Status bad = core.CheckText("reason", request.reason(), true); !bad.ok()) return ToGrpc(bad);
  if (!core.ShutDownLot(request.reason())) {
    return {grpc::StatusCode::FAILED_PRECONDITION, "the lot is already shut down"};
  }
  spdlog::warn("event=lot_shutdown reason=\"{}\"", request.reason());
  if (Status s = core.ledger().Record("shutdown", std::nullopt, std::nullopt,
                                      "reason=" + request.reason());
      !s.ok()) {
    return ToGrpc(s);
  }
  // No new grants: give up every waiting request (their waiting calls wake
  // up and answer FAILED_PRECONDITION).
  const LedgerSnapshot snap = core.ledger().Snapshot();
  int withdrawn = 0;
  for (const RequestRecord& r : snap.waiting) {
    for (const CarRecord& c : snap.cars) {
      if (c.car_id != r.car_id) continue;
      core.board().Forget(r.request_id);
      if (core.ledger().Withdraw(c.car_id, c.epoch, r.request_id, "lot shutdown").ok()) ++withdrawn;
    }
  }
  // Cars in motion stop at their next vertex; then every car shuts down.
  v1::ServerCommand stop;
  stop.mutable_stop_at_next_vertex()->set_reason("lot shutdown: " + request.reason());
  v1::ServerCommand off;
  off.mutable_shutdown()->set_reason("lot shutdown: " + request.reason());
  int told = 0;
  for (const auto& [car, sink] : core.sessions().Sinks()) {
    bool driving = false;
    for (const GrantRecord& g : snap.active_grants) driving = driving || g.car_id == car;
    if (driving) sink->Push(stop);
    told += sink->Push(off) ? 1 : 0;
  }
  reply->set_cars_told(told);
  reply->set_requests_withdrawn(withdrawn);
  return grpc::Status::OK;
}

grpc::Status HandlePause(RpcCore& core, const v1::PauseRequest& request, v1::PauseReply* reply) {
  v1::ServerCommand cmd;
  cmd.mutable_pause()->set_reason(request.reason());
  auto told = TellCars(core, request.car_id(), request.reason(), "pause", cmd, true);
  if (!told.ok()) return ToGrpc(told.status());
  for (const std::string& car : *told) reply->add_cars(car);
  return grpc::Status::OK;
}

grpc::Status HandleResume(RpcCore& core, const v1::ResumeRequest& request,
                          v1::ResumeReply* reply) {
  v1::ServerCommand cmd;
  cmd.mutable_resume()->set_reason(request.reason());
  auto told = TellCars(core, request.car_id(), request.reason(), "resume", cmd, false);
  if (!told.ok()) return ToGrpc(told.status());
  for (const std::string& car : *told) reply->add_cars(car);
  return grpc::Status::OK;
}

}  // namespace valet::rpc
