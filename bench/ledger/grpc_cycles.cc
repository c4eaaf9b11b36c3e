#include "bench/ledger/grpc_cycles.h"

#include <memory>
#include <stdexcept>
#include <thread>

#include "bench/ledger/grpc_car.h"
#include "bench/ledger/server_child.h"

namespace valet::bench {
namespace {

struct CarTally {
  LatencySamples grant;
  LatencySamples op;
  std::uint64_t cycles = 0;
  std::uint64_t ops = 0;
  std::uint64_t errors = 0;
  std::string first_error;
  void Error(const std::string& what) {
    if (errors++ == 0) first_error = what;
  }
};

void DriveCar(GrpcCar& car, const CarRoute& route, Clock::time_point until, CarTally& tally) {
  while (Clock::now() < until) {
    const auto asked = Clock::now();
    v1::Grant grant;
    grpc::Status s = car.ReservePath(route.path, /*wait=*/true, &grant);
    tally.op.Add(Clock::now() - asked);
    ++tally.ops;
    if (!s.ok()) {
      tally.Error("ReservePath: " + s.error_message());
      continue;
    }
    tally.grant.Add(Clock::now() - asked);
    for (std::size_t i = route.path.size(); i-- > 1;) {
      const auto t0 = Clock::now();
      grpc::Status r = car.ReleaseVertex(route.path[i]);
      tally.op.Add(Clock::now() - t0);
      ++tally.ops;
      if (!r.ok()) tally.Error("ReleaseVertex: " + r.error_message());
    }
    ++tally.cycles;
  }
}

}  // namespace

CycleResult RunGrpcCycles(const GrpcCell& cell) {
  ServerChild server(cell.server_binary, cell.lot_file, cell.db_path, cell.log_path);
  std::vector<std::unique_ptr<GrpcCar>> cars;
  for (std::size_t i = 0; i < cell.routes.size(); ++i) {
    cars.push_back(std::make_unique<GrpcCar>(server.address(), "car-" + std::to_string(i + 1)));
    grpc::Status s = cars.back()->Open(cell.routes[i].home);
    if (!s.ok()) throw std::runtime_error("car " + std::to_string(i + 1) + " hello: " + s.error_message());
  }
  std::vector<CarTally> tallies(cars.size());
  const auto start = Clock::now();
  const auto until = start + std::chrono::duration_cast<Clock::duration>(cell.run_for);
  {
    std::vector<std::jthread> threads;
    for (std::size_t i = 0; i < cars.size(); ++i) {
      threads.emplace_back([&, i] { DriveCar(*cars[i], cell.routes[i], until, tallies[i]); });
    }
  }
  CycleResult r;
  r.seconds = Seconds(Clock::now() - start);
  r.cars = static_cast<int>(cars.size());
  r.path_length = MeanLength(cell.routes);
  LatencySamples grant, op;
  for (CarTally& t : tallies) {
    r.cycles += t.cycles;
    r.ops += t.ops;
    if (t.errors > 0 && r.errors == 0) r.first_error = t.first_error;
    r.errors += t.errors;
    grant.Merge(t.grant);
    op.Merge(t.op);
  }
  r.grant = grant.Summarize();
  r.op = op.Summarize();
  cars.clear();  // streams end before the server does
  return r;
}

}  // namespace valet::bench
