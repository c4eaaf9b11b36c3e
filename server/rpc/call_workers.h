// The threads that run the blocking part of callback-API calls. gRPC's
// reactions must not block (they run on its polling threads, and a blocked
// reaction stalls every call behind it), but a Fleet call waits for the
// ledger's commit. So a reaction posts its work here and returns; the work
// ends the call (Finish) or starts the next read itself.
//
// A fixed number of threads however many cars are connected: a call that
// waits for something other than a commit (a grant) waits without one.
// Work from one Drive stream stays in order because a stream posts its next
// report only after the previous one was handled.
#ifndef VALET_SERVER_RPC_CALL_WORKERS_H_
#define VALET_SERVER_RPC_CALL_WORKERS_H_

#include <functional>
#include <thread>
#include <vector>

#include "common/work_queue.h"

namespace valet::rpc {

class CallWorkers {
 public:
  explicit CallWorkers(int threads);
  ~CallWorkers();  // Stop()
  CallWorkers(const CallWorkers&) = delete;
  CallWorkers& operator=(const CallWorkers&) = delete;

  // Runs `work` on one of the threads, in posting order among free threads.
  // After Stop, `work` runs on the caller's thread: nothing posted is lost,
  // and a call is always finished.
  void Post(std::function<void()> work);

  // Runs what is queued, then joins the threads. Idempotent.
  void Stop();

 private:
  WorkQueue queue_;
  std::vector<std::thread> threads_;
};

}  // namespace valet::rpc

#endif  // VALET_SERVER_RPC_CALL_WORKERS_H_
