#include "server/rpc/grant_board.h"

namespace valet::rpc {

void GrantBoard::Post(RequestId request, const Grant& grant) {
  std::function<void(const Grant&)> then;
  {
    std::lock_guard lock(mu_);
    auto cb = callbacks_.find(request);
    if (cb != callbacks_.end()) {
      then = std::move(cb->second);
      callbacks_.erase(cb);
    } else {
      granted_[request] = grant;
    }
  }
  cv_.notify_all();
  if (then) then(grant);
}

std::optional<Grant> GrantBoard::Wait(RequestId request,
                                      std::chrono::steady_clock::time_point until,
                                      const std::function<bool()>& give_up,
                                      std::chrono::milliseconds poll) {
  std::unique_lock lock(mu_);
  while (true) {
    auto it = granted_.find(request);
    if (it != granted_.end()) {
      Grant g = std::move(it->second);
      granted_.erase(it);
      return g;
    }
    const auto now = std::chrono::steady_clock::now();
    if (now >= until || give_up()) return std::nullopt;
    // Cancellation of a sync gRPC call cannot wake a condition variable, so
    // the wait is sliced; a grant still wakes it at once.
    cv_.wait_until(lock, std::min(until, now + poll));
  }
}

std::optional<Grant> GrantBoard::Take(RequestId request) {
  std::lock_guard lock(mu_);
  auto it = granted_.find(request);
  if (it == granted_.end()) return std::nullopt;
  Grant g = std::move(it->second);
  granted_.erase(it);
  return g;
}

void GrantBoard::WhenGranted(RequestId request, std::function<void(const Grant&)> then) {
  std::optional<Grant> already;
  {
    std::lock_guard lock(mu_);
    auto it = granted_.find(request);
    if (it == granted_.end()) {
      callbacks_[request] = std::move(then);
      return;
    }
    already = std::move(it->second);
    granted_.erase(it);
  }
  then(*already);
}

void GrantBoard::Forget(RequestId request) {
  std::lock_guard lock(mu_);
  callbacks_.erase(request);
}

void GrantBoard::Wake() {
  { std::lock_guard lock(mu_); }
  cv_.notify_all();
}

}  // namespace valet::rpc
