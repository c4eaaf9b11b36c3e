#include "server/ledger/ledger_state.h"

#include "server/audit/audit_chain.h"

namespace valet {

LedgerState LedgerState::FromImage(const LedgerImage& image) {
  LedgerState s;
  for (const HoldRecord& h : image.holds) {
    s.holds.emplace(h.vertex_id, h);
    s.holds_by_holder[h.holder].insert(h.vertex_id);
  }
  for (const CarRecord& c : image.cars) s.cars.emplace(c.car_id, c);
  for (const GrantRecord& g : image.active_grants) s.active_grants.emplace(g.grant_id, g);
  for (const RequestRecord& r : image.waiting_requests) s.waiting.emplace(r.request_id, r);
  s.last_seq = image.last_audit ? image.last_audit->seq : 0;
  s.last_hash = image.last_audit ? image.last_audit->hash : GenesisHash();
  s.last_grant_id = image.max_grant_id;
  s.last_request_id = image.max_request_id;
  return s;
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
  // A car has at most one active grant, and few grants are active at once.
  for (const auto& [id, g] : active_grants) {
    if (g.car_id == car_id) return &g;
  }
  return nullptr;
}

const RequestRecord* LedgerState::WaitingOf(const std::string& car_id) const {
  for (const auto& [id, r] : waiting) {
    if (r.car_id == car_id) return &r;
  }
  return nullptr;
}

const std::set<VertexId>& LedgerState::HoldsOf(const std::string& holder) const {
  static const std::set<VertexId> kNone;
  auto it = holds_by_holder.find(holder);
  return it == holds_by_holder.end() ? kNone : it->second;
}

}  // namespace valet
