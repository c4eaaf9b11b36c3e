#include "server/manager/pickup_queue.h"

#include <algorithm>

namespace valet {

const PickupRequest& PickupQueue::Add(std::optional<std::string> car_id, std::int64_t at_ms) {
  requests_.push_back(PickupRequest{++last_id_, std::move(car_id), at_ms});
  return requests_.back();
}

void PickupQueue::Remove(PickupId id) {
  std::erase_if(requests_, [&](const PickupRequest& r) { return r.id == id; });
}

void PickupQueue::Requeue(PickupRequest request) {
  auto at = std::find_if(requests_.begin(), requests_.end(),
                         [&](const PickupRequest& r) { return r.id > request.id; });
  requests_.insert(at, std::move(request));
}

int PickupQueue::PositionOf(PickupId id) const {
  for (std::size_t i = 0; i < requests_.size(); ++i) {
    if (requests_[i].id == id) return static_cast<int>(i) + 1;
  }
  return 0;
}

bool PickupQueue::Names(const std::string& car_id) const {
  return std::any_of(requests_.begin(), requests_.end(),
                     [&](const PickupRequest& r) { return r.car_id == car_id; });
}

}  // namespace valet
