#include "common/work_queue.h"

namespace valet {

bool WorkQueue::Push(Work& work) {
  {
    MutexLock lock(mu_);
    if (drained_) return false;
    queue_.push_back(std::move(work));
  }
  cv_.NotifyOne();
  return true;
}

std::optional<WorkQueue::Work> WorkQueue::TakeOne() {
  MutexLock lock(mu_);
  while (queue_.empty() && !closed_) cv_.Wait(mu_);
  if (queue_.empty()) {
    drained_ = true;
    return std::nullopt;
  }
  Work work = std::move(queue_.front());
  queue_.pop_front();
  return work;
}

std::optional<std::deque<WorkQueue::Work>> WorkQueue::TakeAll(std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  MutexLock lock(mu_);
  while (queue_.empty() && !closed_ && !interrupted_) {
    if (!cv_.WaitUntil(mu_, until)) break;
  }
  if (queue_.empty() && closed_ && !interrupted_) {
    drained_ = true;
    return std::nullopt;
  }
  interrupted_ = false;
  std::deque<Work> batch;
  batch.swap(queue_);
  return batch;
}

void WorkQueue::Interrupt() {
  {
    MutexLock lock(mu_);
    interrupted_ = true;
  }
  cv_.NotifyAll();
}

void WorkQueue::Close() {
  {
    MutexLock lock(mu_);
    closed_ = true;
  }
  cv_.NotifyAll();
}

}  // namespace valet
