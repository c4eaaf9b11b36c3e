#include "server/rpc/call_workers.h"

namespace valet::rpc {

CallWorkers::CallWorkers(int threads) {
  threads_.reserve(static_cast<std::size_t>(threads));
  for (int i = 0; i < threads; ++i) threads_.emplace_back([this] { Loop(); });
}

CallWorkers::~CallWorkers() { Stop(); }

void CallWorkers::Post(std::function<void()> work) {
  {
    MutexLock lock(mu_);
    if (!stopping_) {
      queue_.push_back(std::move(work));
      cv_.NotifyOne();
      return;
    }
  }
  work();
}

void CallWorkers::Stop() {
  {
    MutexLock lock(mu_);
    stopping_ = true;
  }
  cv_.NotifyAll();
  for (std::thread& t : threads_) {
    if (t.joinable()) t.join();
  }
}

void CallWorkers::Loop() {
  while (true) {
    std::function<void()> work;
    {
      MutexLock lock(mu_);
      while (!stopping_ && queue_.empty()) cv_.Wait(mu_);
      if (queue_.empty()) return;  // stopping, and nothing left
      work = std::move(queue_.front());
      queue_.pop_front();
    }
    work();
  }
}

}  // namespace valet::rpc
