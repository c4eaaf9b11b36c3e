#include "server/rpc/convert.h"

#include <algorithm>

namespace valet::rpc {

// The cast below is the whole mapping: every Code has its grpc::StatusCode's number.
#define VALET_SAME_CODE(ours, theirs) \
  static_assert(static_cast<int>(Code::ours) == static_cast<int>(grpc::StatusCode::theirs))
VALET_SAME_CODE(kOk, OK);
VALET_SAME_CODE(kCancelled, CANCELLED);
VALET_SAME_CODE(kInvalidArgument, INVALID_ARGUMENT);
VALET_SAME_CODE(kDeadlineExceeded, DEADLINE_EXCEEDED);
VALET_SAME_CODE(kNotFound, NOT_FOUND);
VALET_SAME_CODE(kAlreadyExists, ALREADY_EXISTS);
VALET_SAME_CODE(kPermissionDenied, PERMISSION_DENIED);
VALET_SAME_CODE(kResourceExhausted, RESOURCE_EXHAUSTED);
VALET_SAME_CODE(kFailedPrecondition, FAILED_PRECONDITION);
VALET_SAME_CODE(kAborted, ABORTED);
VALET_SAME_CODE(kOutOfRange, OUT_OF_RANGE);
VALET_SAME_CODE(kInternal, INTERNAL);
VALET_SAME_CODE(kUnavailable, UNAVAILABLE);
VALET_SAME_CODE(kDataLoss, DATA_LOSS);
VALET_SAME_CODE(kUnauthenticated, UNAUTHENTICATED);
#undef VALET_SAME_CODE

grpc::Status ToGrpc(const Status& status) {
  if (status.ok()) return grpc::Status::OK;
  return {static_cast<grpc::StatusCode>(static_cast<int>(status.code())), status.message()};
}

v1::Role ToProto(Role role) {
  switch (role) {
    case Role::kNone: return v1::ROLE_NONE;
    case Role::kDropoff: return v1::ROLE_DROPOFF;
    case Role::kPickup: return v1::ROLE_PICKUP;
    case Role::kCharging: return v1::ROLE_CHARGING;
    case Role::kParking: return v1::ROLE_PARKING;
  }
  return v1::ROLE_UNSPECIFIED;
}

std::optional<Role> FromProto(v1::Role role) {
  switch (role) {
    case v1::ROLE_NONE: return Role::kNone;
    case v1::ROLE_DROPOFF: return Role::kDropoff;
    case v1::ROLE_PICKUP: return Role::kPickup;
    case v1::ROLE_CHARGING: return Role::kCharging;
    case v1::ROLE_PARKING: return Role::kParking;
    default: return std::nullopt;
  }
}

v1::VertexState ToProto(HoldKind kind) {
  switch (kind) {
    case HoldKind::kReserved: return v1::VERTEX_RESERVED;
    case HoldKind::kOccupied: return v1::VERTEX_OCCUPIED;
    case HoldKind::kQuarantined: return v1::VERTEX_QUARANTINED;
    case HoldKind::kBlocked: return v1::VERTEX_BLOCKED;
  }
  return v1::VERTEX_STATE_UNSPECIFIED;
}

void ToProto(const Policy& p, v1::Policy* out) {
  out->set_battery_low(p.battery_low);
  out->set_battery_charged(p.battery_charged);
  out->set_obstruction_timeout_s(p.obstruction_timeout_s);
  out->set_heartbeat_timeout_s(p.heartbeat_timeout_s);
  out->set_vertex_radius(p.vertex_radius);
  out->set_ir_obstruction_threshold(p.ir_obstruction_threshold);
  out->set_max_wheel_speed(p.max_wheel_speed);
  out->set_max_deviation(p.max_deviation);
  out->set_one_way_lanes(p.one_way_lanes);
  out->set_pipelining(p.pipelining);
}

void ToProto(const GrantRecord& grant, const std::vector<HoldRecord>& holds, v1::Grant* out) {
  out->set_grant_id(grant.grant_id);
  out->set_car_id(grant.car_id);
  out->set_epoch(grant.epoch);
  for (VertexId v : grant.path) out->add_path(v);
  for (std::size_t i = 1; i < grant.path.size(); ++i) {
    auto h = std::find_if(holds.begin(), holds.end(),
                          [&](const HoldRecord& r) { return r.vertex_id == grant.path[i]; });
    // Ahead = still reserved for this car; a vertex it occupies is reached.
    if (h != holds.end() && h->holder == grant.car_id && h->kind == HoldKind::kReserved) {
      out->add_ahead(grant.path[i]);
    }
  }
  // Claims (F2): beyond the last vertex the car occupies, the ones it does
  // not hold yet; the one holding it is the car ahead.
  std::size_t front = 0;
  for (std::size_t i = 0; i < grant.path.size(); ++i) {
    auto h = std::find_if(holds.begin(), holds.end(),
                          [&](const HoldRecord& r) { return r.vertex_id == grant.path[i]; });
    if (h != holds.end() && h->holder == grant.car_id && h->kind == HoldKind::kOccupied) front = i;
  }
  for (std::size_t i = front + 1; i < grant.path.size(); ++i) {
    auto h = std::find_if(holds.begin(), holds.end(),
                          [&](const HoldRecord& r) { return r.vertex_id == grant.path[i]; });
    if (h != holds.end() && h->holder == grant.car_id) continue;
    v1::Claim* c = out->add_claims();
    c->set_vertex_id(grant.path[i]);
    if (h != holds.end()) c->set_after(h->holder);
  }
}

void ToProto(const Grant& grant, v1::Grant* out) {
  out->set_grant_id(grant.grant_id);
  out->set_car_id(grant.car_id);
  out->set_epoch(grant.epoch);
  for (VertexId v : grant.path) out->add_path(v);
  for (std::size_t i = 1; i < grant.path.size(); ++i) {
    const bool claimed = std::any_of(grant.claims.begin(), grant.claims.end(),
                                     [&](const Claim& c) { return c.vertex == grant.path[i]; });
    if (!claimed) out->add_ahead(grant.path[i]);
  }
  for (const Claim& c : grant.claims) {
    v1::Claim* out_claim = out->add_claims();
    out_claim->set_vertex_id(c.vertex);
    out_claim->set_after(c.after);
  }
}

v1::ServerCommand NavigateCommand(const Grant& grant, const std::string& reason) {
  v1::ServerCommand cmd;
  ToProto(grant, cmd.mutable_navigate()->mutable_grant());
  cmd.mutable_navigate()->set_reason(reason);
  return cmd;
}

v1::ServerCommand ClearedCommand(const HandOff& handoff) {
  v1::ServerCommand cmd;
  v1::Cleared* out = cmd.mutable_cleared();
  out->set_grant_id(handoff.grant_id);
  out->set_vertex_id(handoff.vertex);
  out->set_from(handoff.from);
  return cmd;
}

v1::ServerCommand CutCommand(const Cut& cut) {
  v1::ServerCommand cmd;
  v1::GrantCut* out = cmd.mutable_cut();
  v1::Grant* g = out->mutable_grant();
  g->set_grant_id(cut.grant_id);
  g->set_car_id(cut.car_id);
  for (VertexId v : cut.path) g->add_path(v);
  out->set_before(cut.before);
  out->set_requeued_request_id(cut.requeued.value_or(0));
  out->set_reason(cut.reason);
  return cmd;
}

void ToProto(const Conflict& c, v1::Conflict* out) {
  out->set_vertex_id(c.vertex);
  out->set_holder(c.holder);
  if (c.kind) out->set_hold_kind(std::string(HoldKindName(*c.kind)));
  if (c.queued_behind) out->set_queued_behind_request_id(*c.queued_behind);
  out->set_description(c.Describe());
}

void ToProto(const AuditRecord& row, v1::AuditEvent* out) {
  out->set_seq(row.seq);
  out->set_at_ms(row.at_ms);
  out->set_kind(std::string(AuditKindName(row.kind)));
  if (row.car_id) out->set_car_id(*row.car_id);
  if (row.vertex_id) out->set_vertex_id(*row.vertex_id);
  if (row.grant_id) out->set_grant_id(*row.grant_id);
  if (row.request_id) out->set_request_id(*row.request_id);
  out->set_detail(row.detail);
  out->set_prev_hash(row.prev_hash);
  out->set_hash(row.hash);
  for (VertexId v : row.path) out->add_path(v);
}


}  // namespace valet::rpc
