// The rows of the lot's state as plain values: cars, grants, holds,
// requests, the audit log and the parking manager's missions. The ledger and
// the manager decide; a Store (server/store/) only persists these records,
// and the audit (server/audit/) checks them, so none of them knows SQL.
#ifndef VALET_SERVER_DOMAIN_RECORDS_H_
#define VALET_SERVER_DOMAIN_RECORDS_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "server/domain/audit_kind.h"
#include "server/domain/ids.h"

namespace valet {

enum class HoldKind { kReserved, kOccupied, kQuarantined, kBlocked };
std::string_view HoldKindName(HoldKind kind);
std::optional<HoldKind> ParseHoldKind(std::string_view name);

enum class GrantState { kActive, kDone, kRevoked };
std::string_view GrantStateName(GrantState state);

enum class RequestState { kWaiting, kGranted, kWithdrawn };
std::string_view RequestStateName(RequestState state);

struct CarRecord {
  std::string car_id;
  Epoch epoch = 1;
  bool lost = false;
  bool active = true;
  std::optional<RobotId> robot_id;  // the robot its last hello named; unset: not known
  bool in_doubt = false;            // its position is in doubt until it resyncs (rules.h)
  bool operator==(const CarRecord&) const = default;
};

struct GrantRecord {
  GrantId grant_id = 0;
  std::string car_id;
  Epoch epoch = 0;
  std::vector<VertexId> path;  // path[0] is where the car stood
  GrantState state = GrantState::kActive;
  AuditSeq granted_seq = 0;
  std::optional<RequestId> request_id;  // the request it answers (migration 0005)
  bool operator==(const GrantRecord&) const = default;
};

struct HoldRecord {
  VertexId vertex_id = 0;
  std::string holder;
  HoldKind kind = HoldKind::kReserved;
  std::optional<GrantId> grant_id;
  AuditSeq since_seq = 0;
  bool operator==(const HoldRecord&) const = default;
};

struct RequestRecord {
  RequestId request_id = 0;
  std::string car_id;
  std::vector<VertexId> path;
  RequestState state = RequestState::kWaiting;
  std::optional<GrantId> grant_id;
  AuditSeq requested_seq = 0;
  bool operator==(const RequestRecord&) const = default;
};

struct AuditRecord {
  AuditSeq seq = 0;
  std::int64_t at_ms = 0;
  AuditKind kind = AuditKind::kEnter;
  std::optional<std::string> car_id;
  std::optional<VertexId> vertex_id;
  std::optional<GrantId> grant_id;
  std::optional<RequestId> request_id;
  std::string detail;
  // The path the row is about (migration 0006): a request's or a grant's
  // whole path, the part a cut or a stop leaves. Empty for other rows, and
  // for rows written before it, whose detail says "path=" instead.
  std::vector<VertexId> path;
  std::string prev_hash;
  std::string hash;
  bool operator==(const AuditRecord&) const = default;
};

// The parking manager's durable state (migration 0004, issue 16): the
// mission of each car that is on one or waits for one, and the pick-up
// queue. The manager decides; these are its rows. Parked, charging and
// charged cars have none: where they stand says it, and they are re-adopted
// when they reconnect.
struct MissionRecord {
  std::string car_id;
  std::string phase;                      // the manager's PhaseName: awaiting_space, to_parking, ...
  std::optional<VertexId> target;         // the mission's target, if it has one
  std::optional<std::int64_t> pickup_id;  // the pick-up request it serves
  std::optional<std::string> pickup_car;  // that request's named car; nullopt: any car
  AuditSeq since_seq = 0;                 // the audit row written with it (set by the ledger)
  bool operator==(const MissionRecord&) const = default;
};

struct PickupRecord {
  std::int64_t pickup_id = 0;          // as in the audit log ("pickup=N"); the queue's order
  std::optional<std::string> car_id;   // the car asked for; nullopt: any ready car
  bool operator==(const PickupRecord&) const = default;
};

// What changed in the manager's state, written in one transaction with the
// audit row that records it.
struct ManagerChange {
  std::vector<MissionRecord> put_missions;  // insert or replace, by car
  std::vector<std::string> erase_missions;  // by car
  std::vector<PickupRecord> put_pickups;    // insert or replace, by id
  std::vector<std::int64_t> erase_pickups;  // by id
  std::optional<std::int64_t> last_pickup_id;  // ids never repeat, even after the queue empties

  bool empty() const {
    return put_missions.empty() && erase_missions.empty() && put_pickups.empty() &&
           erase_pickups.empty() && !last_pickup_id;
  }
};

// The manager's state as last committed, for its resumption at start.
struct ManagerImage {
  std::vector<MissionRecord> missions;  // by since_seq: oldest first
  std::vector<PickupRecord> pickups;    // by pickup_id: the queue's order
  std::int64_t last_pickup_id = 0;
};

// "1,6,10" <-> {1, 6, 10}
std::string FormatPath(const std::vector<VertexId>& path);
std::optional<std::vector<VertexId>> ParsePath(std::string_view text);

}  // namespace valet

#endif  // VALET_SERVER_DOMAIN_RECORDS_H_
