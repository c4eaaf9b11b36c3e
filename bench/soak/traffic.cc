#include "bench/soak/traffic.h"

#include <set>

#include "bench/soak/live_lot.h"

namespace valet::bench {

Traffic::Traffic(v1::Admin::Stub* admin, std::vector<int> targets, uint32_t seed,
                 std::chrono::milliseconds period)
    : admin_(admin), targets_(std::move(targets)), rng_(seed), period_(period) {
  thread_ = std::thread([this] { Run(); });
}

Traffic::~Traffic() { Stop(); }

void Traffic::Stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

TrafficCounts Traffic::counts() const {
  std::lock_guard lock(mu_);
  return counts_;
}

std::map<std::string, int> Traffic::states() const {
  std::lock_guard lock(mu_);
  return states_;
}

void Traffic::Run() {
  while (!stop_.load()) {
    const auto next = std::chrono::steady_clock::now() + period_;
    Round();
    // The round's rhythm, not synchronisation: the server is polled gently.
    std::this_thread::sleep_until(next);
  }
}

void Traffic::Round() {
  v1::ListCarsReply cars;
  v1::ListVerticesReply vertices;
  const bool read =
      AdminCall([&](grpc::ClientContext* c, v1::ListCarsReply* r) { return admin_->ListCars(c, {}, r); },
                &cars).ok() &&
      AdminCall([&](grpc::ClientContext* c, v1::ListVerticesReply* r) {
        return admin_->ListVertices(c, {}, r);
      }, &vertices).ok();
  std::lock_guard lock(mu_);
  ++counts_.rounds;
  if (!read) {
    ++counts_.admin_errors;
    return;
  }
  std::set<int> held;
  for (const auto& v : vertices.vertices()) {
    if (!v.holder().empty()) held.insert(v.vertex_id());
  }
  std::set<int> heading;
  for (const auto& [car, target] : sent_to_) heading.insert(target);
  states_.clear();
  for (const v1::CarInfo& car : cars.cars()) {
    ++states_[v1::CarState_Name(car.state())];
    const bool idle = car.state() == v1::CAR_IDLE && car.grant().grant_id() == 0;
    auto mission = sent_to_.find(car.car_id());
    if (mission != sent_to_.end()) {
      if (!idle) continue;
      if (car.vertex_id() == mission->second) ++counts_.completed;
      // Idle elsewhere (its mission was cut): it gets a new one below.
      heading.erase(mission->second);
      sent_to_.erase(mission);
    }
    if (!idle || car.session_id().empty()) continue;
    std::vector<int> free;
    for (int t : targets_) {
      if (!held.count(t) && !heading.count(t)) free.push_back(t);
    }
    if (free.empty()) continue;
    const int target = free[std::uniform_int_distribution<std::size_t>(0, free.size() - 1)(rng_)];
    v1::SendCarRequest request;
    request.set_car_id(car.car_id());
    request.set_target_vertex_id(target);
    request.set_reason("bench traffic");
    v1::SendCarReply reply;
    const grpc::Status status = AdminCall([&](grpc::ClientContext* c, v1::SendCarReply* r) {
      return admin_->SendCar(c, request, r);
    }, &reply);
    if (!status.ok()) {
      ++counts_.refused;
      ++counts_.refusals[std::to_string(status.error_code()) + ": " + status.error_message()];
      continue;
    }
    ++counts_.sent;
    if (reply.waiting()) ++counts_.sent_waiting;
    sent_to_[car.car_id()] = target;
    heading.insert(target);
  }
}

}  // namespace valet::bench
