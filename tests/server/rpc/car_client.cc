#include "tests/server/rpc/car_client.h"

#include <algorithm>

namespace valet::testing {

CarClient::CarClient(std::shared_ptr<grpc::Channel> channel, std::string car_id)
    : channel_(std::move(channel)), stub_(v1::Fleet::NewStub(channel_)),
      car_id_(std::move(car_id)) {}

CarClient::~CarClient() {
  if (stream_ && !finished_) {
    context_.TryCancel();
    Finish();
  }
}

grpc::Status CarClient::Open(std::int32_t vertex, double battery, std::int32_t robot_id,
                             const std::string& instance_id) {
  stream_ = stub_->Drive(&context_);
  v1::CarReport hello;
  hello.mutable_hello()->set_car_id(car_id_);
  hello.mutable_hello()->set_instance_id(instance_id);
  hello.mutable_hello()->set_robot_id(robot_id);
  hello.mutable_hello()->set_battery(battery);
  hello.mutable_hello()->set_vertex_id(vertex);
  stream_->Write(hello);
  v1::ServerCommand first;
  if (!stream_->Read(&first)) return Finish();
  if (!first.has_welcome()) {
    context_.TryCancel();
    Finish();
    return {grpc::StatusCode::INTERNAL, "first command was not a welcome"};
  }
  welcome_ = first.welcome();
  reader_ = std::thread([this] { ReadLoop(); });
  return grpc::Status::OK;
}

void CarClient::ReadLoop() {
  v1::ServerCommand cmd;
  while (stream_->Read(&cmd)) {
    std::lock_guard lock(mu_);
    if (cmd.has_cleared()) cleared_.insert({cmd.cleared().grant_id(), cmd.cleared().vertex_id()});
    commands_.push_back(cmd);
    cv_.notify_all();
  }
  std::lock_guard lock(mu_);
  ended_ = true;
  cv_.notify_all();
}

void CarClient::StartHeartbeats() {
  heartbeat_ = std::thread([this] {
    const auto every = std::chrono::milliseconds(welcome_.heartbeat_interval_ms());
    std::unique_lock lock(mu_);
    while (!cv_.wait_for(lock, every, [&] { return stop_beats_ || ended_; })) {
      lock.unlock();
      Heartbeat();
      lock.lock();
    }
  });
}

bool CarClient::Report(const v1::CarReport& report) {
  std::lock_guard lock(write_mu_);
  return stream_->Write(report);
}

bool CarClient::Heartbeat() {
  v1::CarReport r;
  r.mutable_heartbeat();
  return Report(r);
}

bool CarClient::Arrived(std::int32_t vertex) {
  v1::CarReport r;
  r.mutable_arrived()->set_vertex_id(vertex);
  return Report(r);
}

bool CarClient::Departed(std::int32_t vertex) {
  v1::CarReport r;
  r.mutable_departed()->set_vertex_id(vertex);
  return Report(r);
}

std::optional<v1::ServerCommand> CarClient::Await(
    const std::function<bool(const v1::ServerCommand&)>& want, std::chrono::milliseconds timeout) {
  std::unique_lock lock(mu_);
  std::optional<v1::ServerCommand> found;
  cv_.wait_for(lock, timeout, [&] {
    for (auto it = commands_.begin(); it != commands_.end(); ++it) {
      if (want(*it)) {
        found = *it;
        commands_.erase(it);
        return true;
      }
    }
    return ended_;
  });
  return found;
}

bool CarClient::AwaitEnd(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mu_);
  return cv_.wait_for(lock, timeout, [&] { return ended_; });
}

void CarClient::Cut() {
  context_.TryCancel();
  StopHeartbeats();
}

void CarClient::StopHeartbeats() {
  {
    std::lock_guard lock(mu_);
    stop_beats_ = true;
  }
  cv_.notify_all();
  if (heartbeat_.joinable()) heartbeat_.join();
}

