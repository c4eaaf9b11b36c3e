#include "server/rpc/rpc_core.h"

#include <spdlog/spdlog.h>

namespace valet::rpc {

RpcCore::RpcCore(const Lot& lot, Outlets& outlets, Ledger& ledger, AuditSourceFactory open_audit,
                 RpcLimits limits, std::function<void()> on_lot_stopped)
    : lot_(lot), outlets_(outlets), ledger_(ledger), open_audit_(std::move(open_audit)),
      limits_(limits), on_lot_stopped_(std::move(on_lot_stopped)),
      workers_(limits.call_workers),
      waits_(outlets.board(), workers_, [this] { return AcceptingWork().ok(); }) {}

void RpcCore::StopCalls() {
  waits_.Stop();
  workers_.Stop();
}

Status RpcCore::AcceptingWork() const {
  if (draining_) {
    return Status::Unavailable("valet-server is shutting down; retry against the restarted server");
  }
  if (lot_shut_down_) {
    MutexLock lock(mu_);
    return Status::FailedPrecondition("the lot is shut down (" + shutdown_reason_ +
                                      "); no new reservations are accepted until the server "
                                      "restarts");
  }
  return Status::Ok();
}

void RpcCore::BeginDrain() {
  draining_ = true;
  waits_.Wake();
  events().Close("valet-server is shutting down; watch again once it is back");
}

bool RpcCore::ShutDownLot(const std::string& reason) {
  {
    MutexLock lock(mu_);
    if (lot_shut_down_) return false;
    shutdown_reason_ = reason;
    lot_shut_down_ = true;
  }
  waits_.Wake();
  return true;
}

void RpcCore::LotStopped() {
  if (lot_stopped_.exchange(true)) return;
  spdlog::warn("event=lot_stopped");
  if (on_lot_stopped_) on_lot_stopped_();
}

RpcCore::CallScope::CallScope(RpcCore& core) : core_(core) {
  MutexLock lock(core_.mu_);
  ++core_.calls_;
}

RpcCore::CallScope::~CallScope() {
  {
    MutexLock lock(core_.mu_);
    --core_.calls_;
  }
  core_.idle_cv_.NotifyAll();
}

bool RpcCore::WaitIdle(std::chrono::steady_clock::time_point deadline) {
  MutexLock lock(mu_);
  while (calls_ != 0) {
    if (!idle_cv_.WaitUntil(mu_, deadline)) return calls_ == 0;
  }
  return true;
}

Status RpcCore::CheckText(const std::string& field, const std::string& text,
                          bool required) const {
  if (required && text.empty()) {
    return Status::InvalidArgument(field + " is required: say why, for the audit log");
  }
  if (text.size() > limits_.max_text) {
    return Status::InvalidArgument(field + " has " + std::to_string(text.size()) +
                                   " characters; at most " + std::to_string(limits_.max_text));
  }
  return Status::Ok();
}

}  // namespace valet::rpc
