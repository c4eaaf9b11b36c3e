#include "server/ledger/txn.h"

#include <algorithm>
#include <cassert>

#include "server/audit/audit_chain.h"

namespace valet {

AuditSeq Txn::Audit(AuditFields f) {
  AuditRecord row;
  row.seq = state_.last_seq + 1;
  row.at_ms = now_ms_;
  row.kind = std::move(f.kind);
  row.car_id = std::move(f.car_id);
  row.vertex_id = f.vertex_id;
  row.grant_id = f.grant_id;
  row.request_id = f.request_id;
  row.detail = std::move(f.detail);
  row.prev_hash = state_.last_hash;
  row.hash = ChainHash(row.prev_hash, row);
  state_.last_seq = row.seq;
  state_.last_hash = row.hash;
  change_.audit.push_back(std::move(row));
  return state_.last_seq;
}

void Txn::SaveManager(ManagerChange change, AuditSeq since) {
  for (MissionRecord& m : change.put_missions) m.since_seq = since;
  change_.manager = std::move(change);
}

void Txn::InsertHold(HoldRecord hold) {
  assert(state_.holds.count(hold.vertex_id) == 0 && "InsertHold over an existing hold");
  state_.holds_by_holder[hold.holder].insert(hold.vertex_id);
  state_.holds.emplace(hold.vertex_id, hold);
  change_.insert_holds.push_back(std::move(hold));
}

// The store applies a change's erases, then its updates, then its inserts
// (records.h). So that any sequence of operations on one vertex within one
// transaction (granted, then cut, in one Settle; handed over, then cut) comes
// out right, a hold inserted in this change is updated or erased in place.
namespace {
std::vector<HoldRecord>::iterator Pending(std::vector<HoldRecord>& holds, VertexId vertex) {
  return std::find_if(holds.begin(), holds.end(),
                      [&](const HoldRecord& h) { return h.vertex_id == vertex; });
}
}  // namespace

void Txn::UpdateHold(HoldRecord hold) {
  auto it = state_.holds.find(hold.vertex_id);
  assert(it != state_.holds.end() && it->second.holder == hold.holder);
  it->second = hold;
  if (auto inserted = Pending(change_.insert_holds, hold.vertex_id);
      inserted != change_.insert_holds.end()) {
    *inserted = std::move(hold);
    return;
  }
  change_.update_holds.push_back(std::move(hold));
}

void Txn::EraseHold(VertexId vertex) {
  auto it = state_.holds.find(vertex);
  assert(it != state_.holds.end());
  auto by = state_.holds_by_holder.find(it->second.holder);
  by->second.erase(vertex);
  if (by->second.empty()) state_.holds_by_holder.erase(by);
  std::erase_if(change_.update_holds, [&](const HoldRecord& h) { return h.vertex_id == vertex; });
  if (auto inserted = Pending(change_.insert_holds, vertex); inserted != change_.insert_holds.end()) {
    change_.insert_holds.erase(inserted);  // never stored: nothing to erase
  } else {
    change_.erase_holds.push_back(it->second);
  }
  state_.holds.erase(it);
}

void Txn::PutCar(CarRecord car) {
  state_.cars[car.car_id] = car;
  change_.put_cars.push_back(std::move(car));
}

void Txn::PutGrant(GrantRecord grant) {
  if (grant.state == GrantState::kActive) {
    state_.active_grants[grant.grant_id] = grant;
  } else {
    state_.active_grants.erase(grant.grant_id);
  }
  change_.put_grants.push_back(std::move(grant));
}

void Txn::PutRequest(RequestRecord request) {
  if (request.state == RequestState::kWaiting) {
    state_.waiting[request.request_id] = request;
  } else {
    state_.waiting.erase(request.request_id);
  }
  change_.put_requests.push_back(std::move(request));
}

}  // namespace valet
