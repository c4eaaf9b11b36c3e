#include "server/rpc/dispatch.h"

#include <spdlog/spdlog.h>

#include "server/rpc/car_planning.h"
#include "server/rpc/convert.h"

namespace valet::rpc {
Result<CarSession> ConnectedCar(RpcCore& core, const std::string& car_id) {
  if (car_id.empty()) return Status::InvalidArgument("car_id is empty");
  VALET_ASSIGN_OR_RETURN(const LedgerSnapshot snap,
                         core.ledger().ReadSnapshot(SnapshotDetail::kRecords));
  bool known = false;
  for (const CarRecord& c : snap.cars) known = known || c.car_id == car_id;
  if (!known) return Status::NotFound("unknown car '" + car_id + "'; see ListCars");
  auto session = core.sessions().FindCar(car_id);
  if (!session || !session->sink || session->lost) {
    return Status::FailedPrecondition(car_id + " is not connected (no open Fleet.Drive stream); "
                                               "it cannot be told anything until it reconnects");
  }
  return *session;
}

Result<ReserveOutcome> DispatchCar(RpcCore& core, const std::string& car_id, VertexId target,
                                   const std::string& why) {
  VALET_ASSIGN_OR_RETURN(auto session, ConnectedCar(core, car_id));
  VALET_RETURN_IF_ERROR(core.AcceptingWork());
  VALET_ASSIGN_OR_RETURN(const LedgerSnapshot snap,
                         core.ledger().ReadSnapshot(SnapshotDetail::kRecords));
  VALET_ASSIGN_OR_RETURN(auto from, StandingVertex(snap, session.car_id, session.vertex));
  VALET_ASSIGN_OR_RETURN(auto path, PlanForCar(core.lot(), snap, session.car_id, from, target));
  VALET_ASSIGN_OR_RETURN(auto outcome, core.ledger().Reserve(ReserveRequest{
                                           session.car_id, session.epoch, path, true}));
  if (outcome.kind == ReserveOutcome::Kind::kGranted) {
    core.sessions().Push(session.car_id, NavigateCommand(outcome.grant, why));
    return outcome;
  }
  // Runs on the ledger's writer thread when granted: only queue the command.
  SessionRegistry* sessions = &core.sessions();
  const std::string car = session.car_id;
  core.board().WhenGranted(outcome.request_id, [sessions, car, why](const Grant& grant) {
    if (!sessions->Push(car, NavigateCommand(grant, why))) {
      spdlog::warn("event=navigate_undelivered car={} grant={} why=\"not connected; the car "
                   "gets the grant in its next welcome\"", car, grant.grant_id);
    }
  });
  return outcome;
}

}  // namespace valet::rpc
