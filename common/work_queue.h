// A queue of work for threads its owner runs: any thread pushes, the owner's
// threads take, and Close lets them finish everything queued before they
// stop. CallWorkers takes one item at a time on many threads; ManagerLoop
// takes everything queued as one batch on one thread, between its timed
// checks.
#ifndef VALET_COMMON_WORK_QUEUE_H_
#define VALET_COMMON_WORK_QUEUE_H_

#include <chrono>
#include <deque>
#include <functional>
#include <optional>

#include "common/mutex.h"

namespace valet {

class WorkQueue {
 public:
  using Work = std::function<void()>;

  WorkQueue() = default;
  WorkQueue(const WorkQueue&) = delete;
  WorkQueue& operator=(const WorkQueue&) = delete;

  // Moves `work` into the queue and wakes a taker: true. Once the queue is
  // drained (closed, and a taker found it empty, so no taker is left to run
  // anything) `work` is left to the caller: false. Between Close and then,
  // work is still queued, and the takers run it before they stop.
  bool Push(Work& work);

  // The next item, in push order; waits for one. nullopt once the queue is
  // closed and empty (it is then drained).
  std::optional<Work> TakeOne();

  // Everything queued, in push order; waits up to `timeout` for something.
  // Empty on timeout, or at once after Interrupt. nullopt once the queue is
  // closed and empty (it is then drained).
  std::optional<std::deque<Work>> TakeAll(std::chrono::milliseconds timeout);

  // The current or next TakeAll returns even with nothing queued (an owner
  // with a flag of its own to look at before it waits again).
  void Interrupt();

  // No more waiting: the takers run what is queued, then get nullopt.
  // Idempotent.
  void Close();

 private:
  Mutex mu_;
  CondVar cv_;
  std::deque<Work> queue_ VALET_GUARDED_BY(mu_);
  bool closed_ VALET_GUARDED_BY(mu_) = false;
  bool drained_ VALET_GUARDED_BY(mu_) = false;
  bool interrupted_ VALET_GUARDED_BY(mu_) = false;
};

}  // namespace valet

#endif  // VALET_COMMON_WORK_QUEUE_H_
