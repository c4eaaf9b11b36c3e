#include "server/domain/audit_kind.h"

#include <array>
#include <ostream>
#include <string>

namespace valet {
namespace {

// In the enum's order.
// clang-format off
constexpr std::array<std::string_view, 48> kNames = {
    "enter", "resync", "request", "grant", "wait", "deny", "withdraw", "arrive", "release", "stop",
    "quarantine", "in_doubt", "leave", "block", "unblock", "force_release", "deadlock", "stall",
    "close_grants", "occupy", "handoff", "cut", "keep", "pause", "resume",
    "exception", "off_path_conflict", "duplicate_refused", "takeover", "shutdown",
    "dropoff", "dropoff_wait", "dispatch", "dispatch_failed", "mission_done", "mission_cancelled",
    "handover", "charge_start", "charged", "leave_failed", "pickup_request", "pickup_queued",
    "pickup_cancelled", "make_room", "make_room_failed", "manager_resumed", "shutdown_begin",
    "shutdown_done"};
// clang-format on
static_assert(kNames.size() == static_cast<std::size_t>(AuditKind::kShutdownDone) + 1,
              "one name per AuditKind");

}  // namespace

std::string_view AuditKindName(AuditKind kind) { return kNames[static_cast<std::size_t>(kind)]; }

std::optional<AuditKind> ParseAuditKind(std::string_view name) {
  for (std::size_t i = 0; i < kNames.size(); ++i) {
    if (kNames[i] == name) return static_cast<AuditKind>(i);
  }
  return std::nullopt;
}

std::ostream& operator<<(std::ostream& out, AuditKind kind) { return out << AuditKindName(kind); }

bool IsLedgerKind(AuditKind kind) { return kind <= AuditKind::kResume; }

std::string_view AuditKindNames() {
  static const std::string joined = [] {
    std::string out;
    for (std::string_view name : kNames) out += (out.empty() ? "" : ", ") + std::string(name);
    return out;
  }();
  return joined;
}

}  // namespace valet
