// A dss client of valet-sim over TCP, for tests and valet-bench's live runs:
// it reads whole messages (poses, stats) and sends raw protocol text. Every
// wait has a deadline and returns as soon as its event happens.
#ifndef VALET_SUPPORT_SIM_CLIENT_H_
#define VALET_SUPPORT_SIM_CLIENT_H_

#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

#include "sim_adapter/message_assembler.h"
#include "sim_adapter/net.h"
#include "sim_adapter/protocol.h"

namespace valet::support {

// How long a SimClient waits by default: generous, since only a failing
// run waits this long.
inline constexpr std::chrono::seconds kSimClientWait{20};

class SimClient {
 public:
  static std::optional<SimClient> Connect(uint16_t port);

  bool Send(std::string_view bytes);
  void Close() { fd_.Reset(); }
  // The next message from the simulator, or nullopt at the deadline / EOF.
  std::optional<std::string> NextMessage(std::chrono::milliseconds timeout = kSimClientWait);
  // The next `poses` (skipping anything else); nullopt (and says why on
  // stderr) when it is malformed.
  std::optional<dss::Poses> NextPoses(std::chrono::milliseconds timeout = kSimClientWait);
  std::optional<dss::StatsReport> NextStats(std::chrono::milliseconds timeout = kSimClientWait);
  // Reads poses until `done` holds for one of them; returns it.
  std::optional<dss::Poses> PosesUntil(const std::function<bool(const dss::Poses&)>& done,
                                       std::chrono::milliseconds timeout = kSimClientWait);

 private:
  SimClient() = default;
  template <typename T>
  std::optional<T> NextOf(std::string_view kind, Result<T> (*parse)(std::string_view message),
                          std::chrono::milliseconds timeout);
  net::UniqueFd fd_;
  dss::MessageAssembler assembler_;
};

}  // namespace valet::support

#endif  // VALET_SUPPORT_SIM_CLIENT_H_
