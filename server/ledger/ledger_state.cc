#include "server/ledger/ledger_state.h"

#include <algorithm>

#include "server/audit/audit_chain.h"
#include "server/ledger/follow.h"

namespace valet {

LedgerState LedgerState::FromImage(const LedgerImage& image) {
  LedgerState s;
  // Grants first, so each hold put after refreshes the grants through it.
  for (const GrantRecord& g : image.active_grants) s.PutGrant(g);
  for (const HoldRecord& h : image.holds) s.PutHold(h);
  for (const CarRecord& c : image.cars) s.PutCar(c);
  for (const RequestRecord& r : image.waiting_requests) s.PutRequest(r);
  s.last_seq = image.last_audit ? image.last_audit->seq : 0;
  s.last_hash = image.last_audit ? image.last_audit->hash : GenesisHash();
  s.last_grant_id = image.max_grant_id;
  s.last_request_id = image.max_request_id;
  return s;
}

void LedgerState::PutHold(HoldRecord h) {
  const VertexId vertex = h.vertex_id;
  auto it = holds.find(vertex);
  if (it != holds.end()) {
    if (it->second.holder != h.holder) {
      auto by = holds_by_holder.find(it->second.holder);
      by->second.erase(vertex);
      if (by->second.empty()) holds_by_holder.erase(by);
    }
    if (it->second.kind == HoldKind::kReserved) --reserved_by_holder_[it->second.holder];
    it->second = std::move(h);
  } else {
    it = holds.emplace(vertex, std::move(h)).first;
  }
  holds_by_holder[it->second.holder].insert(vertex);
  if (it->second.kind == HoldKind::kReserved) ++reserved_by_holder_[it->second.holder];
  RefreshClaimsThrough(vertex);
}

void LedgerState::EraseHold(VertexId vertex) {
  auto it = holds.find(vertex);
  if (it == holds.end()) return;
  auto by = holds_by_holder.find(it->second.holder);
  by->second.erase(vertex);
  if (by->second.empty()) holds_by_holder.erase(by);
  if (it->second.kind == HoldKind::kReserved) {
    auto r = reserved_by_holder_.find(it->second.holder);
    if (--r->second == 0) reserved_by_holder_.erase(r);
  }
  holds.erase(it);
  RefreshClaimsThrough(vertex);
}

void LedgerState::PutGrant(GrantRecord grant) {
  const GrantId id = grant.grant_id;
  if (auto old = active_grants.find(id); old != active_grants.end()) {
    for (VertexId v : old->second.path) {
      auto through = grants_through_.find(v);
      through->second.erase(id);
      if (through->second.empty()) grants_through_.erase(through);
    }
    auto mine = grants_of_car_.find(old->second.car_id);
    mine->second.erase(id);
    if (mine->second.empty()) grants_of_car_.erase(mine);
    auto to = grants_to_.find(old->second.path.back());
    to->second.erase(id);
    if (to->second.empty()) grants_to_.erase(to);
    active_grants.erase(old);
  }
  if (grant.state == GrantState::kActive) {
    for (VertexId v : grant.path) grants_through_[v].insert(id);
    grants_of_car_[grant.car_id].insert(id);
    grants_to_[grant.path.back()].insert(id);
    active_grants.emplace(id, std::move(grant));
  }
  RefreshClaims(id);
}

void LedgerState::PutRequest(RequestRecord request) {
  const RequestId id = request.request_id;
  if (auto old = waiting.find(id); old != waiting.end()) {
    auto mine = requests_of_car_.find(old->second.car_id);
    mine->second.erase(id);
    if (mine->second.empty()) requests_of_car_.erase(mine);
    auto to = requests_to_.find(old->second.path.back());
    to->second.erase(id);
    if (to->second.empty()) requests_to_.erase(to);
    waiting.erase(old);
  }
  if (request.state == RequestState::kWaiting) {
    requests_of_car_[request.car_id].insert(id);
    requests_to_[request.path.back()].insert(id);
    waiting.emplace(id, std::move(request));
  }
}

void LedgerState::RefreshClaimsThrough(VertexId vertex) {
  auto through = grants_through_.find(vertex);
  if (through == grants_through_.end()) return;
  for (GrantId id : through->second) RefreshClaims(id);
}

void LedgerState::RefreshClaims(GrantId id) {
  if (auto old = claims_.find(id); old != claims_.end()) {
    for (VertexId v : old->second) {
      auto queue = claim_queues_.find(v);
      std::erase(queue->second, id);
      if (queue->second.empty()) claim_queues_.erase(queue);
    }
    claims_.erase(old);
  }
  auto grant = active_grants.find(id);
  if (grant == active_grants.end()) return;
  std::vector<VertexId> now = follow::ComputeClaims(*this, grant->second);
  if (now.empty()) return;
  for (VertexId v : now) {
    std::vector<GrantId>& queue = claim_queues_[v];
    queue.insert(std::upper_bound(queue.begin(), queue.end(), id), id);
  }
  claims_.emplace(id, std::move(now));
}

const HoldRecord* LedgerState::FindHold(VertexId vertex) const {
  auto it = holds.find(vertex);
  return it == holds.end() ? nullptr : &it->second;
}

const CarRecord* LedgerState::FindCar(const std::string& car_id) const {
  auto it = cars.find(car_id);
  return it == cars.end() ? nullptr : &it->second;
}

const GrantRecord* LedgerState::ActiveGrantOf(const std::string& car_id) const {
  auto it = grants_of_car_.find(car_id);
  return it == grants_of_car_.end() ? nullptr : &active_grants.at(*it->second.begin());
}

const RequestRecord* LedgerState::WaitingOf(const std::string& car_id) const {
  auto it = requests_of_car_.find(car_id);
  return it == requests_of_car_.end() ? nullptr : &waiting.at(*it->second.begin());
}

const std::set<VertexId>& LedgerState::HoldsOf(const std::string& holder) const {
  static const std::set<VertexId> kNone;
  auto it = holds_by_holder.find(holder);
  return it == holds_by_holder.end() ? kNone : it->second;
}

bool LedgerState::HoldsReserved(const std::string& car_id) const {
  auto it = reserved_by_holder_.find(car_id);
  return it != reserved_by_holder_.end() && it->second > 0;
}

const std::set<GrantId>& LedgerState::GrantsTo(VertexId target) const {
  static const std::set<GrantId> kNone;
  auto it = grants_to_.find(target);
  return it == grants_to_.end() ? kNone : it->second;
}

const std::set<RequestId>& LedgerState::RequestsTo(VertexId target) const {
  static const std::set<RequestId> kNone;
  auto it = requests_to_.find(target);
  return it == requests_to_.end() ? kNone : it->second;
}

std::string LedgerState::CheckIndexes() const {
  LedgerState fresh;
  for (const auto& [id, g] : active_grants) fresh.PutGrant(g);
  for (const auto& [v, h] : holds) fresh.PutHold(h);
  for (const auto& [id, r] : waiting) fresh.PutRequest(r);
  std::string out;
  auto differs = [&](bool same, const char* what) {
    if (!same) out += std::string(out.empty() ? "" : "; ") + what + " differs from the records";
  };
  differs(fresh.holds_by_holder == holds_by_holder, "holds_by_holder");
  differs(fresh.grants_of_car_ == grants_of_car_, "the grants of each car");
  differs(fresh.requests_of_car_ == requests_of_car_, "the requests of each car");
  std::unordered_map<std::string, int> reserved = reserved_by_holder_;
  std::erase_if(reserved, [](const auto& entry) { return entry.second == 0; });
  differs(fresh.reserved_by_holder_ == reserved, "the reserved holds of each car");
  differs(fresh.grants_through_ == grants_through_, "the grants through each vertex");
  differs(fresh.grants_to_ == grants_to_, "the grants to each target");
  differs(fresh.requests_to_ == requests_to_, "the requests to each target");
  // Claims are recomputed from scratch, not from the index's own refreshes.
  std::map<GrantId, std::vector<VertexId>> claims;
  std::map<VertexId, std::vector<GrantId>> queues;
  for (const auto& [id, g] : active_grants) {
    std::vector<VertexId> c = follow::ComputeClaims(*this, g);
    for (VertexId v : c) queues[v].push_back(id);  // ascending id
    if (!c.empty()) claims.emplace(id, std::move(c));
  }
  differs(claims == claims_, "the claims of each grant");
  differs(queues == claim_queues_, "the claim queues");
  return out;
}

}  // namespace valet
