// Fleet.ReservePath: plan (target form) or validate (explicit path), reserve
// all or nothing, and for a waiting request block until the ledger grants it
// or the call ends — then withdraw it, so it never lingers (invariant 3).
#include <spdlog/spdlog.h>

#include <algorithm>

#include "server/rpc/car_planning.h"
#include "server/rpc/convert.h"
#include "server/rpc/fleet_handlers.h"

namespace valet::rpc {
namespace {

using std::chrono::steady_clock;
using std::chrono::system_clock;

// When the wait for a grant ends: a little before the call's deadline, so
// that a grant found at the last moment still reaches the caller. A reply
// sent as the client's deadline fires is lost, and its car would hold a
// path it never hears of (rpc race_test saw a lot freeze on one). A fifth
// of the time left, between 20 ms and half a second.
steady_clock::time_point WaitDeadline(const grpc::ServerContext* context) {
  const system_clock::time_point deadline = context->deadline();
  const system_clock::time_point now = system_clock::now();
  // No deadline is "infinite future"; keep the arithmetic from overflowing.
  if (deadline - now > std::chrono::hours(24 * 365)) return steady_clock::time_point::max();
  const auto left = std::chrono::duration_cast<steady_clock::duration>(deadline - now);
  const auto margin = std::clamp<steady_clock::duration>(left / 5, std::chrono::milliseconds(20),
                                                         std::chrono::milliseconds(500));
  return steady_clock::now() + left - std::min(margin, left);
}

Result<std::vector<VertexId>> RequestedPath(RpcCore& core, const CarSession& session,
                                            const v1::ReservePathRequest& request) {
  switch (request.destination_case()) {
    case v1::ReservePathRequest::kPath:
      return std::vector<VertexId>(request.path().vertex_ids().begin(),
                                   request.path().vertex_ids().end());
    case v1::ReservePathRequest::kTargetVertexId: {
      const LedgerSnapshot snap = core.ledger().Snapshot();
      VALET_ASSIGN_OR_RETURN(auto from, StandingVertex(snap, session.car_id, session.vertex));
      return PlanForCar(core.lot(), snap, session.car_id, from, request.target_vertex_id());
    }
    case v1::ReservePathRequest::DESTINATION_NOT_SET:
      break;
  }
  return Status::InvalidArgument("set target_vertex_id (the server plans) or path (explicit)");
}

void Fill(const Grant& grant, RequestId request, bool waited, v1::ReservePathReply* reply) {
  ToProto(grant, reply->mutable_grant());
  reply->set_request_id(request);
  reply->set_waited(waited);
}

// The wait ended without a grant: withdraw, and say why in the caller's terms.
Status GiveUp(RpcCore& core, grpc::ServerContext* context, const CarSession& s,
              const std::vector<VertexId>& path, const ReserveOutcome& waiting,
              steady_clock::time_point until) {
  Status why;
  if (steady_clock::now() >= until) {
    why = Status::DeadlineExceeded("no grant for path " + FormatPath(path) +
                                   " within the call's deadline; it was blocked by " +
                                   DescribeConflicts(waiting.conflicts) +
                                   "; the request was withdrawn: retry with a longer deadline");
  } else if (Status accepting = core.AcceptingWork(); !accepting.ok()) {
    why = accepting;
  } else if (context->IsCancelled()) {
    why = Status::Cancelled("the call was cancelled; the request was withdrawn");
  } else {
    why = Status::Internal("the wait ended without a reason");
  }
  const std::string reason = std::string(CodeName(why.code()));
  Status withdrawn = core.ledger().Withdraw(s.car_id, s.epoch, waiting.request_id, reason);
  if (withdrawn.ok()) {
    spdlog::info("event=wait_given_up car={} request={} why={}", s.car_id, waiting.request_id,
                 reason);
    return why;
  }
  if (withdrawn.code() != Code::kNotFound) return withdrawn;
  // No longer waiting: granted in the same moment, or withdrawn by the
  // server (resync, quarantine, lot shutdown). A car has one request or one
  // grant at a time, so an active grant means this request was granted.
  bool granted = false;
  for (const GrantRecord& g : core.ledger().Snapshot().active_grants) {
    granted = granted || (g.car_id == s.car_id && g.epoch == s.epoch);
  }
  if (!granted) return why;
  // The ledger answers before it announces, so give the announcement a moment.
  auto late = core.board().Wait(waiting.request_id, steady_clock::now() + std::chrono::seconds(5),
                                [] { return false; });
  if (!late) return why;
  // The caller will never see this grant: hand it back at once, so no car
  // holds a path it does not know about.
  Status cut = core.ledger().StopAt(s.car_id, s.epoch, late->path.front(),
                                    "the waiting call ended as it was granted");
  if (!cut.ok()) {
    spdlog::error("event=late_grant_not_returned car={} grant={} why=\"{}\"", s.car_id,
                  late->grant_id, cut.message());
  }
  return why;
}

}  // namespace

grpc::Status HandleReservePath(RpcCore& core, grpc::ServerContext* context,
                               const v1::ReservePathRequest& request,
                               v1::ReservePathReply* reply) {
  auto session = core.sessions().Resolve(request.session_id(), request.epoch());
  if (!session.ok()) return ToGrpc(session.status());
  if (Status accepting = core.AcceptingWork(); !accepting.ok()) return ToGrpc(accepting);
  auto path = RequestedPath(core, *session, request);
  if (!path.ok()) return ToGrpc(path.status());

  auto outcome = core.ledger().Reserve(
      ReserveRequest{session->car_id, session->epoch, *path, request.wait()});
  if (!outcome.ok()) return ToGrpc(outcome.status());
  switch (outcome->kind) {
    case ReserveOutcome::Kind::kGranted:
      Fill(outcome->grant, outcome->request_id, false, reply);
      return grpc::Status::OK;
    case ReserveOutcome::Kind::kDenied:
      return ToGrpc(Status::FailedPrecondition(
          "path " + FormatPath(*path) + " not granted: " + DescribeConflicts(outcome->conflicts) +
          "; retry later, or set wait to queue for it"));
    case ReserveOutcome::Kind::kWaiting:
      break;
  }
  for (const Conflict& c : outcome->conflicts) ToProto(c, reply->add_waited_for());
  const steady_clock::time_point until = WaitDeadline(context);
  auto granted = core.board().Wait(outcome->request_id, until, [&] {
    return context->IsCancelled() || !core.AcceptingWork().ok();
  });
  if (!granted) {
    reply->Clear();
    return ToGrpc(GiveUp(core, context, *session, *path, *outcome, until));
  }
  Fill(*granted, outcome->request_id, true, reply);
  return grpc::Status::OK;
}

}  // namespace valet::rpc
