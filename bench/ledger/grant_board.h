// Grants of waiting requests, announced by the ledger's writer thread
// (LedgerListener::on_granted), handed to the benchmark thread waiting for
// that request.
#ifndef VALET_BENCH_LEDGER_GRANT_BOARD_H_
#define VALET_BENCH_LEDGER_GRANT_BOARD_H_

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <unordered_map>

#include "server/ledger/ledger.h"

namespace valet::bench {

class GrantBoard {
 public:
  void Post(RequestId id, const Grant& grant) {
    {
      std::lock_guard lock(mu_);
      grants_[id] = grant;
    }
    cv_.notify_all();
  }
  // Takes the grant of `id` once announced; nullopt after `timeout`.
  std::optional<Grant> Take(RequestId id, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mu_);
    if (!cv_.wait_for(lock, timeout, [&] { return grants_.count(id) > 0; })) return std::nullopt;
    Grant g = std::move(grants_[id]);
    grants_.erase(id);
    return g;
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  std::unordered_map<RequestId, Grant> grants_;  // guarded by mu_
};

}  // namespace valet::bench

#endif  // VALET_BENCH_LEDGER_GRANT_BOARD_H_
