// The ReservePath calls that wait for a grant, without a thread each. A
// waiting call is ended exactly once, by whichever comes first:
//   - its grant (GrantBoard, on the ledger's writer thread): `granted`;
//   - its deadline, its cancellation by the caller, or the server no longer
//     accepting work (drain, lot shutdown): `gave_up`, on the CallWorkers,
//     because giving up withdraws the request through the ledger.
// Both sides claim the call here under one lock before acting, so a grant
// racing a deadline is answered once; a grant that loses the race is left on
// the board, where the give-up finds it and hands it back (reserve_handler.cc).
//
// One thread sleeps until the nearest deadline or until woken; it never
// polls.
#ifndef VALET_SERVER_RPC_WAITING_CALLS_H_
#define VALET_SERVER_RPC_WAITING_CALLS_H_

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <functional>
#include <map>
#include <thread>

#include "common/mutex.h"
#include "server/ledger/ledger.h"
#include "server/rpc/call_workers.h"
#include "server/ledger/grant_board.h"

namespace valet::rpc {

// Why a wait ended without a grant.
enum class WaitEnd { kDeadline, kCancelled, kNotAccepting };

class WaitingCalls {
 public:
  struct Waiter {
    RequestId request = 0;
    std::chrono::steady_clock::time_point until;
    // The call's context, asked whether it was cancelled only while the
    // call is registered here (it stays alive until the call finishes).
    const grpc::ServerContextBase* context = nullptr;
    std::function<void(const Grant&)> granted;  // quick; finishes the call
    std::function<void(WaitEnd)> gave_up;       // may block; finishes the call
  };

  // `accepting()` false ends every wait (kNotAccepting) when Wake is called.
  WaitingCalls(GrantBoard& board, CallWorkers& workers, std::function<bool()> accepting);
  ~WaitingCalls();
  WaitingCalls(const WaitingCalls&) = delete;
  WaitingCalls& operator=(const WaitingCalls&) = delete;

  // Registers the wait; from here on the call is this object's to finish.
  // The caller must not touch the call afterwards.
  void Add(Waiter waiter);
  // The call was cancelled by its caller (the reactor's OnCancel).
  void Cancelled(RequestId request);
  // Re-checks `accepting()` for every wait (drain, lot shutdown).
  void Wake();
  // Ends the thread; waits still registered are given up (kNotAccepting).
  void Stop();

  std::size_t size();

 private:
  struct Entry {
    std::chrono::steady_clock::time_point until;
    const grpc::ServerContextBase* context;
    bool cancelled = false;
    std::function<void(WaitEnd)> gave_up;
  };
  void Loop();
  // On the ledger's writer thread: the grant of `request`.
  void Granted(RequestId request, const Grant& grant, const std::function<void(const Grant&)>& then);

  GrantBoard& board_;
  CallWorkers& workers_;
  const std::function<bool()> accepting_;
  Mutex mu_;
  CondVar cv_;
  std::map<RequestId, Entry> entries_ VALET_GUARDED_BY(mu_);
  bool woken_ VALET_GUARDED_BY(mu_) = false;
  bool stopping_ VALET_GUARDED_BY(mu_) = false;
  std::thread thread_;
};

}  // namespace valet::rpc

#endif  // VALET_SERVER_RPC_WAITING_CALLS_H_
