// Admin commands to cars: dispatch (SendCar), the parking manager's
// drop-off and pick-up, the lot's ordered shutdown, pause and resume.
// Commands travel on each car's Drive stream; every one is audited.
#include <spdlog/spdlog.h>

#include "common/caller_text.h"
#include "server/rpc/admin_handlers.h"
#include "server/rpc/convert.h"
#include "server/rpc/dispatch.h"

namespace valet::rpc {
namespace {

// Pause and Resume: one car, or every connected car when car_id is empty.
Result<std::vector<std::string>> TellCars(RpcCore& core, const std::string& car_id,
                                          const std::string& reason,
                                          const v1::ServerCommand& cmd, bool paused) {
  VALET_RETURN_IF_ERROR(core.CheckText("reason", reason, true));
  if (!car_id.empty()) VALET_RETURN_IF_ERROR(CheckCarId("car_id", car_id));
  std::vector<std::string> cars;
  if (car_id.empty()) {
    for (const auto& [id, sink] : core.sessions().Sinks()) cars.push_back(id);
  } else {
    VALET_RETURN_IF_ERROR(ConnectedCar(core, car_id).status());
    cars.push_back(car_id);
  }
  // With pipelining, the ledger cuts the followers of a paused car (rules.h F6).
  VALET_RETURN_IF_ERROR(core.ledger().Pause(
      cars, car_id.empty() ? std::nullopt : std::optional(car_id), reason, paused));
  std::vector<std::string> told;
  for (const std::string& id : cars) {
    core.sessions().Update(id, [&](CarSession& s) { s.paused = paused; });
    if (core.sessions().Push(id, cmd)) told.push_back(id);
  }
  return told;
}

std::string DecisionName(Phase phase) {
  switch (phase) {
    case Phase::kToCharging: return "charging";
    case Phase::kToParking: return "parking";
    default: return "waiting";
  }
}

}  // namespace

grpc::Status HandleSendCar(RpcCore& core, const v1::SendCarRequest& request,
                           v1::SendCarReply* reply) {
  // An id no car can have is a malformed request, said before any lookup
  // (which would echo it whole as an unknown car).
  if (Status bad = CheckCarId("car_id", request.car_id()); !bad.ok()) return ToGrpc(bad);
  if (Status bad = core.CheckText("reason", request.reason(), false); !bad.ok()) return ToGrpc(bad);
  const std::string why = "operator SendCar to " + std::to_string(request.target_vertex_id()) +
                          (request.reason().empty() ? "" : ": " + request.reason());
  auto outcome = DispatchCar(core, request.car_id(), request.target_vertex_id(), why);
  if (!outcome.ok()) return ToGrpc(outcome.status());
  // The operator has the car now: whatever mission it was on ends.
  core.ToManager([car = request.car_id(), target = request.target_vertex_id()](ParkingManager& m) {
    m.OnOperatorDispatch(car, target);
  });
  reply->set_request_id(outcome->request_id);
  if (outcome->kind == ReserveOutcome::Kind::kGranted) {
    ToProto(outcome->grant, reply->mutable_grant());
    return grpc::Status::OK;
  }
  reply->set_waiting(true);
  for (const Conflict& c : outcome->conflicts) ToProto(c, reply->add_waiting_for());
  return grpc::Status::OK;
}

grpc::Status HandleDropOff(RpcCore& core, const v1::DropOffRequest& request,
                           v1::DropOffReply* reply) {
  if (request.car_id().empty()) {
    return {grpc::StatusCode::INVALID_ARGUMENT, "car_id is empty: name the car left at drop-off"};
  }
  if (Status bad = CheckCarId("car_id", request.car_id()); !bad.ok()) return ToGrpc(bad);
  auto outcome = core.manager().Call<Result<DropOffOutcome>>(
      [car = request.car_id()](ParkingManager& m) { return m.DropOff(car); });
  if (!outcome.ok()) return ToGrpc(outcome.status());
  reply->set_decision(DecisionName(outcome->phase));
  reply->set_target_vertex_id(outcome->target);
  return grpc::Status::OK;
}

grpc::Status HandleRequestPickup(RpcCore& core, const v1::RequestPickupRequest& request,
                                 v1::RequestPickupReply* reply) {
  std::optional<std::string> car;
  if (!request.car_id().empty()) {
    if (Status bad = CheckCarId("car_id", request.car_id()); !bad.ok()) return ToGrpc(bad);
    car = request.car_id();
  }
  auto outcome = core.manager().Call<Result<PickupOutcome>>(
      [car](ParkingManager& m) { return m.RequestPickup(car); });
  if (!outcome.ok()) return ToGrpc(outcome.status());
  reply->set_pickup_id(outcome->pickup_id);
  reply->set_car_id(outcome->car_id.value_or(""));
  reply->set_pickup_vertex_id(outcome->pickup_vertex);
  reply->set_queued(!outcome->car_id.has_value());
  reply->set_position(outcome->position);
  return grpc::Status::OK;
}

grpc::Status HandleShutdown(RpcCore& core, const v1::ShutdownRequest& request,
                            v1::ShutdownReply* reply) {
  if (Status bad = core.CheckText("reason", request.reason(), true); !bad.ok()) return ToGrpc(bad);
  if (core.draining()) return ToGrpc(core.AcceptingWork());
  spdlog::warn("event=lot_shutdown reason=\"{}\"", request.reason());
  auto outcome = core.manager().Call<Result<ShutdownOutcome>>(
      [reason = request.reason()](ParkingManager& m) { return m.Shutdown(reason); });
  if (!outcome.ok()) return ToGrpc(outcome.status());
  reply->set_cars_told(outcome->cars_connected);
  reply->set_requests_withdrawn(outcome->requests_withdrawn);
  for (const std::string& car : outcome->stopping) reply->add_stopping(car);
  // The manager's clock is steady; operators read wall-clock time.
  const auto left = std::chrono::milliseconds(outcome->deadline_ms - ManagerNowMs());
  reply->set_deadline_ms(std::chrono::duration_cast<std::chrono::milliseconds>(
                             (std::chrono::system_clock::now() + left).time_since_epoch())
                             .count());
  return grpc::Status::OK;
}

grpc::Status HandlePause(RpcCore& core, const v1::PauseRequest& request, v1::PauseReply* reply) {
  v1::ServerCommand cmd;
  cmd.mutable_pause()->set_reason(request.reason());
  auto told = TellCars(core, request.car_id(), request.reason(), cmd, true);
  if (!told.ok()) return ToGrpc(told.status());
  for (const std::string& car : *told) reply->add_cars(car);
  return grpc::Status::OK;
}

grpc::Status HandleResume(RpcCore& core, const v1::ResumeRequest& request,
                          v1::ResumeReply* reply) {
  v1::ServerCommand cmd;
  cmd.mutable_resume()->set_reason(request.reason());
  auto told = TellCars(core, request.car_id(), request.reason(), cmd, false);
  if (!told.ok()) return ToGrpc(told.status());
  for (const std::string& car : *told) reply->add_cars(car);
  return grpc::Status::OK;
}

}  // namespace valet::rpc
