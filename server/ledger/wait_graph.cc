#include "server/ledger/wait_graph.h"

#include "server/ledger/follow.h"

namespace valet {

WaitGraph::WaitGraph(const LedgerState& state) : state_(state) {
  for (const auto& [vertex, h] : state.holds) {
    if (h.kind == HoldKind::kReserved) moving_.insert(h.holder);
  }
  // A follower drives as soon as what it claims is handed over (F5).
  for (const auto& [v, queue] : follow::ClaimQueues(state)) {
    for (GrantId id : queue) moving_.insert(state.active_grants.at(id).car_id);
  }
  const GrantId next_grant = state.last_grant_id + 1;
  std::unordered_map<std::string, RequestId> request_of;
  for (const auto& [id, w] : state.waiting) request_of[w.car_id] = id;

  // Least fixed point: a request becomes live once every foreign holder of
  // its path is moving or waits with a request already known to be live.
  // Each pass adds at least one request or ends, so at most |waiting| passes.
  bool changed = true;
  while (changed) {
    changed = false;
    for (const auto& [id, w] : state.waiting) {
      if (live_.count(id) > 0) continue;
      const HoldRecord* start = state.FindHold(w.path.front());
      if (start == nullptr || start->holder != w.car_id) continue;  // cannot be granted
      bool live = true;
      for (std::size_t i = 1; i < w.path.size() && live; ++i) {
        const HoldRecord* h = state.FindHold(w.path[i]);
        if (h == nullptr || h->holder == w.car_id) continue;
        if (h->kind == HoldKind::kBlocked || h->kind == HoldKind::kQuarantined ||
            h->holder == kOperatorHolder) {
          live = false;
        } else if (state.pipelining && !follow::WhyNotLeading(state, *h, next_grant)) {
          continue;  // it can be followed: its car is leaving it (F1)
        } else if (moving_.count(h->holder) == 0) {
          auto r = request_of.find(h->holder);
          live = r != request_of.end() && live_.count(r->second) > 0;
        }
      }
      if (live) {
        live_.insert(id);
        changed = true;
      }
    }
  }

  for (const auto& [id, w] : state.waiting) {
    for (std::size_t i = 1; i < w.path.size(); ++i) wanted_[w.path[i]].push_back(id);
  }
  for (const auto& [id, w] : state.waiting) {
    std::set<std::string>& out = edges_[w.car_id];
    for (std::size_t i = 1; i < w.path.size(); ++i) {
      const HoldRecord* h = state.FindHold(w.path[i]);
      if (h != nullptr && h->holder != w.car_id && h->holder != kOperatorHolder) {
        out.insert(h->holder);
      }
    }
    for (RequestId earlier : EarlierSharing(w.path, id, w.car_id)) {
      out.insert(state.waiting.at(earlier).car_id);
    }
  }
}

std::vector<RequestId> WaitGraph::EarlierSharing(const std::vector<VertexId>& path,
                                                 RequestId before,
                                                 const std::string& car) const {
  std::set<RequestId> found;
  for (std::size_t i = 1; i < path.size(); ++i) {
    auto it = wanted_.find(path[i]);
    if (it == wanted_.end()) continue;
    for (RequestId id : it->second) {
      if (id >= before) break;
      if (live_.count(id) > 0 && state_.waiting.at(id).car_id != car) found.insert(id);
    }
  }
  return {found.begin(), found.end()};
}

bool WaitGraph::Reaches(const std::string& waiter, const std::string& car) const {
  auto memo = reach_.find(waiter);
  if (memo == reach_.end()) {
    std::set<std::string> seen;
    std::vector<std::string> frontier = {waiter};
    while (!frontier.empty()) {
      const std::string at = frontier.back();
      frontier.pop_back();
      auto edges = edges_.find(at);
      if (edges == edges_.end()) continue;  // not waiting: waits for nobody
      for (const std::string& next : edges->second) {
        if (seen.insert(next).second) frontier.push_back(next);
      }
    }
    memo = reach_.emplace(waiter, std::move(seen)).first;
  }
  return memo->second.count(car) > 0;
}

}  // namespace valet
