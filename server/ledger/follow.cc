#include "server/ledger/follow.h"

#include <algorithm>

namespace valet::follow {
namespace {

std::string V(VertexId v) { return std::to_string(v); }

bool OnPath(const GrantRecord& g, VertexId v) {
  return std::find(g.path.begin(), g.path.end(), v) != g.path.end();
}

}  // namespace

std::size_t Front(const LedgerState& s, const GrantRecord& g) {
  std::optional<std::size_t> furthest;  // occupied or quarantined
  std::optional<std::size_t> latest;    // occupied, reached last
  AuditSeq latest_seq = 0;
  bool in_doubt = false;
  std::optional<std::size_t> first_reserved;
  for (std::size_t i = 0; i < g.path.size(); ++i) {
    const HoldRecord* h = s.FindHold(g.path[i]);
    if (h == nullptr || h->holder != g.car_id) continue;
    if (h->kind == HoldKind::kReserved) {
      if (!first_reserved) first_reserved = i;
      continue;
    }
    furthest = i;
    if (h->kind == HoldKind::kQuarantined) in_doubt = true;
    if (h->kind == HoldKind::kOccupied && (!latest || h->since_seq > latest_seq)) {
      latest = i;
      latest_seq = h->since_seq;
    }
  }
  // A vertex occupied since an earlier grant may lie ahead on this one (R6):
  // the robot is on the one it reached last. Quarantined holds say nothing
  // of the order: the furthest is taken, so nothing behind it is claimed.
  if (latest && !in_doubt) return *latest;
  if (furthest) return *furthest;
  if (first_reserved) return *first_reserved == 0 ? 0 : *first_reserved - 1;
  return g.path.empty() ? 0 : g.path.size() - 1;
}

std::vector<VertexId> ComputeClaims(const LedgerState& s, const GrantRecord& g) {
  std::vector<VertexId> out;
  for (std::size_t i = Front(s, g) + 1; i < g.path.size(); ++i) {
    const HoldRecord* h = s.FindHold(g.path[i]);
    if (h == nullptr || h->holder != g.car_id) out.push_back(g.path[i]);
  }
  return out;
}

std::vector<VertexId> ClaimsOf(const LedgerState& s, const GrantRecord& g) {
  auto it = s.claims().find(g.grant_id);
  return it == s.claims().end() ? std::vector<VertexId>{} : it->second;
}

const Queues& ClaimQueues(const LedgerState& s) {
  static const Queues kNone;
  return s.pipelining ? s.claim_queues() : kNone;
}

std::optional<std::string> WhyNotLeading(const LedgerState& s, const HoldRecord& h,
                                         GrantId follower) {
  const std::string v = V(h.vertex_id);
  if (h.kind == HoldKind::kBlocked || h.holder == kOperatorHolder) {
    return "vertex " + v + " is blocked by an operator";
  }
  if (s.paused.count(h.holder) > 0) return h.holder + " is paused by an operator";
  if (h.kind == HoldKind::kQuarantined) {
    const CarRecord* car = s.FindCar(h.holder);
    return car != nullptr && !car->lost
               ? h.holder + "'s position is in doubt (vertex " + v + " is quarantined)"
               : h.holder + " is lost (vertex " + v + " is quarantined)";
  }
  if (const GrantRecord* g = s.ActiveGrantOf(h.holder); g != nullptr && OnPath(*g, h.vertex_id)) {
    if (g->grant_id > follower) {
      return h.holder + "'s grant " + std::to_string(g->grant_id) + " passes " + v +
             " again, after grant " + std::to_string(follower);
    }
    if (g->path.back() == h.vertex_id) {
      return "vertex " + v + " is the end of " + h.holder + "'s grant " +
             std::to_string(g->grant_id);
    }
    return std::nullopt;  // it drives through
  }
  // A trailing hold: reached on an earlier grant, and its car has since
  // reached another vertex, so its robot is leaving this one's radius.
  if (h.kind == HoldKind::kOccupied && h.grant_id && *h.grant_id < follower) {
    for (VertexId other : s.HoldsOf(h.holder)) {
      const HoldRecord* o = s.FindHold(other);
      if (o->kind == HoldKind::kOccupied && o->since_seq > h.since_seq) return std::nullopt;
    }
  }
  return h.holder + " stands on " + v + " with no grant through it";
}

std::string Leader(const LedgerState& s, const Queues& queues, VertexId vertex,
                   GrantId follower) {
  auto q = queues.find(vertex);
  if (q != queues.end()) {
    std::optional<GrantId> ahead;
    for (GrantId id : q->second) {
      if (id >= follower) break;
      ahead = id;
    }
    if (ahead) return s.active_grants.at(*ahead).car_id;
  }
  const HoldRecord* h = s.FindHold(vertex);
  return h == nullptr ? std::string() : h->holder;
}

std::map<std::string, std::set<std::string>> FollowEdges(const LedgerState& s) {
  std::map<std::string, std::set<std::string>> out;
  for (const auto& [v, queue] : ClaimQueues(s)) {
    const HoldRecord* h = s.FindHold(v);
    const GrantRecord* leading = h == nullptr ? nullptr : s.ActiveGrantOf(h->holder);
    const bool drives = leading != nullptr && OnPath(*leading, v);
    for (std::size_t k = 0; k < queue.size(); ++k) {
      const std::string& car = s.active_grants.at(queue[k]).car_id;
      if (drives) out[car].insert(h->holder);
      for (std::size_t j = 0; j < k; ++j) out[car].insert(s.active_grants.at(queue[j]).car_id);
    }
  }
  return out;
}

}  // namespace valet::follow
