#include "sim_adapter/sim/reaction_log.h"

namespace valet::sim {

Result<std::unique_ptr<ReactionLog>> ReactionLog::Open(const std::string& path) {
  std::ofstream out(path, std::ios::trunc);
  if (!out) return Status::InvalidArgument("--reaction-log: cannot write " + path);
  out << "# tick robot reaction_us poses\n";
  return std::unique_ptr<ReactionLog>(new ReactionLog(std::move(out)));
}

void ReactionLog::PosesSent(PendingReaction& pending, int64_t tick,
                            std::chrono::steady_clock::time_point now) {
  if (!pending.since) {
    pending.since = now;
    pending.tick = tick;
  }
  ++pending.poses;
}

void ReactionLog::SetReceived(PendingReaction& pending, int robot,
                              std::chrono::steady_clock::time_point now) {
  if (!pending.since) return;  // a second set for the same poses: not a reaction
  const auto us =
      std::chrono::duration_cast<std::chrono::microseconds>(now - *pending.since).count();
  // A plain buffered stream: flushed when the simulator stops, never per line.
  out_ << pending.tick << ' ' << robot << ' ' << us << ' ' << pending.poses << '\n';
  ++samples_;
  pending = PendingReaction{};
}

}  // namespace valet::sim
