#include "server/ledger/grant_board.h"

namespace valet {

void GrantBoard::Post(RequestId request, const Grant& grant) {
  Then then;
  {
    MutexLock lock(mu_);
    for (auto* callbacks : {&dispatches_, &calls_}) {
      auto cb = callbacks->find(request);
      if (cb == callbacks->end()) continue;
      then = std::move(cb->second);
      callbacks->erase(cb);
      break;
    }
    if (!then) granted_[request] = grant;
  }
  cv_.NotifyAll();
  if (then) then(grant);
}

std::optional<Grant> GrantBoard::Wait(RequestId request,
                                      std::chrono::steady_clock::time_point until) {
  MutexLock lock(mu_);
  while (true) {
    auto it = granted_.find(request);
    if (it != granted_.end()) {
      Grant g = std::move(it->second);
      granted_.erase(it);
      return g;
    }
    if (!cv_.WaitUntil(mu_, until)) {
      auto late = granted_.find(request);
      if (late == granted_.end()) return std::nullopt;
    }
  }
}

std::optional<Grant> GrantBoard::Take(RequestId request) {
  MutexLock lock(mu_);
  auto it = granted_.find(request);
  if (it == granted_.end()) return std::nullopt;
  Grant g = std::move(it->second);
  granted_.erase(it);
  return g;
}

void GrantBoard::Register(bool dispatch, RequestId request, Then then) {
  std::optional<Grant> already;
  {
    MutexLock lock(mu_);
    auto it = granted_.find(request);
    if (it == granted_.end()) {
      (dispatch ? dispatches_ : calls_)[request] = std::move(then);
      return;
    }
    already = std::move(it->second);
    granted_.erase(it);
  }
  then(*already);
}

void GrantBoard::WhenGranted(RequestId request, Then then) {
  Register(true, request, std::move(then));
}

void GrantBoard::Await(RequestId request, Then then) { Register(false, request, std::move(then)); }

void GrantBoard::Forget(RequestId request) {
  MutexLock lock(mu_);
  dispatches_.erase(request);
}

void GrantBoard::StopAwaiting(RequestId request) {
  MutexLock lock(mu_);
  calls_.erase(request);
}

}  // namespace valet
