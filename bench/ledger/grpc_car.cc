#include "bench/ledger/grpc_car.h"

#include <chrono>

namespace valet::bench {

GrpcCar::GrpcCar(const std::string& address, std::string car_id) : car_id_(std::move(car_id)) {
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);  // a connection of its own
  channel_ = grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), args);
  stub_ = v1::Fleet::NewStub(channel_);
}

GrpcCar::~GrpcCar() { Close(); }

grpc::Status GrpcCar::Open(std::int32_t vertex) {
  stream_ = stub_->Drive(&drive_);
  v1::CarReport hello;
  hello.mutable_hello()->set_car_id(car_id_);
  hello.mutable_hello()->set_battery(0.8);
  hello.mutable_hello()->set_vertex_id(vertex);
  if (!stream_->Write(hello)) return stream_->Finish();
  v1::ServerCommand first;
  if (!stream_->Read(&first)) return stream_->Finish();
  if (!first.has_welcome()) return {grpc::StatusCode::INTERNAL, "first command was not a welcome"};
  welcome_ = first.welcome();
  reader_ = std::thread([this] {
    v1::ServerCommand ignored;
    while (stream_->Read(&ignored)) {
    }
  });
  heartbeat_ = std::thread([this] {
    const auto every = std::chrono::milliseconds(std::max<std::int64_t>(50, welcome_.heartbeat_interval_ms()));
    std::unique_lock lock(mu_);
    while (!cv_.wait_for(lock, every, [&] { return closing_; })) {
      v1::CarReport beat;
      beat.mutable_heartbeat();
      stream_->Write(beat);  // only this thread writes once the hello is sent
    }
  });
  return grpc::Status::OK;
}

void GrpcCar::Close() {
  if (!stream_) return;
  {
    std::lock_guard lock(mu_);
    closing_ = true;
  }
  cv_.notify_all();
  if (heartbeat_.joinable()) heartbeat_.join();
  stream_->WritesDone();
  drive_.TryCancel();
  if (reader_.joinable()) reader_.join();
  stream_->Finish();
  stream_.reset();
}

grpc::Status GrpcCar::ReservePath(const std::vector<std::int32_t>& path, bool wait,
                                  v1::Grant* grant) {
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  v1::ReservePathRequest r;
  r.set_session_id(welcome_.session_id());
  r.set_epoch(welcome_.epoch());
  for (std::int32_t v : path) r.mutable_path()->add_vertex_ids(v);
  r.set_wait(wait);
  v1::ReservePathReply reply;
  grpc::Status s = stub_->ReservePath(&ctx, r, &reply);
  if (s.ok()) *grant = reply.grant();
  return s;
}

grpc::Status GrpcCar::ReleaseVertex(std::int32_t vertex) {
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  v1::ReleaseVertexRequest r;
  r.set_session_id(welcome_.session_id());
  r.set_epoch(welcome_.epoch());
  r.set_vertex_id(vertex);
  v1::ReleaseVertexReply reply;
  return stub_->ReleaseVertex(&ctx, r, &reply);
}

}  // namespace valet::bench
