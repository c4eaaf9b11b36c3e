#include "server/rpc/event_hub.h"

namespace valet::rpc {
namespace {

const std::string* EventCar(const v1::Event& e) {
  if (e.has_audit()) return &e.audit().car_id();
  if (e.has_car()) return &e.car().car_id();
  if (e.has_stall()) return &e.stall().car_id();
  return nullptr;  // a deadlock concerns several cars: everyone sees it
}

}  // namespace

std::optional<v1::Event> EventHub::Subscription::Next(std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  MutexLock lock(mu);
  while (queue.empty() && !done && cv.WaitUntil(mu, until)) {
  }
  if (queue.empty()) return std::nullopt;
  v1::Event e = std::move(queue.front());
  queue.pop_front();
  return e;
}

Status EventHub::Subscription::status() {
  MutexLock lock(mu);
  return ended;
}

void EventHub::Subscription::Offer(const v1::Event& event, std::size_t capacity) {
  if (car_id) {
    const std::string* car = EventCar(event);
    if (car != nullptr && *car != *car_id) return;
  }
  {
    MutexLock lock(mu);
    if (done) return;
    if (queue.size() >= capacity) {
      done = true;
      ended = Status::ResourceExhausted("this watcher fell more than " + std::to_string(capacity) +
                                        " events behind and was dropped; watch again and read "
                                        "faster, or filter by car_id");
    } else {
      queue.push_back(event);
    }
  }
  cv.NotifyOne();
}

void EventHub::Subscription::End(Status why) {
  {
    MutexLock lock(mu);
    if (done) return;
    done = true;
    ended = std::move(why);
  }
  cv.NotifyOne();
}

Result<std::shared_ptr<EventHub::Subscription>> EventHub::Subscribe(
    std::optional<std::string> car_id) {
  MutexLock lock(mu_);
  if (closed_) return Status::Unavailable("valet-server is shutting down; watch again later");
  if (subs_.size() >= max_watchers_) {
    return Status::ResourceExhausted("at most " + std::to_string(max_watchers_) +
                                     " WatchEvents streams at once; close one first");
  }
  auto sub = std::make_shared<Subscription>();
  sub->car_id = std::move(car_id);
  subs_.insert(sub);
  return sub;
}

void EventHub::Unsubscribe(const std::shared_ptr<Subscription>& sub) {
  MutexLock lock(mu_);
  subs_.erase(sub);
}

void EventHub::Publish(const v1::Event& event) {
  MutexLock lock(mu_);
  for (const auto& sub : subs_) sub->Offer(event, capacity_);
}

void EventHub::Close(const std::string& why) {
  MutexLock lock(mu_);
  closed_ = true;
  for (const auto& sub : subs_) sub->End(Status::Unavailable(why));
}

}  // namespace valet::rpc
