#include "server/audit/audit_replay.h"

#include <algorithm>
#include <limits>

#include "server/audit/audit_chain.h"
#include "server/audit/audit_detail.h"

namespace valet {
namespace {

bool Share(const std::vector<VertexId>& a, const std::vector<VertexId>& b) {
  for (std::size_t i = 1; i < a.size(); ++i) {
    for (std::size_t j = 1; j < b.size(); ++j) {
      if (a[i] == b[j]) return true;
    }
  }
  return false;
}

std::string Describe(const HoldRecord& h) {
  return std::string(HoldKindName(h.kind)) + " by " + h.holder;
}

}  // namespace

void AuditReplay::Violation(const AuditRecord& row, std::string what) {
  violations_.push_back({row.seq, "audit row " + std::to_string(row.seq) + " (" +
                                      std::string(AuditKindName(row.kind)) +
                                      "): " + std::move(what)});
}

void AuditReplay::Take(const AuditRecord& row, VertexId v, const std::string& holder,
                       HoldKind kind, std::optional<GrantId> grant) {
  auto it = holds_.find(v);
  if (it != holds_.end()) {
    Violation(row, "vertex " + std::to_string(v) + " given to " + holder + " while " +
                       Describe(it->second));
    return;
  }
  holds_[v] = HoldRecord{v, holder, kind, grant, row.seq};
}

void AuditReplay::Drop(const AuditRecord& row, VertexId v,
                       const std::optional<std::string>& holder) {
  auto it = holds_.find(v);
  if (it == holds_.end()) {
    Violation(row, "vertex " + std::to_string(v) + " released but nobody held it");
    return;
  }
  if (holder && it->second.holder != *holder) {
    Violation(row, "vertex " + std::to_string(v) + " released by " + *holder + " but " +
                       Describe(it->second));
    return;
  }
  holds_.erase(it);
}

std::set<RequestId> AuditReplay::LiveRequests() const {
  // A car holding a reserved vertex drives a grant: it will free what it
  // passes. A waiting request is live when each foreign holder of its path is
  // such a car, or a car whose own waiting request is live (least fixed point).
  std::set<std::string> moving;
  for (const auto& [v, h] : holds_) {
    if (h.kind == HoldKind::kReserved) moving.insert(h.holder);
  }
  // A follower drives once its claims are handed over (rules.h F5).
  for (const auto& [v, queue] : queues_) {
    for (GrantId id : queue) moving.insert(claimant_.at(id));
  }
  std::map<std::string, RequestId> request_of;
  for (const auto& [id, w] : waiting_) request_of[w.car] = id;
  std::set<RequestId> live;
  for (bool grew = true; grew;) {
    grew = false;
    for (const auto& [id, w] : waiting_) {
      if (live.count(id) > 0) continue;
      auto start = holds_.find(w.path.front());
      if (start == holds_.end() || start->second.holder != w.car) continue;
      bool ok = true;
      for (std::size_t i = 1; i < w.path.size() && ok; ++i) {
        auto h = holds_.find(w.path[i]);
        if (h == holds_.end() || h->second.holder == w.car) continue;
        const HoldRecord& hold = h->second;
        if (hold.kind == HoldKind::kBlocked || hold.kind == HoldKind::kQuarantined) {
          ok = false;
        } else if (pipelining_ && !Paused(hold.holder) &&
                   !NotLeaving(hold, std::numeric_limits<GrantId>::max())) {
          continue;  // followed: its car is leaving it (a paused car leaves nothing, F6)
        } else if (moving.count(hold.holder) == 0) {
          auto r = request_of.find(hold.holder);
          ok = r != request_of.end() && live.count(r->second) > 0;
        }
      }
      if (ok) grew = live.insert(id).second || grew;
    }
  }
  return live;
}

std::optional<std::string> AuditReplay::BookedBy(VertexId target,
                                                 const std::string& car) const {
  for (const auto& [id, w] : waiting_) {
    if (w.car != car && w.path.back() == target) return w.car;
  }
  // A grant books its target until the car arrives there or gives it up:
  // exactly while the car holds it reserved as the last vertex of its grant.
  for (const auto& [other, last] : grant_target_) {
    if (other == car || last != target) continue;
    auto h = holds_.find(target);
    if (h != holds_.end() && h->second.holder == other && h->second.kind == HoldKind::kReserved) {
      return other;
    }
  }
  return std::nullopt;
}

bool AuditReplay::WaitsFor(RequestId id, const std::string& car,
                           const std::set<RequestId>& live) const {
  // Follows waiting cars to the cars they wait for: holders of their path,
  // and cars with an earlier waiting request sharing a vertex.
  std::set<std::string> seen;
  std::vector<RequestId> frontier = {id};
  while (!frontier.empty()) {
    const RequestId at = frontier.back();
    frontier.pop_back();
    const Waiting& w = waiting_.at(at);
    if (!seen.insert(w.car).second) continue;
    std::set<std::string> blockers;
    for (std::size_t i = 1; i < w.path.size(); ++i) {
      auto h = holds_.find(w.path[i]);
      if (h != holds_.end() && h->second.holder != w.car) blockers.insert(h->second.holder);
    }
    for (const auto& [other_id, other] : waiting_) {
      if (other_id >= at) break;
      if (other.car != w.car && live.count(other_id) > 0 && Share(other.path, w.path)) {
        blockers.insert(other.car);
      }
    }
    if (blockers.count(car) > 0) return true;
    for (const auto& [other_id, other] : waiting_) {
      if (blockers.count(other.car) > 0) frontier.push_back(other_id);
    }
  }
  return false;
}

void AuditReplay::Feed(const AuditRecord& row) {
  ++rows_;
  const std::string car = row.car_id.value_or("");
  const auto vertex = row.vertex_id;
  auto need_vertex = [&]() {
    if (!vertex) Violation(row, "row names no vertex");
    return vertex.has_value();
  };
  if (row.kind == AuditKind::kRequest) {
    // Invariant 9 (rules.h R3): one booking per target.
    auto path = PathOf(row);
    if (path && !path->empty()) {
      if (auto by = BookedBy(path->back(), car)) {
        Violation(row, "target " + std::to_string(path->back()) + " requested by " + car +
                           " while booked by " + *by);
      }
    }
  }
  if (row.kind == AuditKind::kEnter) {
    if (need_vertex()) Take(row, *vertex, car, HoldKind::kOccupied, std::nullopt);
  } else if (row.kind == AuditKind::kPause || row.kind == AuditKind::kResume) {
    const bool paused = row.kind == AuditKind::kPause;
    if (row.car_id) {
      if (paused) paused_.insert(car); else paused_.erase(car);
    } else {
      everyone_paused_ = paused;  // the row does not name the connected cars it paused
      if (!paused) paused_.clear();
    }
  } else if (row.kind == AuditKind::kRequest) {
    auto path = PathOf(row);
    if (!path || !row.request_id) {
      Violation(row, "request without path or request id");
      return;
    }
    requested_[*row.request_id] = *path;
  } else if (row.kind == AuditKind::kWait) {
    if (!row.request_id || requested_.count(*row.request_id) == 0) {
      Violation(row, "wait for an unknown request");
      return;
    }
    // Invariant 3: a waiting car holds nothing it is not standing on.
    for (const auto& [v, h] : holds_) {
      if (h.holder == car && h.kind == HoldKind::kReserved) {
        Violation(row, car + " waits while holding reserved vertex " + std::to_string(v));
      }
    }
    waiting_[*row.request_id] = Waiting{car, requested_[*row.request_id]};
  } else if (row.kind == AuditKind::kDeny || row.kind == AuditKind::kWithdraw) {
    if (row.request_id) {
      requested_.erase(*row.request_id);
      waiting_.erase(*row.request_id);
    }
  } else if (row.kind == AuditKind::kGrant) {
    auto path = PathOf(row);
    if (!path || path->size() < 2 || !row.grant_id) {
      Violation(row, "grant without a path of 2 or more vertices, or without grant id");
      return;
    }
    if (row.request_id) {
      // Invariant 4: no earlier live waiting request that shares a vertex is
      // overtaken (rules.h R4: dead ones hold nobody back).
      const std::set<RequestId> live = LiveRequests();
      for (const auto& [id, w] : waiting_) {
        if (id >= *row.request_id) break;
        if (w.car != car && live.count(id) > 0 && Share(w.path, *path) &&
            !WaitsFor(id, car, live)) {
          Violation(row, "request " + std::to_string(*row.request_id) + " of " + car +
                             " granted before earlier conflicting request " + std::to_string(id) +
                             " of " + w.car);
        }
      }
      requested_.erase(*row.request_id);
      waiting_.erase(*row.request_id);
    }
    grant_target_[car] = path->back();
    auto start = holds_.find(path->front());
    if (start == holds_.end() || start->second.holder != car) {
      Violation(row, "granted path starts at " + std::to_string(path->front()) +
                         " where " + car + " does not stand");
    }
    FeedGrant(row, *path);
  } else if (row.kind == AuditKind::kHandoff) {
    FeedHandoff(row);
  } else if (row.kind == AuditKind::kCut) {
    FeedCut(row);
  } else if (row.kind == AuditKind::kArrive) {
    if (!need_vertex()) return;
    if (auto g = grants_.find(car); g != grants_.end() && g->second.active) {
      // F3: a car may not drive past a vertex it still waits to be handed.
      const auto& path = g->second.path;
      auto to = std::find(path.begin(), path.end(), *vertex);
      for (auto it = path.begin(); to != path.end() && it < to; ++it) {
        auto q = queues_.find(*it);
        if (q != queues_.end() &&
            std::find(q->second.begin(), q->second.end(), g->second.id) != q->second.end()) {
          Violation(row, car + " arrived at " + std::to_string(*vertex) + " past vertex " +
                             std::to_string(*it) + ", which it claims but was not handed");
        }
      }
    }
    auto it = holds_.find(*vertex);
    if (it == holds_.end() || it->second.holder != car || it->second.kind != HoldKind::kReserved) {
      Violation(row, car + " arrived at " + std::to_string(*vertex) + " without a reservation");
      return;
    }
    it->second.kind = HoldKind::kOccupied;
    it->second.since_seq = row.seq;
    if (row.detail.find("grant_done=1") != std::string::npos) EndGrant(car);
  } else if (row.kind == AuditKind::kKeep) {
    // R6: the car's occupied hold becomes a reservation of its active grant.
    if (!need_vertex()) return;
    auto it = holds_.find(*vertex);
    auto g = grants_.find(car);
    if (it == holds_.end() || it->second.holder != car ||
        it->second.kind != HoldKind::kOccupied || g == grants_.end() || !g->second.active ||
        std::find(g->second.path.begin() + 1, g->second.path.end(), *vertex) ==
            g->second.path.end()) {
      Violation(row, car + " kept vertex " + std::to_string(*vertex) +
                         " for a grant that does not pass it, or without occupying it");
      return;
    }
    it->second.kind = HoldKind::kReserved;
    it->second.grant_id = g->second.id;
    it->second.since_seq = row.seq;
  } else if (row.kind == AuditKind::kRelease) {
    if (need_vertex()) Drop(row, *vertex, car);
    if (row.detail.find("grant_revoked=1") != std::string::npos) EndGrant(car);
  } else if (row.kind == AuditKind::kForceRelease) {
    if (need_vertex()) Drop(row, *vertex, std::nullopt);
    if (auto g = grants_.find(car); g != grants_.end() && vertex && g->second.active &&
                                    g->second.path.back() == *vertex) {
      EndGrant(car);
    }
  } else if (row.kind == AuditKind::kBlock) {
    if (need_vertex()) {
      Take(row, *vertex, std::string(kOperatorHolder), HoldKind::kBlocked, std::nullopt);
    }
  } else if (row.kind == AuditKind::kUnblock) {
    if (need_vertex()) Drop(row, *vertex, std::string(kOperatorHolder));
  } else if (row.kind == AuditKind::kQuarantine || row.kind == AuditKind::kInDoubt) {
    if (row.kind == AuditKind::kInDoubt) EndGrant(car);
    for (auto& [v, h] : holds_) {
      if (h.holder == car) {
        h.kind = HoldKind::kQuarantined;
        h.since_seq = row.seq;
      }
    }
  } else if (row.kind == AuditKind::kOccupy) {
    // The ledger follows an off-path car (rules C1, C2): a free vertex, or
    // one the car already holds, becomes occupied by it. Its grant ended (C3).
    EndGrant(car);
    if (!need_vertex()) return;
    auto it = holds_.find(*vertex);
    if (it == holds_.end()) {
      Take(row, *vertex, car, HoldKind::kOccupied, std::nullopt);
    } else if (it->second.holder != car) {
      Violation(row, car + " occupies " + std::to_string(*vertex) + " while " +
                         Describe(it->second));
    } else {
      it->second.kind = HoldKind::kOccupied;
      it->second.grant_id = std::nullopt;
      it->second.since_seq = row.seq;
    }
  } else if (row.kind == AuditKind::kResync) {
    if (!row.grant_id) EndGrant(car);
    if (!need_vertex()) return;
    // What the resync left in doubt stays quarantined (rules.h, P1).
    std::set<VertexId> doubt;
    if (auto listed = ListIn(row.detail, "in_doubt=")) doubt.insert(listed->begin(), listed->end());
    for (auto& [v, h] : holds_) {
      if (h.holder == car) {
        h.kind = v == *vertex       ? HoldKind::kOccupied
                 : doubt.count(v)   ? HoldKind::kQuarantined
                                    : HoldKind::kReserved;
        h.since_seq = row.seq;
      }
    }
    for (VertexId v : doubt) {
      auto it = holds_.find(v);
      if (it == holds_.end() || it->second.holder != car) {
        Violation(row, "vertex " + std::to_string(v) + " left in doubt but " + car +
                           " did not hold it");
      }
    }
    if (holds_.count(*vertex) == 0) Take(row, *vertex, car, HoldKind::kOccupied, std::nullopt);
    // A car claims only ahead of where it stands (rules.h F2, P1): resynced
    // further along its grant, it no longer waits for what lies behind.
    if (auto g = grants_.find(car); row.grant_id && g != grants_.end() && g->second.active) {
      const auto& path = g->second.path;
      auto at = std::find(path.begin(), path.end(), *vertex);
      const std::set<VertexId> passed(path.begin(), at == path.end() ? at : at + 1);
      for (auto it = queues_.begin(); it != queues_.end();) {
        if (passed.count(it->first) > 0) std::erase(it->second, g->second.id);
        it = it->second.empty() ? queues_.erase(it) : std::next(it);
      }
    }
  }
  if (row.kind == AuditKind::kStop) {
    if (auto cut = PathOf(row); cut && !cut->empty()) {
      grant_target_[car] = cut->back();
      if (auto g = grants_.find(car); g != grants_.end()) {
        // Its claims beyond the stop go with the path (rules.h F2).
        g->second.path = *cut;
        const std::set<VertexId> keep(cut->begin(), cut->end());
        for (auto it = queues_.begin(); it != queues_.end();) {
          if (keep.count(it->first) == 0) std::erase(it->second, g->second.id);
          it = it->second.empty() ? queues_.erase(it) : std::next(it);
        }
      }
    }
  }
  if (row.kind == AuditKind::kLeave) EndGrant(car);
  // Every other kind (stop, leave, deadlock, server events) changes no hold;
  // the releases they cause have rows of their own.
}

void AuditReplay::EndGrant(const std::string& car) {
  auto g = grants_.find(car);
  if (g == grants_.end() || !g->second.active) return;
  g->second.active = false;
  for (auto it = queues_.begin(); it != queues_.end();) {
    std::erase(it->second, g->second.id);
    it = it->second.empty() ? queues_.erase(it) : std::next(it);
  }
  claimant_.erase(g->second.id);
}

std::optional<std::string> AuditReplay::NotLeaving(const HoldRecord& h, GrantId follower) const {
  const std::string v = std::to_string(h.vertex_id);
  if (h.kind == HoldKind::kBlocked || h.kind == HoldKind::kQuarantined ||
      h.holder == kOperatorHolder) {
    return "vertex " + v + " is " + Describe(h);
  }
  auto g = grants_.find(h.holder);
  if (g != grants_.end() && g->second.active &&
      std::find(g->second.path.begin(), g->second.path.end(), h.vertex_id) !=
          g->second.path.end()) {
    if (g->second.id > follower) return h.holder + " passes " + v + " on a later grant";
    if (g->second.path.back() == h.vertex_id) return v + " ends " + h.holder + "'s grant";
    return std::nullopt;
  }
  // Trailing: reached on an earlier grant, and a later vertex since.
  if (h.kind == HoldKind::kOccupied && h.grant_id && *h.grant_id < follower) {
    for (const auto& [other, o] : holds_) {
      if (o.holder == h.holder && o.kind == HoldKind::kOccupied && o.since_seq > h.since_seq) {
        return std::nullopt;
      }
    }
  }
  return h.holder + " has no grant through " + v;
}

void AuditReplay::FeedGrant(const AuditRecord& row, const std::vector<VertexId>& path) {
  const std::string car = row.car_id.value_or("");
  const GrantId id = *row.grant_id;
  std::set<VertexId> claims;
  if (KeyAt(row.detail, "claims=") != std::string::npos) {
    pipelining_ = true;
    if (auto listed = ListIn(row.detail, "claims=")) claims.insert(listed->begin(), listed->end());
  }
  EndGrant(car);  // a car has one grant at a time
  for (std::size_t i = 1; i < path.size(); ++i) {
    const VertexId v = path[i];
    auto it = holds_.find(v);
    auto queue = queues_.find(v);
    if (claims.count(v) == 0) {
      if (it != holds_.end() && it->second.holder == car) {
        // F5: passing again through its own vertex ahead of queued claims
        // would be a follow edge from an earlier grant to a later one.
        if (queue != queues_.end()) {
          Violation(row, car + "'s grant " + std::to_string(id) + " passes " +
                             std::to_string(v) + " ahead of the claims queued on it");
        }
        continue;  // still there
      }
      Take(row, v, car, HoldKind::kReserved, id);
      continue;
    }
    // F1, applied independently.
    if (it == holds_.end()) {
      Violation(row, car + " claims " + std::to_string(v) + ", which is free (it should be held)");
    } else if (it->second.holder == car) {
      Violation(row, car + " claims " + std::to_string(v) + ", which it holds");
    } else if (auto why = NotLeaving(it->second, id)) {
      Violation(row, car + "'s grant " + std::to_string(id) + " follows " + it->second.holder +
                         " onto " + std::to_string(v) + ", which is not left: " + *why);
    }
    if (queue != queues_.end()) {
      for (GrantId ahead : queue->second) {
        auto a = grants_.find(claimant_.at(ahead));
        if (a != grants_.end() && a->second.path.back() == v) {
          Violation(row, car + " claims " + std::to_string(v) + " behind " + a->first +
                             ", whose grant ends there");
        }
      }
    }
    queues_[v].push_back(id);
  }
  grants_[car] = Granted{id, path, true};
  if (!claims.empty()) claimant_[id] = car;
}

void AuditReplay::FeedHandoff(const AuditRecord& row) {
  const std::string car = row.car_id.value_or("");
  if (!row.vertex_id || !row.grant_id) {
    Violation(row, "handoff without vertex or grant");
    return;
  }
  const VertexId v = *row.vertex_id;
  auto queue = queues_.find(v);
  if (queue == queues_.end() || queue->second.front() != *row.grant_id) {
    Violation(row, "vertex " + std::to_string(v) + " handed to " + car + "'s grant " +
                       std::to_string(*row.grant_id) + ", which is not first in its queue");
  } else {
    queue->second.erase(queue->second.begin());
    if (queue->second.empty()) queues_.erase(queue);
  }
  if (auto it = holds_.find(v); it != holds_.end()) {
    Violation(row, "vertex " + std::to_string(v) + " handed to " + car + " before " +
                       it->second.holder + " released it");
    return;
  }
  bool still = false;
  for (const auto& [vertex, q] : queues_) {
    still = still || std::find(q.begin(), q.end(), *row.grant_id) != q.end();
  }
  if (!still) claimant_.erase(*row.grant_id);
  holds_[v] = HoldRecord{v, car, HoldKind::kReserved, row.grant_id, row.seq};
}

void AuditReplay::FeedCut(const AuditRecord& row) {
  const std::string car = row.car_id.value_or("");
  auto kept = PathOf(row);
  auto g = grants_.find(car);
  if (!kept || kept->empty() || g == grants_.end() || !row.grant_id ||
      g->second.id != *row.grant_id) {
    Violation(row, "cut of a grant that is not " + car + "'s current one, or without path");
    return;
  }
  // Claims beyond the cut are withdrawn; the rest waits again (F4).
  const std::set<VertexId> keep(kept->begin(), kept->end());
  for (auto it = queues_.begin(); it != queues_.end();) {
    if (keep.count(it->first) == 0) std::erase(it->second, g->second.id);
    it = it->second.empty() ? queues_.erase(it) : std::next(it);
  }
  g->second.path = *kept;
  grant_target_[car] = kept->back();
  if (row.request_id) {
    if (auto rest = ListIn(row.detail, "requeue=")) {
      requested_[*row.request_id] = *rest;
      waiting_[*row.request_id] = Waiting{car, *rest};
    }
  }
}

std::vector<std::string> AuditReplay::CompareWith(const std::vector<HoldRecord>& table) const {
  std::vector<std::string> diffs;
  std::map<VertexId, HoldRecord> actual;
  for (const HoldRecord& h : table) actual[h.vertex_id] = h;
  auto show = [](const HoldRecord& h) {
    return std::string(HoldKindName(h.kind)) + " by " + h.holder + " grant " +
           (h.grant_id ? std::to_string(*h.grant_id) : "-") + " since " +
           std::to_string(h.since_seq);
  };
  for (const auto& [v, h] : holds_) {
    auto it = actual.find(v);
    if (it == actual.end()) {
      diffs.push_back("vertex " + std::to_string(v) + ": log says " + show(h) +
                      ", holds table says free");
    } else if (!(it->second == h)) {
      diffs.push_back("vertex " + std::to_string(v) + ": log says " + show(h) +
                      ", holds table says " + show(it->second));
    }
  }
  for (const auto& [v, h] : actual) {
    if (holds_.count(v) == 0) {
      diffs.push_back("vertex " + std::to_string(v) + ": log says free, holds table says " +
                      show(h));
    }
  }
  return diffs;
}

Result<AuditVerdict> VerifyAudit(AuditSource& source) {
  AuditVerdict verdict;
  ChainVerifier chain;
  AuditReplay replay;
  Status read = source.ReadAudit(AuditQuery{}, [&](const AuditRecord& row) {
    if (!verdict.chain_break) {
      if (auto broken = chain.Feed(row)) verdict.chain_break = broken->reason;
    }
    replay.Feed(row);
    return true;
  });
  if (!read.ok()) return read;
  VALET_ASSIGN_OR_RETURN(auto table, source.ReadHolds());
  verdict.rows = replay.rows();
  verdict.violations = replay.violations();
  verdict.holds_mismatch = replay.CompareWith(table);
  return verdict;
}

}  // namespace valet
