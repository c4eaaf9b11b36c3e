#include "bench/swarm/health_probe.h"

#include <grpcpp/grpcpp.h>

#include "grpc/health/v1/health.grpc.pb.h"

namespace valet::bench {

namespace health = grpc::health::v1;

HealthProbe::HealthProbe(std::string address, std::chrono::milliseconds every)
    : address_(std::move(address)), every_(every) {
  thread_ = std::thread([this] { Loop(); });
}

HealthProbe::~HealthProbe() { (void)Stop(); }

LatencySamples HealthProbe::Stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  return samples_;
}

void HealthProbe::Loop() {
  auto stub =
      health::Health::NewStub(grpc::CreateChannel(address_, grpc::InsecureChannelCredentials()));
  auto next = Clock::now();
  bool connected = false;
  while (!stop_) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
    health::HealthCheckRequest request;  // the server as a whole
    health::HealthCheckResponse reply;
    const auto sent = Clock::now();
    const grpc::Status status = stub->Check(&context, request, &reply);
    const auto answered = Clock::now();
    if (status.ok() && reply.status() == health::HealthCheckResponse::SERVING) {
      // The first call also connects the channel: not a round trip.
      if (connected) samples_.Add(answered - sent);
      connected = true;
    } else {
      ++failures_;
    }
    // On a fixed schedule, not after each reply: a slow answer does not
    // thin the samples of the load that made it slow.
    next += every_;
    if (next < answered) next = answered;
    std::this_thread::sleep_until(next);
  }
}

}  // namespace valet::bench
