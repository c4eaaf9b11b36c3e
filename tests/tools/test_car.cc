#include "tests/tools/test_car.h"

namespace valet::testing {

TestCar::TestCar(const std::string& address, std::string car_id)
    : channel_(grpc::CreateChannel(address, grpc::InsecureChannelCredentials())),
      stub_(v1::Fleet::NewStub(channel_)),
      car_id_(std::move(car_id)) {}

TestCar::~TestCar() {
  if (!stream_) return;
  context_.TryCancel();
  if (reader_.joinable()) reader_.join();
  stream_->Finish().ok();  // cancelled: the status says so, nothing to check
}

grpc::Status TestCar::Open(std::int32_t vertex, double battery) {
  stream_ = stub_->Drive(&context_);
  v1::CarReport hello;
  hello.mutable_hello()->set_car_id(car_id_);
  hello.mutable_hello()->set_robot_id(0);
  hello.mutable_hello()->set_battery(battery);
  hello.mutable_hello()->set_vertex_id(vertex);
  stream_->Write(hello);
  v1::ServerCommand first;
  if (!stream_->Read(&first)) {
    grpc::Status s = stream_->Finish();
    stream_.reset();
    return s;
  }
  if (!first.has_welcome()) return {grpc::StatusCode::INTERNAL, "first command was not a welcome"};
  welcome_ = first.welcome();
  reader_ = std::thread([this] {
    v1::ServerCommand cmd;
    while (stream_->Read(&cmd)) {
      std::lock_guard lock(mu_);
      commands_.push_back(cmd);
      cv_.notify_all();
    }
    std::lock_guard lock(mu_);
    ended_ = true;
    cv_.notify_all();
  });
  return grpc::Status::OK;
}

grpc::Status TestCar::Reserve(const std::vector<std::int32_t>& path, v1::ReservePathReply* reply) {
  grpc::ClientContext c;
  c.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
  v1::ReservePathRequest r;
  r.set_session_id(welcome_.session_id());
  r.set_epoch(welcome_.epoch());
  for (std::int32_t v : path) r.mutable_path()->add_vertex_ids(v);
  r.set_wait(false);
  return stub_->ReservePath(&c, r, reply);
}

grpc::Status TestCar::Arrive(std::int32_t vertex) {
  grpc::ClientContext c;
  c.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
  v1::ReportArrivalRequest r;
  r.set_session_id(welcome_.session_id());
  r.set_epoch(welcome_.epoch());
  r.set_vertex_id(vertex);
  v1::ReportArrivalReply reply;
  return stub_->ReportArrival(&c, r, &reply);
}

grpc::Status TestCar::Release(std::int32_t vertex) {
  grpc::ClientContext c;
  c.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
  v1::ReleaseVertexRequest r;
  r.set_session_id(welcome_.session_id());
  r.set_epoch(welcome_.epoch());
  r.set_vertex_id(vertex);
  v1::ReleaseVertexReply reply;
  return stub_->ReleaseVertex(&c, r, &reply);
}

std::optional<v1::ServerCommand> TestCar::Await(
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

}  // namespace valet::testing
