// What an audit row records. The ledger writes the first group as it
// changes holds, requests and grants (the replay, server/audit/, follows
// them); everything else is an event that changes no hold, recorded by the
// RPC layer and the parking manager through Ledger::Record.
//
// The names are stored and hashed (audit_chain.h): a kind is never renamed
// or reused, only added at the end of its group.
#ifndef VALET_SERVER_DOMAIN_AUDIT_KIND_H_
#define VALET_SERVER_DOMAIN_AUDIT_KIND_H_

#include <iosfwd>
#include <optional>
#include <string_view>

namespace valet {

// clang-format off: grouped, as the name table in audit_kind.cc
enum class AuditKind {
  // The ledger's own rows (rules.h).
  kEnter, kResync, kRequest, kGrant, kWait, kDeny, kWithdraw, kArrive, kRelease, kStop,
  kQuarantine, kInDoubt, kLeave, kBlock, kUnblock, kForceRelease, kDeadlock, kStall,
  kCloseGrants, kOccupy, kHandoff, kCut, kKeep, kPause, kResume,
  // Events: the RPC layer's.
  kException, kOffPathConflict, kDuplicateRefused, kTakeover,
  kShutdown,  // the drain's row before the manager wrote shutdown_begin; old logs only
  // Events: the parking manager's.
  kDropoff, kDropoffWait, kDispatch, kDispatchFailed, kMissionDone, kMissionCancelled,
  kHandover, kChargeStart, kCharged, kLeaveFailed, kPickupRequest, kPickupQueued,
  kPickupCancelled, kMakeRoom, kMakeRoomFailed, kManagerResumed, kShutdownBegin, kShutdownDone,
};
// clang-format on

// "grant", "in_doubt", ...: the name stored in the log and shown to people.
std::string_view AuditKindName(AuditKind kind);
std::optional<AuditKind> ParseAuditKind(std::string_view name);

// Whether rows of this kind are the ledger's own, which Ledger::Record
// may not write: the replay would take them for changes of the holds.
bool IsLedgerKind(AuditKind kind);

// The name, for test failures and debugging output.
std::ostream& operator<<(std::ostream& out, AuditKind kind);

// Every name, comma-separated, for an error that says what would be valid.
std::string_view AuditKindNames();

}  // namespace valet

#endif  // VALET_SERVER_DOMAIN_AUDIT_KIND_H_
