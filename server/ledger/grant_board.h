// Grants of waiting requests, as the ledger announces them (on_granted, on
// its writer thread), for whatever waits for them: in the server a waiting
// ReservePath (rpc::WaitingCalls) or a dispatch that must push `navigate`
// once its request is granted; in `valet-bench ledger` a client thread.
//
// A grant can be announced before its waiter has registered (the Reserve
// reply and the promotion race), so grants are kept until taken.
#ifndef VALET_SERVER_LEDGER_GRANT_BOARD_H_
#define VALET_SERVER_LEDGER_GRANT_BOARD_H_

#include <chrono>
#include <functional>
#include <map>
#include <optional>

#include "common/mutex.h"
#include "server/ledger/ledger.h"

namespace valet {

class GrantBoard {
 public:
  using Then = std::function<void(const Grant&)>;

  // From the ledger's listener: quick, never blocks (beyond a callback's
  // own quick work).
  void Post(RequestId request, const Grant& grant);

  // Waits until `request` is granted (the grant, taken off the board) or
  // until `until`. nullopt when not granted.
  std::optional<Grant> Wait(RequestId request, std::chrono::steady_clock::time_point until);

  // Takes the grant of `request` if it has been posted.
  std::optional<Grant> Take(RequestId request);

  // Calls `then` with the grant once `request` is granted: now, if it
  // already was, or later on the ledger's writer thread. `then` must be
  // quick. Two kinds, so that the parking manager forgetting its dispatches
  // (Forget) never strands a waiting call (StopAwaiting):
  void WhenGranted(RequestId request, Then then);  // a dispatch (SendCar, the manager)
  void Forget(RequestId request);                  // its request was withdrawn
  void Await(RequestId request, Then then);        // a waiting call (WaitingCalls)
  void StopAwaiting(RequestId request);            // the call gave up

 private:
  void Register(bool dispatch, RequestId request, Then then);

  Mutex mu_;
  CondVar cv_;
  std::map<RequestId, Grant> granted_ VALET_GUARDED_BY(mu_);
  std::map<RequestId, Then> dispatches_ VALET_GUARDED_BY(mu_);
  std::map<RequestId, Then> calls_ VALET_GUARDED_BY(mu_);
};

}  // namespace valet

#endif  // VALET_SERVER_LEDGER_GRANT_BOARD_H_
