// An independent check of pipelined grants (rules.h F1-F5) on a snapshot,
// used after every operation by the stress and liveness tests. It shares no
// code with server/ledger/follow.cc: it derives each grant's claims from the
// snapshot itself and asserts that
//   - no claimed vertex is free (F3: a freed vertex is handed over at once);
//   - every claimed vertex is held by a car (not an operator, not in doubt);
//   - every follow edge (a claimant -> the car driving a grant through the
//     vertex, and -> every claimant ahead of it) points to an earlier grant;
//   - the wait-for graph over cars — follow edges plus waiting requests ->
//     the holders of their paths — has no cycle through a follow edge.
// Returns what is wrong, or nullopt.
#ifndef VALET_TESTS_SERVER_LEDGER_FOLLOW_CHECK_H_
#define VALET_TESTS_SERVER_LEDGER_FOLLOW_CHECK_H_

#include <algorithm>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "server/ledger/ledger.h"

namespace valet::testing {

inline std::optional<std::string> CheckFollowGraph(const LedgerSnapshot& snap) {
  std::map<VertexId, const HoldRecord*> holds;
  for (const HoldRecord& h : snap.holds) holds[h.vertex_id] = &h;
  std::map<std::string, const GrantRecord*> grant_of;
  for (const GrantRecord& g : snap.active_grants) grant_of[g.car_id] = &g;
  std::map<VertexId, std::vector<const GrantRecord*>> queues;  // by ascending grant id
  for (const GrantRecord& g : snap.active_grants) {
    // Where the car is: the furthest vertex of its path it stands on
    // (occupied, or quarantined), else just before the first one reserved.
    long front = -1;
    long first_reserved = -1;
    for (std::size_t i = 0; i < g.path.size(); ++i) {
      auto h = holds.find(g.path[i]);
      if (h == holds.end() || h->second->holder != g.car_id) continue;
      if (h->second->kind == HoldKind::kReserved) {
        if (first_reserved < 0) first_reserved = static_cast<long>(i);
      } else {
        front = static_cast<long>(i);
      }
    }
    if (front < 0) {
      front = first_reserved >= 0 ? std::max(0L, first_reserved - 1)
                                  : static_cast<long>(g.path.size()) - 1;
    }
    for (std::size_t i = static_cast<std::size_t>(front) + 1; i < g.path.size(); ++i) {
      auto h = holds.find(g.path[i]);
      if (h == holds.end() || h->second->holder != g.car_id) queues[g.path[i]].push_back(&g);
    }
  }
  std::map<std::string, std::set<std::string>> edges;
  std::set<std::pair<std::string, std::string>> follow;
  for (const auto& [v, queue] : queues) {
    auto h = holds.find(v);
    const std::string who = queue.front()->car_id + "'s grant " +
                            std::to_string(queue.front()->grant_id) + " claims vertex " +
                            std::to_string(v);
    if (h == holds.end()) return who + ", which is free: it should have been handed over";
    const HoldRecord& hold = *h->second;
    if (hold.holder == kOperatorHolder || hold.kind == HoldKind::kBlocked ||
        hold.kind == HoldKind::kQuarantined) {
      return who + ", which is " + std::string(HoldKindName(hold.kind)) + " by " + hold.holder;
    }
    auto leading = grant_of.find(hold.holder);
    const bool drives =
        leading != grant_of.end() &&
        std::find(leading->second->path.begin(), leading->second->path.end(), v) !=
            leading->second->path.end();
    if (drives && leading->second->path.back() == v) {
      return who + ", the last vertex of " + hold.holder + "'s grant";
    }
    if (!drives) {
      // Only a trailing hold may be followed without a grant through it: one
      // its car reached on a grant and has since left for a later vertex.
      bool trailing = false;
      for (const HoldRecord& o : snap.holds) {
        trailing = trailing || (o.holder == hold.holder && o.kind == HoldKind::kOccupied &&
                                o.since_seq > hold.since_seq);
      }
      if (hold.kind != HoldKind::kOccupied || !hold.grant_id || !trailing) {
        return who + ", held by " + hold.holder + ", which has no grant through it";
      }
    }
    for (std::size_t k = 0; k < queue.size(); ++k) {
      const GrantRecord& g = *queue[k];
      for (std::size_t j = 0; j < k; ++j) {
        if (queue[j]->path.back() == v) {
          return g.car_id + " queues on vertex " + std::to_string(v) + " behind " +
                 queue[j]->car_id + ", whose grant ends there";
        }
      }
      if (drives) {
        if (leading->second->grant_id >= g.grant_id) {
          return "follow edge from grant " + std::to_string(g.grant_id) + " to later grant " +
                 std::to_string(leading->second->grant_id) + " on vertex " + std::to_string(v);
        }
        edges[g.car_id].insert(hold.holder);
        follow.insert({g.car_id, hold.holder});
      }
      for (std::size_t j = 0; j < k; ++j) {
        edges[g.car_id].insert(queue[j]->car_id);
        follow.insert({g.car_id, queue[j]->car_id});
      }
    }
  }
  for (const RequestRecord& r : snap.waiting) {
    if (grant_of.count(r.car_id) > 0) continue;  // a cut follower still drives its cut grant
    for (std::size_t i = 1; i < r.path.size(); ++i) {
      auto h = holds.find(r.path[i]);
      if (h != holds.end() && h->second->holder != r.car_id &&
          h->second->holder != kOperatorHolder) {
        edges[r.car_id].insert(h->second->holder);
      }
    }
  }
  // A cycle through a follow edge a -> b: b reaches a.
  for (const auto& [a, b] : follow) {
    std::set<std::string> seen = {b};
    std::vector<std::string> frontier = {b};
    while (!frontier.empty()) {
      const std::string at = frontier.back();
      frontier.pop_back();
      if (at == a) return "wait-for cycle through the follow edge " + a + " -> " + b;
      auto out = edges.find(at);
      if (out == edges.end()) continue;
      for (const std::string& next : out->second) {
        if (seen.insert(next).second) frontier.push_back(next);
      }
    }
  }
  return std::nullopt;
}

}  // namespace valet::testing

#endif  // VALET_TESTS_SERVER_LEDGER_FOLLOW_CHECK_H_
