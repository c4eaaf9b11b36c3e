#include "server/ledger/audit_replay.h"

#include "server/ledger/audit_chain.h"

namespace valet {
namespace {

// The vertex list after `key` ("path=", "in_doubt=") in a row's detail.
std::optional<std::vector<VertexId>> ListIn(const std::string& detail, std::string_view key) {
  std::size_t at = detail.find(key);
  // A key only counts at the start of a word ("path=" is not in "xpath=").
  while (at != std::string::npos && at > 0 && detail[at - 1] != ' ') at = detail.find(key, at + 1);
  if (at == std::string::npos) return std::nullopt;
  const std::size_t from = at + key.size();
  const std::size_t end = detail.find(' ', from);
  return ParsePath(std::string_view(detail).substr(
      from, end == std::string::npos ? std::string::npos : end - from));
}

std::optional<std::vector<VertexId>> PathIn(const std::string& detail) {
  return ListIn(detail, "path=");
}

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
  violations_.push_back({row.seq, "audit row " + std::to_string(row.seq) + " (" + row.kind +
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
  if (row.kind == "request") {
    // Invariant 9 (rules.h R3): one booking per target.
    auto path = PathIn(row.detail);
    if (path && !path->empty()) {
      if (auto by = BookedBy(path->back(), car)) {
        Violation(row, "target " + std::to_string(path->back()) + " requested by " + car +
                           " while booked by " + *by);
      }
    }
  }
  if (row.kind == "enter") {
    if (need_vertex()) Take(row, *vertex, car, HoldKind::kOccupied, std::nullopt);
  } else if (row.kind == "request") {
    auto path = PathIn(row.detail);
    if (!path || !row.request_id) {
      Violation(row, "request without path or request id");
      return;
    }
    requested_[*row.request_id] = *path;
  } else if (row.kind == "wait") {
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
  } else if (row.kind == "deny" || row.kind == "withdraw") {
    if (row.request_id) {
      requested_.erase(*row.request_id);
      waiting_.erase(*row.request_id);
    }
  } else if (row.kind == "grant") {
    auto path = PathIn(row.detail);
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
    for (std::size_t i = 1; i < path->size(); ++i) {
      auto it = holds_.find((*path)[i]);
      if (it != holds_.end() && it->second.holder == car) continue;  // still there
      Take(row, (*path)[i], car, HoldKind::kReserved, row.grant_id);
    }
  } else if (row.kind == "arrive") {
    if (!need_vertex()) return;
    auto it = holds_.find(*vertex);
    if (it == holds_.end() || it->second.holder != car || it->second.kind != HoldKind::kReserved) {
      Violation(row, car + " arrived at " + std::to_string(*vertex) + " without a reservation");
      return;
    }
    it->second.kind = HoldKind::kOccupied;
    it->second.since_seq = row.seq;
  } else if (row.kind == "release") {
    if (need_vertex()) Drop(row, *vertex, car);
  } else if (row.kind == "force_release") {
    if (need_vertex()) Drop(row, *vertex, std::nullopt);
  } else if (row.kind == "block") {
    if (need_vertex()) {
      Take(row, *vertex, std::string(kOperatorHolder), HoldKind::kBlocked, std::nullopt);
    }
  } else if (row.kind == "unblock") {
    if (need_vertex()) Drop(row, *vertex, std::string(kOperatorHolder));
  } else if (row.kind == "quarantine" || row.kind == "in_doubt") {
    for (auto& [v, h] : holds_) {
      if (h.holder == car) {
        h.kind = HoldKind::kQuarantined;
        h.since_seq = row.seq;
      }
    }
  } else if (row.kind == "occupy") {
    // The ledger follows an off-path car (rules C1, C2): a free vertex, or
    // one the car already holds, becomes occupied by it.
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
  } else if (row.kind == "resync") {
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
  }
  if (row.kind == "stop") {
    if (auto cut = PathIn(row.detail); cut && !cut->empty()) grant_target_[car] = cut->back();
  }
  // Every other kind (stop, leave, deadlock, server events) changes no hold;
  // the releases they cause have rows of their own.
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
  auto table = source.ReadHolds();
  if (!table.ok()) return table.status();
  verdict.rows = replay.rows();
  verdict.violations = replay.violations();
  verdict.holds_mismatch = replay.CompareWith(*table);
  return verdict;
}

}  // namespace valet
