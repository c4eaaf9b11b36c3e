#include "server/ledger/txn.h"

#include <algorithm>
#include <cassert>

#include "server/audit/audit_chain.h"

namespace valet {

AuditSeq Txn::Audit(AuditFields f, std::vector<VertexId> path) {
  AuditRecord row;
  row.seq = state_.last_seq + 1;
  row.at_ms = now_ms_;
  row.kind = f.kind;
  row.car_id = std::move(f.car_id);
  row.vertex_id = f.vertex_id;
  row.grant_id = f.grant_id;
  row.request_id = f.request_id;
  row.detail = std::move(f.detail);
  row.path = std::move(path);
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
  state_.PutHold(hold);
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
  assert(state_.FindHold(hold.vertex_id) != nullptr &&
         state_.FindHold(hold.vertex_id)->holder == hold.holder);
  state_.PutHold(hold);
  if (auto inserted = Pending(change_.insert_holds, hold.vertex_id);
      inserted != change_.insert_holds.end()) {
    *inserted = std::move(hold);
    return;
  }
  change_.update_holds.push_back(std::move(hold));
}

void Txn::EraseHold(VertexId vertex) {
  const HoldRecord* held = state_.FindHold(vertex);
  assert(held != nullptr);
  std::erase_if(change_.update_holds, [&](const HoldRecord& h) { return h.vertex_id == vertex; });
  if (auto inserted = Pending(change_.insert_holds, vertex); inserted != change_.insert_holds.end()) {
    change_.insert_holds.erase(inserted);  // never stored: nothing to erase
  } else {
    change_.erase_holds.push_back(*held);
  }
  state_.EraseHold(vertex);
}

void Txn::PutCar(CarRecord car) {
  state_.PutCar(car);
  change_.put_cars.push_back(std::move(car));
}

void Txn::PutGrant(GrantRecord grant) {
  state_.PutGrant(grant);
  change_.put_grants.push_back(std::move(grant));
}

void Txn::PutRequest(RequestRecord request) {
  state_.PutRequest(request);
  change_.put_requests.push_back(std::move(request));
}

}  // namespace valet