grpc::Status CarClient::Finish() {
  if (finished_) return final_;
  StopHeartbeats();
  {
    std::lock_guard lock(write_mu_);
    stream_->WritesDone();
  }
  if (reader_.joinable()) reader_.join();
  final_ = stream_->Finish();
  finished_ = true;
  return final_;
}

grpc::Status CarClient::Reserve(v1::ReservePathRequest request, v1::ReservePathReply* reply,
                                std::chrono::milliseconds deadline) {
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + deadline);
  if (request.session_id().empty()) request.set_session_id(session());
  if (request.epoch() == 0) request.set_epoch(epoch());
  return stub_->ReservePath(&ctx, request, reply);
}

grpc::Status CarClient::ReservePath(const std::vector<std::int32_t>& path, bool wait,
                                    v1::ReservePathReply* reply,
                                    std::chrono::milliseconds deadline) {
  v1::ReservePathRequest r;
  for (std::int32_t v : path) r.mutable_path()->add_vertex_ids(v);
  r.set_wait(wait);
  return Reserve(r, reply, deadline);
}

grpc::Status CarClient::ReserveTarget(std::int32_t target, bool wait, v1::ReservePathReply* reply,
                                      std::chrono::milliseconds deadline) {
  v1::ReservePathRequest r;
  r.set_target_vertex_id(target);
  r.set_wait(wait);
  return Reserve(r, reply, deadline);
}

grpc::Status CarClient::Release(std::int32_t vertex, std::string session, std::int64_t epoch) {
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + 10s);
  v1::ReleaseVertexRequest r;
  r.set_session_id(session.empty() ? this->session() : session);
  r.set_epoch(epoch < 0 ? this->epoch() : epoch);
  r.set_vertex_id(vertex);
  v1::ReleaseVertexReply reply;
  return stub_->ReleaseVertex(&ctx, r, &reply);
}

grpc::Status CarClient::Arrive(std::int32_t vertex, v1::ReportArrivalReply* reply) {
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + 10s);
  v1::ReportArrivalRequest r;
  r.set_session_id(session());
  r.set_epoch(epoch());
  r.set_vertex_id(vertex);
  v1::ReportArrivalReply ignored;
  return stub_->ReportArrival(&ctx, r, reply != nullptr ? reply : &ignored);
}

std::optional<v1::GrantCut> CarClient::AwaitCleared(const v1::Grant& grant, std::int32_t vertex,
                                                    std::chrono::milliseconds timeout) {
  std::unique_lock lock(mu_);
  std::optional<v1::GrantCut> cut;
  const bool cleared = cv_.wait_for(lock, timeout, [&] {
    if (cleared_.count({grant.grant_id(), vertex}) > 0) return true;
    for (auto it = commands_.begin(); it != commands_.end(); ++it) {
      if (it->has_cut() && it->cut().grant().grant_id() == grant.grant_id()) {
        cut = it->cut();
        commands_.erase(it);
        return true;
      }
    }
    return ended_;
  });
  if (cleared && !cut && cleared_.count({grant.grant_id(), vertex}) > 0) return std::nullopt;
  return cut ? cut : v1::GrantCut{};
}

grpc::Status CarClient::Drive(const v1::Grant& grant) {
  for (int i = 1; i < grant.path_size(); ++i) {
    const bool claimed = std::any_of(grant.claims().begin(), grant.claims().end(),
                                     [&](const v1::Claim& c) { return c.vertex_id() == grant.path(i); });
    if (claimed) {
      if (auto cut = AwaitCleared(grant, grant.path(i))) {
        return {grpc::StatusCode::ABORTED,
                cut->has_grant() ? "grant cut before " + std::to_string(cut->before()) + ": " +
                                       cut->reason()
                                 : "vertex " + std::to_string(grant.path(i)) +
                                       " was never handed over"};
      }
    }
    if (grpc::Status s = Arrive(grant.path(i)); !s.ok()) return s;
    if (grpc::Status s = Release(grant.path(i - 1)); !s.ok()) return s;
  }
  return grpc::Status::OK;
}

}  // namespace valet::testing
