// Users waiting for a car at pick-up, first come first served. A request
// names a car, or takes any ready one. Requests that cannot be served yet (the
// named car is still charging) do not hold back later ones that can.
#ifndef VALET_SERVER_MANAGER_PICKUP_QUEUE_H_
#define VALET_SERVER_MANAGER_PICKUP_QUEUE_H_

#include <cstdint>
#include <deque>
#include <optional>
#include <string>

namespace valet {

using PickupId = std::int64_t;

struct PickupRequest {
  PickupId id = 0;
  std::optional<std::string> car_id;  // nullopt: any ready car
  std::int64_t at_ms = 0;             // when it was asked for
};

class PickupQueue {
 public:
  // Appends a request and returns it with a fresh id (1, 2, …).
  const PickupRequest& Add(std::optional<std::string> car_id, std::int64_t at_ms);
  void Remove(PickupId id);
  // Puts a request back in its place (by id): the car serving it was taken
  // away by an operator.
  void Requeue(PickupRequest request);
  // 1-based position, or 0 when not queued.
  int PositionOf(PickupId id) const;
  // True when a queued request names `car_id`.
  bool Names(const std::string& car_id) const;
  const std::deque<PickupRequest>& requests() const { return requests_; }
  PickupId last_id() const { return last_id_; }
  // The queue as saved (oldest first) and the last id handed out.
  void Restore(std::deque<PickupRequest> requests, PickupId last_id) {
    requests_ = std::move(requests);
    last_id_ = last_id;
  }
  bool empty() const { return requests_.empty(); }
  void Clear() { requests_.clear(); }

 private:
  std::deque<PickupRequest> requests_;  // oldest first
  PickupId last_id_ = 0;
};

}  // namespace valet

#endif  // VALET_SERVER_MANAGER_PICKUP_QUEUE_H_
