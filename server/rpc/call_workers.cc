#include "server/rpc/call_workers.h"

namespace valet::rpc {

CallWorkers::CallWorkers(int threads) {
  threads_.reserve(static_cast<std::size_t>(threads));
  for (int i = 0; i < threads; ++i) {
    threads_.emplace_back([this] {
      while (std::optional<WorkQueue::Work> work = queue_.TakeOne()) (*work)();
    });
  }
}

CallWorkers::~CallWorkers() { Stop(); }

void CallWorkers::Post(std::function<void()> work) {
  if (!queue_.Push(work)) work();  // no thread is left to run it
}

void CallWorkers::Stop() {
  queue_.Close();
  for (std::thread& t : threads_) {
    if (t.joinable()) t.join();
  }
}

}  // namespace valet::rpc
