// Grants of waiting requests, as the ledger announces them (on_granted, on
// its writer thread), for the RPC that waits for them: a blocked ReservePath
// or a SendCar that must push `navigate` once its request is granted.
//
// A grant can be announced before its waiter has registered (the Reserve
// reply and the promotion race), so grants are kept until taken.
#ifndef VALET_SERVER_RPC_GRANT_BOARD_H_
#define VALET_SERVER_RPC_GRANT_BOARD_H_

#include <chrono>
#include <condition_variable>
#include <functional>
#include <map>
#include <mutex>
#include <optional>

#include "server/ledger/ledger.h"

namespace valet::rpc {

class GrantBoard {
 public:
  // From the ledger's listener: quick, never blocks.
  void Post(RequestId request, const Grant& grant);

  // Waits until `request` is granted (the grant, taken off the board), or
  // until `until`, or until `give_up()` is true (checked at least every
  // `poll`, and whenever Wake() is called). nullopt when not granted.
  std::optional<Grant> Wait(RequestId request, std::chrono::steady_clock::time_point until,
                            const std::function<bool()>& give_up,
                            std::chrono::milliseconds poll = std::chrono::milliseconds(50));

  // Takes the grant of `request` if it has been posted.
  std::optional<Grant> Take(RequestId request);

  // Calls `then` with the grant once `request` is granted: now, if it
  // already was, or later on the ledger's writer thread. `then` must be quick.
  void WhenGranted(RequestId request, std::function<void(const Grant&)> then);
  // Forgets a WhenGranted callback (its request was withdrawn).
  void Forget(RequestId request);

  // Wakes every waiter so it re-checks its give_up condition (drain, shutdown).
  void Wake();

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  std::map<RequestId, Grant> granted_;                                  // guarded by mu_
  std::map<RequestId, std::function<void(const Grant&)>> callbacks_;    // guarded by mu_
};

}  // namespace valet::rpc

#endif  // VALET_SERVER_RPC_GRANT_BOARD_H_
