// valet-sim's network side: one thread runs the tick loop and serves every
// client through poll(). Each tick it steps the World by 100 ms of simulated
// time (unless paused) and sends `poses` to every client; between ticks it
// applies the clients' commands in the order they arrive.
#ifndef VALET_SIM_ADAPTER_SIM_SIM_SERVER_H_
#define VALET_SIM_ADAPTER_SIM_SIM_SERVER_H_

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/status.h"
#include "sim_adapter/message_assembler.h"
#include "sim_adapter/net.h"
#include "sim_adapter/protocol.h"
#include "sim_adapter/sim/reaction_log.h"
#include "sim_adapter/sim/world.h"

namespace valet::sim {

struct SimServerOptions {
  net::Endpoint listen{"127.0.0.1", 54321};
  // Wall-clock period of a tick; zero runs ticks back to back.
  std::chrono::microseconds tick_period{100'000};
  // Simulated time per tick: dss's pose period.
  double tick_s = 0.1;
  // Opt-in instrument (valet-sim --reaction-log): null leaves it off.
  std::shared_ptr<ReactionLog> reaction_log;
};

class SimServer {
 public:
  static Result<std::unique_ptr<SimServer>> Listen(SimServerOptions options, World world);

  const net::Endpoint& bound() const { return bound_; }
  // Serves until RequestStop(). Call from one thread only.
  void Run();
  // Async-signal-safe: may be called from a signal handler.
  void RequestStop();
  dss::StatsReport Stats() const;

 private:
  struct Client {
    int number = 0;  // for log lines
    net::UniqueFd fd;
    dss::MessageAssembler input;
    std::string output;
    bool closed = false;
    bool warned_slow = false;
    PendingReaction reaction;  // only used with options.reaction_log
  };

  SimServer(SimServerOptions options, World world, net::UniqueFd listener, net::Endpoint bound);
  void AcceptClients();
  void ReadFrom(Client& client);
  void Apply(Client& client, const std::string& text);
  void Queue(Client& client, const std::string& message);
  void Flush(Client& client);
  void Tick();

  const SimServerOptions options_;
  World world_;
  net::UniqueFd listener_;
  net::Endpoint bound_;
  net::WakePipe wake_;
  std::atomic<bool> stop_{false};
  bool paused_ = false;
  int next_client_number_ = 1;
  std::vector<std::unique_ptr<Client>> clients_;
};

}  // namespace valet::sim

#endif  // VALET_SIM_ADAPTER_SIM_SIM_SERVER_H_
