#include "server/rpc/waiting_calls.h"

#include <utility>
#include <vector>

namespace valet::rpc {

WaitingCalls::WaitingCalls(GrantBoard& board, CallWorkers& workers,
                           std::function<bool()> accepting)
    : board_(board), workers_(workers), accepting_(std::move(accepting)),
      thread_([this] { Loop(); }) {}

WaitingCalls::~WaitingCalls() { Stop(); }

void WaitingCalls::Add(Waiter waiter) {
  const RequestId request = waiter.request;
  {
    MutexLock lock(mu_);
    // A cancellation that came before the registration is seen here.
    entries_[request] = Entry{waiter.until, waiter.context, waiter.context->IsCancelled(),
                              std::move(waiter.gave_up)};
    woken_ = true;  // a nearer deadline, or already cancelled
  }
  cv_.NotifyOne();
  // After the entry: a grant already on the board claims it at once.
  board_.Await(request, [this, request, then = std::move(waiter.granted)](const Grant& grant) {
    Granted(request, grant, then);
  });
}

void WaitingCalls::Granted(RequestId request, const Grant& grant,
                           const std::function<void(const Grant&)>& then) {
  {
    MutexLock lock(mu_);
    auto it = entries_.find(request);
    if (it == entries_.end()) {
      // Given up in the same moment: leave the grant for the give-up to
      // find and hand back.
      board_.Post(request, grant);
      return;
    }
    entries_.erase(it);
  }
  then(grant);
}

void WaitingCalls::Cancelled(RequestId request) {
  {
    MutexLock lock(mu_);
    auto it = entries_.find(request);
    if (it == entries_.end()) return;
    it->second.cancelled = true;
    woken_ = true;
  }
  cv_.NotifyOne();
}

void WaitingCalls::Wake() {
  {
    MutexLock lock(mu_);
    woken_ = true;
  }
  cv_.NotifyOne();
}

void WaitingCalls::Stop() {
  {
    MutexLock lock(mu_);
    if (stopping_) return;
    stopping_ = true;
  }
  cv_.NotifyOne();
  if (thread_.joinable()) thread_.join();
}

std::size_t WaitingCalls::size() {
  MutexLock lock(mu_);
  return entries_.size();
}

void WaitingCalls::Loop() {
  while (true) {
    struct Ended {
      RequestId request;
      WaitEnd why;
      std::function<void(WaitEnd)> gave_up;
    };
    std::vector<Ended> ended;
    bool stopping = false;
    {
      MutexLock lock(mu_);
      while (!woken_ && !stopping_) {
        auto nearest = std::chrono::steady_clock::time_point::max();
        for (const auto& [request, e] : entries_) nearest = std::min(nearest, e.until);
        if (nearest == std::chrono::steady_clock::time_point::max()) {
          cv_.Wait(mu_);
        } else if (!cv_.WaitUntil(mu_, nearest)) {
          break;  // the nearest deadline passed
        }
      }
      woken_ = false;
      stopping = stopping_;
      const bool accepting = !stopping && accepting_();
      const auto now = std::chrono::steady_clock::now();
      for (auto it = entries_.begin(); it != entries_.end();) {
        Entry& e = it->second;
        // Registered, so not finished: its context is still alive.
        const bool cancelled = e.cancelled || e.context->IsCancelled();
        std::optional<WaitEnd> end;
        if (now >= e.until) {
          end = WaitEnd::kDeadline;
        } else if (!accepting) {
          end = WaitEnd::kNotAccepting;
        } else if (cancelled) {
          end = WaitEnd::kCancelled;
        }
        if (!end) {
          ++it;
          continue;
        }
        ended.push_back(Ended{it->first, *end, std::move(e.gave_up)});
        it = entries_.erase(it);
      }
    }
    for (Ended& e : ended) {
      board_.StopAwaiting(e.request);  // a grant from now on stays on the board
      workers_.Post([why = e.why, gave_up = std::move(e.gave_up)] { gave_up(why); });
    }
    if (stopping) return;
  }
}

}  // namespace valet::rpc
