#include "server/ledger/wait_graph.h"

#include <algorithm>

#include "server/ledger/follow.h"

namespace valet {

WaitGraph::WaitGraph(const LedgerState& state) : state_(state) {
  for (const auto& [v, queue] : follow::ClaimQueues(state)) {
    for (GrantId id : queue) claimants_.insert(state.active_grants.at(id).car_id);
  }
  FindLive();

  for (const auto& [id, w] : state.waiting) {
    for (std::size_t i = 1; i < w.path.size(); ++i) wanted_[w.path[i]].push_back(id);
  }
  std::unordered_map<VertexId, std::vector<RequestId>> live_wanted;  // ascending ids
  for (const auto& [v, ids] : wanted_) {
    for (RequestId id : ids) {
      if (live_.count(id) > 0) live_wanted[v].push_back(id);
    }
  }
  for (const auto& [id, w] : state.waiting) {
    std::set<std::string>& out = edges_[w.car_id];
    for (std::size_t i = 1; i < w.path.size(); ++i) {
      const HoldRecord* h = state.FindHold(w.path[i]);
      if (h != nullptr && h->holder != w.car_id && h->holder != kOperatorHolder) {
        out.insert(h->holder);
      }
      // The nearest earlier live request of another car for this vertex.
      auto live = live_wanted.find(w.path[i]);
      if (live == live_wanted.end()) continue;
      auto at = std::lower_bound(live->second.begin(), live->second.end(), id);
      while (at != live->second.begin()) {
        --at;
        const std::string& other = state.waiting.at(*at).car_id;
        if (other != w.car_id) {
          out.insert(other);
          break;
        }
      }
    }
  }
}

// The least fixed point of "live" (the header), found by propagation: a
// request that waits on standing cars with requests of their own becomes
// live when the last of those requests does, so each request and each
// dependency is visited once instead of sweeping every request until
// nothing changes.
void WaitGraph::FindLive() {
  const LedgerState& state = state_;
  const GrantId next_grant = state.last_grant_id + 1;
  std::unordered_map<std::string, std::vector<RequestId>> waits_on;  // car -> requests needing it
  std::unordered_map<RequestId, std::size_t> pending;
  std::vector<RequestId> ready;
  for (const auto& [id, w] : state.waiting) {
    const HoldRecord* start = state.FindHold(w.path.front());
    if (start == nullptr || start->holder != w.car_id) continue;  // cannot be granted
    bool dead = false;
    std::set<std::string> needs;
    for (std::size_t i = 1; i < w.path.size() && !dead; ++i) {
      const HoldRecord* h = state.FindHold(w.path[i]);
      if (h == nullptr || h->holder == w.car_id) continue;
      if (h->kind == HoldKind::kBlocked || h->kind == HoldKind::kQuarantined ||
          h->holder == kOperatorHolder) {
        dead = true;
      } else if (state.pipelining && !follow::WhyNotLeading(state, *h, next_grant)) {
        continue;  // it can be followed: its car is leaving it (F1)
      } else if (!Moving(h->holder)) {
        if (state.WaitingOf(h->holder) == nullptr) {
          dead = true;  // it stands with nothing asked: nothing frees the vertex
        } else {
          needs.insert(h->holder);
        }
      }
    }
    if (dead) continue;
    if (needs.empty()) {
      ready.push_back(id);
      continue;
    }
    pending[id] = needs.size();
    for (const std::string& car : needs) waits_on[car].push_back(id);
  }
  while (!ready.empty()) {
    const RequestId id = ready.back();
    ready.pop_back();
    if (!live_.insert(id).second) continue;
    // A car waits with one request at most (rules::Reserve), so this is its request.
    auto dependants = waits_on.find(state.waiting.at(id).car_id);
    if (dependants == waits_on.end()) continue;
    for (RequestId d : dependants->second) {
      if (--pending[d] == 0) ready.push_back(d);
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
