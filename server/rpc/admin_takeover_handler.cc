// Admin.TakeOverCar: an operator decides which process is the car. The
// car's current session is ended and its process fenced off for good
// (SessionRegistry::TakeOver), then the ledger puts the car's position in
// doubt (rules.h, P5): whatever it held stays held, quarantined, until the
// next hello resyncs it and an operator confirms the rest.
#include <spdlog/spdlog.h>

#include "common/caller_text.h"
#include "server/rpc/admin_handlers.h"
#include "server/rpc/convert.h"

namespace valet::rpc {

grpc::Status HandleTakeOverCar(RpcCore& core, const v1::TakeOverCarRequest& request,
                               v1::TakeOverCarReply* reply) {
  const std::string& car = request.car_id();
  if (Status bad = CheckCarId("car_id", car); !bad.ok()) return ToGrpc(bad);
  if (Status bad = core.CheckText("reason", request.reason(), true); !bad.ok()) return ToGrpc(bad);
  std::vector<VertexId> holds;
  {
    auto read = core.ledger().ReadSnapshot(SnapshotDetail::kRecords);
    if (!read.ok()) return ToGrpc(read.status());
    const LedgerSnapshot& snap = *read;
    const CarRecord* known = nullptr;
    for (const CarRecord& c : snap.cars) {
      if (c.car_id == car) known = &c;
    }
    if (known == nullptr) return ToGrpc(Status::NotFound("unknown car '" + car + "'"));
    if (!known->active) return ToGrpc(Status::FailedPrecondition(car + " has left the lot"));
    for (const HoldRecord& h : snap.holds) {
      if (h.holder == car) holds.push_back(h.vertex_id);
    }
  }
  // No hello of the car is decided while its session is taken away.
  std::unique_lock hello_lock = core.sessions().LockHello(car);
  const std::optional<CarSession> ended =
      core.sessions().TakeOver(car, "taken over by an operator: " + request.reason());
  if (ended && ended->sink) ended->sink->Cancel();
  const std::string session = ended ? ended->session_id : std::string();
  const std::int32_t robot = ended ? ended->robot_id : -1;
  Status audited = core.ledger().Record(AuditKind::kTakeover, car, std::nullopt,
                                        "reason=" + request.reason() +
                                            " session=" + (session.empty() ? "none" : session) +
                                            " robot=" + std::to_string(robot));
  if (!audited.ok()) return ToGrpc(audited);
  Status doubted = core.ledger().MarkInDoubt(car, "takeover");
  if (!doubted.ok()) return ToGrpc(doubted);
  hello_lock.unlock();
  spdlog::warn("event=takeover car={} session={} robot={} reason=\"{}\"", car, session, robot,
               request.reason());
  core.PublishCarEvent(car, "taken_over", "session=" + session + " robot=" + std::to_string(robot));
  if (ended) {
    core.ToManager([car, epoch = ended->epoch](ParkingManager& m) {
      m.OnSessionEnded(car, epoch, "taken over by an operator");
    });
  }
  reply->set_ended_session_id(session);
  reply->set_robot_id(robot);
  for (VertexId v : holds) reply->add_in_doubt(v);
  return grpc::Status::OK;
}

}  // namespace valet::rpc
