// Fleet.ReservePath on gRPC's callback API: plan (target form) or validate
// (explicit path), reserve all or nothing, and for a waiting request hand
// the call to WaitingCalls, which ends it when the ledger grants it or the
// wait ends — then the request is withdrawn, so it never lingers
// (invariant 3). No thread waits for the grant.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <functional>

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
steady_clock::time_point WaitDeadline(const grpc::ServerContextBase* context) {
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
      VALET_ASSIGN_OR_RETURN(const LedgerSnapshot snap,
                             core.ledger().ReadSnapshot(SnapshotDetail::kRecords));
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
Status GiveUp(RpcCore& core, WaitEnd end, const CarSession& s, const std::vector<VertexId>& path,
              const ReserveOutcome& waiting) {
  Status why;
  switch (end) {
    case WaitEnd::kDeadline:
      why = Status::DeadlineExceeded("no grant for path " + FormatPath(path) +
                                     " within the call's deadline; it was blocked by " +
                                     DescribeConflicts(waiting.conflicts) +
                                     "; the request was withdrawn: retry with a longer deadline");
      break;
    case WaitEnd::kNotAccepting:
      why = core.AcceptingWork();
      if (why.ok()) why = Status::Unavailable("the server stopped; the request was withdrawn");
      break;
    case WaitEnd::kCancelled:
      why = Status::Cancelled("the call was cancelled; the request was withdrawn");
      break;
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
  auto late = core.board().Wait(waiting.request_id, steady_clock::now() + std::chrono::seconds(5));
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

// One ReservePath call. Run() works on the CallWorkers; Reserved() takes
// the ledger's answer; a waiting request is then WaitingCalls' to finish. Finish is the
// last thing that touches the call: gRPC deletes it (OnDone) right after.
class ReserveCall final : public grpc::ServerUnaryReactor {
 public:
  ReserveCall(RpcCore& core, grpc::CallbackServerContext* context,
              const v1::ReservePathRequest* request, v1::ReservePathReply* reply,
              std::function<grpc::Status()> admit)
      : core_(core), call_(core), context_(context), request_(*request), reply_(reply),
        admit_(std::move(admit)) {
    core_.workers().Post([this] { Run(); });
  }

  void OnCancel() override {
    // Before the wait is registered, WaitingCalls::Add sees the cancellation.
    if (RequestId waiting = waiting_.load(); waiting != 0) core_.waits().Cancelled(waiting);
  }
  void OnDone() override { delete this; }

 private:
  void Run() {
    grpc::Status admitted = admit_();
    if (!admitted.ok()) return Done(admitted);
    auto session = core_.sessions().Resolve(request_.session_id(), request_.epoch());
    if (!session.ok()) return Done(ToGrpc(session.status()));
    if (Status accepting = core_.AcceptingWork(); !accepting.ok()) return Done(ToGrpc(accepting));
    auto path = RequestedPath(core_, *session, request_);
    if (!path.ok()) return Done(ToGrpc(path.status()));

    session_ = *session;
    path_ = *std::move(path);
    // No thread waits for the commit. A grant or a refusal ends the call
    // on the writer's thread; a wait goes to a worker, because a wait that
    // ends at once (the call was cancelled) withdraws through the ledger.
    core_.ledger().Reserve(
        ReserveRequest{session_.car_id, session_.epoch, path_, request_.wait()},
        [this](const Result<ReserveOutcome>& outcome) {
          if (outcome.ok() && outcome->kind == ReserveOutcome::Kind::kWaiting) {
            core_.workers().Post([this, outcome] { Reserved(outcome); });
          } else {
            Reserved(outcome);
          }
        });
  }

  void Reserved(Result<ReserveOutcome> outcome) {
    if (!outcome.ok()) return Done(ToGrpc(outcome.status()));
    switch (outcome->kind) {
      case ReserveOutcome::Kind::kGranted:
        Fill(outcome->grant, outcome->request_id, false, reply_);
        return Done(grpc::Status::OK);
      case ReserveOutcome::Kind::kDenied:
        return Done(ToGrpc(Status::FailedPrecondition(
            "path " + FormatPath(path_) + " not granted: " +
            DescribeConflicts(outcome->conflicts) + "; retry later, or set wait to queue for it")));
      case ReserveOutcome::Kind::kWaiting:
        break;
    }
    for (const Conflict& c : outcome->conflicts) ToProto(c, reply_->add_waited_for());
    waiting_outcome_ = *std::move(outcome);
    const RequestId request = waiting_outcome_.request_id;
    waiting_ = request;
    WaitingCalls::Waiter waiter;
    waiter.request = request;
    waiter.until = WaitDeadline(context_);
    waiter.context = context_;
    waiter.granted = [this, request](const Grant& grant) {
      Fill(grant, request, true, reply_);
      Done(grpc::Status::OK);
    };
    waiter.gave_up = [this](WaitEnd end) {
      reply_->Clear();
      Done(ToGrpc(GiveUp(core_, end, session_, path_, waiting_outcome_)));
    };
    core_.waits().Add(std::move(waiter));  // the call may be finished by now: touch nothing
  }

  void Done(grpc::Status status) {
    if (status.ok()) {
      core_.metrics().ObserveGrant(
          std::chrono::duration<double>(steady_clock::now() - start_).count());
    } else {
      core_.metrics().CountReserveRefused(status.error_code());
    }
    Finish(std::move(status));
  }

  RpcCore& core_;
  RpcCore::CallScope call_;  // a drain waits for the call
  grpc::CallbackServerContext* const context_;
  const v1::ReservePathRequest request_;  // copied: read on the workers
  v1::ReservePathReply* const reply_;
  const std::function<grpc::Status()> admit_;
  const steady_clock::time_point start_ = steady_clock::now();
  std::atomic<RequestId> waiting_{0};
  // Set before the ledger is asked, read by Reserved and whoever ends the wait.
  CarSession session_;
  std::vector<VertexId> path_;
  ReserveOutcome waiting_outcome_;
};

}  // namespace

grpc::ServerUnaryReactor* StartReservePath(RpcCore& core, grpc::CallbackServerContext* context,
                                           const v1::ReservePathRequest* request,
                                           v1::ReservePathReply* reply,
                                           std::function<grpc::Status()> admit) {
  return new ReserveCall(core, context, request, reply, std::move(admit));
}

}  // namespace valet::rpc
