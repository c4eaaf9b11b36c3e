// valet-sim's opt-in reaction-time instrument (--reaction-log FILE): for
// every client, the time from the first `poses` line queued to it since its
// last `set` until its next `set` arrives. Both timestamps are the
// simulator's own steady clock, so one clock measures the whole loop: the
// car reading and parsing poses, its control step, and its command coming
// back through the kernel and valet-sim's poll loop.
//
// One line per answered `set`: `tick robot reaction_us poses`, where tick is
// the simulated tick the poses belonged to (so a reader can drop warm-up),
// robot the first robot the set commands, and poses how many poses lines
// that one set answered (1 = the car kept up; more = it skipped some). A
// client that never sends `set` (a viewer, a test probe) yields nothing.
//
// Off by default; when on it costs one clock read per poses line and per
// set, and a buffered write per set. It never changes what is simulated.
#ifndef VALET_SIM_ADAPTER_SIM_REACTION_LOG_H_
#define VALET_SIM_ADAPTER_SIM_REACTION_LOG_H_

#include <chrono>
#include <cstdint>
#include <fstream>
#include <memory>
#include <optional>
#include <string>

#include "common/status.h"

namespace valet::sim {

// Per-client state the instrument keeps between a poses line and the set.
struct PendingReaction {
  std::optional<std::chrono::steady_clock::time_point> since;  // first unanswered poses
  int64_t tick = 0;                                            // its tick
  int poses = 0;                                               // poses lines since the last set
};

class ReactionLog {
 public:
  // Truncates `path` and writes the header line. INVALID_ARGUMENT when it cannot.
  static Result<std::unique_ptr<ReactionLog>> Open(const std::string& path);

  // A poses line of simulated tick `tick` was queued to the client now.
  static void PosesSent(PendingReaction& pending, int64_t tick,
                        std::chrono::steady_clock::time_point now);
  // The client's set commanding `robot` arrived now; writes a line if a
  // poses line was waiting for it.
  void SetReceived(PendingReaction& pending, int robot, std::chrono::steady_clock::time_point now);
  int64_t samples() const { return samples_; }
  void Flush() { out_.flush(); }

 private:
  explicit ReactionLog(std::ofstream out) : out_(std::move(out)) {}
  std::ofstream out_;
  int64_t samples_ = 0;
};

}  // namespace valet::sim

#endif  // VALET_SIM_ADAPTER_SIM_REACTION_LOG_H_
