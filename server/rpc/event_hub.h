// Live events for Admin.WatchEvents: audit rows (from the ledger's on_audit),
// deadlocks (on_deadlock) and car events, fanned out to every watcher.
// Publishing never blocks (it runs on the ledger's writer thread): each
// watcher has a bounded queue, and a watcher that falls behind is dropped
// with RESOURCE_EXHAUSTED rather than slowing the ledger.
#ifndef VALET_SERVER_RPC_EVENT_HUB_H_
#define VALET_SERVER_RPC_EVENT_HUB_H_

#include <chrono>
#include <deque>
#include <memory>
#include <optional>
#include <set>
#include <string>

#include "common/mutex.h"
#include "common/status.h"
#include "valet/v1/admin.pb.h"

namespace valet::rpc {

class EventHub {
 public:
  class Subscription {
   public:
    // The next event, or nullopt after `timeout` (or once closed: see status()).
    std::optional<v1::Event> Next(std::chrono::milliseconds timeout);
    // OK while open; RESOURCE_EXHAUSTED when it fell behind; UNAVAILABLE when the hub closed.
    Status status();

   private:
    friend class EventHub;
    void Offer(const v1::Event& event, std::size_t capacity);
    void End(Status why);

    std::optional<std::string> car_id;  // filter; immutable after Subscribe
    Mutex mu;
    CondVar cv;
    std::deque<v1::Event> queue VALET_GUARDED_BY(mu);
    Status ended VALET_GUARDED_BY(mu);
    bool done VALET_GUARDED_BY(mu) = false;
  };

  EventHub(std::size_t max_watchers, std::size_t queue_capacity)
      : max_watchers_(max_watchers), capacity_(queue_capacity) {}

  // RESOURCE_EXHAUSTED beyond max_watchers; UNAVAILABLE once closed.
  Result<std::shared_ptr<Subscription>> Subscribe(std::optional<std::string> car_id);
  void Unsubscribe(const std::shared_ptr<Subscription>& sub);
  void Publish(const v1::Event& event);
  // Ends every subscription (server drain).
  void Close(const std::string& why);

 private:
  Mutex mu_;
  std::set<std::shared_ptr<Subscription>> subs_ VALET_GUARDED_BY(mu_);
  bool closed_ VALET_GUARDED_BY(mu_) = false;
  const std::size_t max_watchers_;
  const std::size_t capacity_;
};

}  // namespace valet::rpc

#endif  // VALET_SERVER_RPC_EVENT_HUB_H_
