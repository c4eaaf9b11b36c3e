#include "server/ledger/rules.h"

#include "common/caller_text.h"
#include "server/ledger/follow.h"
#include "server/ledger/wait_graph.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <unordered_set>

namespace valet::rules {
namespace {

std::string V(VertexId v) { return std::to_string(v); }

// The car must exist, be in the lot, be reachable and speak for its current
// session (the epoch is a fencing token).
Result<const CarRecord*> CheckCar(const LedgerState& state, const std::string& car_id,
                                  Epoch epoch) {
  const CarRecord* car = state.FindCar(car_id);
  if (car == nullptr) {
    return Status::NotFound("unknown car '" + car_id + "'; a car must open a session first");
  }
  if (epoch != car->epoch) {
    return Status::Aborted("stale epoch " + std::to_string(epoch) + " for " + car_id +
                           " (current " + std::to_string(car->epoch) +
                           "); the car must resync its session");
  }
  if (!car->active) return Status::FailedPrecondition(car_id + " has left the lot");
  if (car->lost) {
    return Status::FailedPrecondition(car_id + " is quarantined (lost); it must resync first");
  }
  if (car->in_doubt) {
    return Status::FailedPrecondition(
        "the position of " + car_id +
        " is in doubt (its holds are quarantined); it must resync first: reconnect with a "
        "hello from the vertex its robot stands on");
  }
  return car;
}

Status CheckVertex(const Lot& lot, VertexId vertex) {
  if (!lot.Contains(vertex)) {
    return Status::InvalidArgument("unknown vertex " + V(vertex) + " in lot '" + lot.name() + "'");
  }
  return Status::Ok();
}

std::string HolderName(const HoldRecord& h) {
  return h.holder == kOperatorHolder ? std::string("an operator block") : h.holder;
}

// What stands between `car` and `path`: vertices held by others, and earlier
// waiting requests of other cars that need a vertex of it (fairness) —
// except those that wait, directly or through other waiters, for `car`
// itself: queueing behind them would leave neither able to go (the paper's
// figure 9, and its longer chains through the queue). Granting `car` is what
// lets them through.
std::vector<Conflict> ConflictsFor(const LedgerState& state, const WaitGraph& graph,
                                   const follow::Queues& queues, const std::string& car,
                                   const std::vector<VertexId>& path, RequestId before) {
  std::vector<Conflict> out;
  const GrantId next_grant = state.last_grant_id + 1;  // later than every grant made
  for (std::size_t i = 1; i < path.size(); ++i) {
    const HoldRecord* h = state.FindHold(path[i]);
    auto queue = queues.find(path[i]);
    if (h != nullptr && h->holder == car) {
      // F5: passing again through a vertex others queue behind it on would
      // put a later grant ahead of earlier claims (a follow edge from an
      // earlier grant to a later one): it waits for them to pass first.
      if (queue != queues.end()) {
        const std::string& first = state.active_grants.at(queue->second.front()).car_id;
        out.push_back(Conflict{path[i], first, std::nullopt, std::nullopt});
      }
      continue;
    }
    if (h == nullptr) continue;
    if (state.pipelining && !follow::WhyNotLeading(state, *h, next_grant)) {
      // F1: granted behind cars passing through, unless one of them ends
      // here or is paused (F6).
      bool stops_here = false;
      if (queue != queues.end()) {
        for (GrantId id : queue->second) {
          const GrantRecord& ahead = state.active_grants.at(id);
          stops_here = stops_here || ahead.path.back() == path[i] ||
                       state.paused.count(ahead.car_id) > 0;
        }
      }
      if (!stops_here) continue;
    }
    out.push_back(Conflict{path[i], h->holder, h->kind, std::nullopt});
  }
  const std::vector<RequestId> earlier = graph.EarlierSharing(path, before, car);
  if (earlier.empty()) return out;
  const std::unordered_set<VertexId> mine(path.begin() + 1, path.end());
  for (RequestId id : earlier) {
    const RequestRecord& w = state.waiting.at(id);
    if (graph.Reaches(w.car_id, car)) continue;
    for (std::size_t i = 1; i < w.path.size(); ++i) {
      if (mine.count(w.path[i]) > 0) {
        out.push_back(Conflict{w.path[i], w.car_id, std::nullopt, id});
        break;
      }
    }
  }
  return out;
}

// F2: the free vertices of the path are reserved; the ones held by cars
// passing through (ConflictsFor let them) are claimed, at the end of their
// queues, in the same transaction.
Grant GrantPath(Txn& txn, const std::string& car, Epoch epoch, const std::vector<VertexId>& path,
                RequestId request) {
  const follow::Queues queues = follow::ClaimQueues(txn.state());
  const GrantId id = txn.NextGrantId();
  std::vector<Claim> claims;
  std::string claimed;
  std::string after;
  for (std::size_t i = 1; i < path.size(); ++i) {
    const HoldRecord* h = txn.state().FindHold(path[i]);
    if (h == nullptr || h->holder == car) continue;
    claims.push_back(Claim{path[i], follow::Leader(txn.state(), queues, path[i], id)});
    claimed += (claimed.empty() ? "" : ",") + V(path[i]);
    after += (after.empty() ? "" : ",") + claims.back().after;
  }
  const AuditSeq seq =
      txn.Audit({.kind = AuditKind::kGrant,
                 .car_id = car,
                 .vertex_id = path.back(),
                 .grant_id = id,
                 .request_id = request,
                 .detail = !txn.state().pipelining ? ""
                           : claims.empty()        ? "claims=none"
                                                   : "claims=" + claimed + " after=" + after},
                path);
  txn.PutGrant(GrantRecord{id, car, epoch, path, GrantState::kActive, seq, request});
  for (std::size_t i = 1; i < path.size(); ++i) {
    // A vertex the car still occupies (it has not yet left it) stays as is;
    // one another car passes through is claimed, not held.
    if (txn.state().FindHold(path[i]) != nullptr) continue;
    txn.InsertHold(HoldRecord{path[i], car, HoldKind::kReserved, id, seq});
  }
  return Grant{id, car, epoch, path, std::move(claims)};
}

void ReleaseHold(Txn& txn, VertexId vertex, const std::string& why) {
  const HoldRecord hold = *txn.state().FindHold(vertex);
  txn.Audit({.kind = AuditKind::kRelease,
             .car_id = hold.holder,
             .vertex_id = vertex,
             .grant_id = hold.grant_id,
             .request_id = std::nullopt,
             .detail = why});
  txn.EraseHold(vertex);
}

// R6: `hold` (the car's, occupied since an earlier grant) lies on
// `grant`'s path beyond its start: keep it reserved for that grant.
bool KeepForGrant(Txn& txn, const HoldRecord& hold, const GrantRecord& grant) {
  if (hold.kind != HoldKind::kOccupied || hold.grant_id == grant.grant_id) return false;
  // Only ahead of where the robot is on the grant: one it has passed on
  // this grant already is behind it for good.
  auto at = std::find(grant.path.begin() + 1, grant.path.end(), hold.vertex_id);
  if (at == grant.path.end() ||
      static_cast<std::size_t>(at - grant.path.begin()) <= follow::Front(txn.state(), grant)) {
    return false;
  }
  HoldRecord kept = hold;
  kept.kind = HoldKind::kReserved;
  kept.grant_id = grant.grant_id;
  kept.since_seq =
      txn.Audit({.kind = AuditKind::kKeep,
                 .car_id = hold.holder,
                 .vertex_id = hold.vertex_id,
                 .grant_id = grant.grant_id,
                 .request_id = std::nullopt,
                 .detail = "reason=grant " + std::to_string(grant.grant_id) + " passes it again"});
  txn.UpdateHold(std::move(kept));
  return true;
}

void EndGrant(Txn& txn, const GrantRecord& grant, GrantState state) {
  GrantRecord g = grant;
  g.state = state;
  txn.PutGrant(std::move(g));
}

void WithdrawAll(Txn& txn, const std::string& car, const std::string& why) {
  while (const RequestRecord* r = txn.state().WaitingOf(car)) {
    RequestRecord w = *r;
    txn.Audit({.kind = AuditKind::kWithdraw,
               .car_id = car,
               .vertex_id = std::nullopt,
               .grant_id = std::nullopt,
               .request_id = w.request_id,
               .detail = why});
    w.state = RequestState::kWithdrawn;
    txn.PutRequest(std::move(w));
  }
}

Status CheckPath(const Lot& lot, const std::vector<VertexId>& path) {
  if (path.size() < 2) {
    return Status::InvalidArgument("a path needs at least 2 vertices (where the car stands, "
                                   "then the target); got " + std::to_string(path.size()));
  }
  // A path visits a vertex at most once, so it is never longer than the lot;
  // said at once for a huge path instead of after walking it to its repeat.
  if (path.size() > lot.vertices().size()) {
    return Status::InvalidArgument("path has " + std::to_string(path.size()) +
                                   " vertices but lot '" + lot.name() + "' has only " +
                                   std::to_string(lot.vertices().size()) +
                                   "; a path visits each vertex at most once");
  }
  std::unordered_set<VertexId> seen;
  for (std::size_t i = 0; i < path.size(); ++i) {
    VALET_RETURN_IF_ERROR(CheckVertex(lot, path[i]));
    if (!seen.insert(path[i]).second) {
      return Status::InvalidArgument("path visits vertex " + V(path[i]) + " twice");
    }
    if (i > 0 && !lot.Adjacent(path[i - 1], path[i])) {
      return Status::InvalidArgument("path is not connected: no edge from " + V(path[i - 1]) +
                                     " to " + V(path[i]));
    }
  }
  const Vertex* target = lot.Find(path.back());
  if (target->role == Role::kNone) {
    return Status::InvalidArgument("target " + V(path.back()) +
                                   " has no role (lane or intersection); targets must be "
                                   "dropoff, pickup, charging or parking vertices");
  }
  return Status::Ok();
}

// Target booking (rules.h): nobody else's pending request or grant ends at
// `target`, and no car stands there that has no plan to leave.
Status CheckTarget(const LedgerState& s, const std::string& car, VertexId target) {
  for (GrantId id : s.GrantsTo(target)) {
    const GrantRecord& g = s.active_grants.at(id);
    if (g.car_id != car) {
      return Status::FailedPrecondition("target " + V(target) + " is booked by " + g.car_id +
                                        " (grant " + std::to_string(id) + ", path " +
                                        FormatPath(g.path) + "); choose another target");
    }
  }
  for (RequestId id : s.RequestsTo(target)) {
    const RequestRecord& w = s.waiting.at(id);
    if (w.car_id != car) {
      return Status::FailedPrecondition("target " + V(target) + " is booked by " + w.car_id +
                                        " (waiting request " + std::to_string(id) +
                                        "); choose another target");
    }
  }
  const HoldRecord* h = s.FindHold(target);
  if (h == nullptr || h->holder == car) return Status::Ok();
  switch (h->kind) {
    case HoldKind::kBlocked:
      return Status::FailedPrecondition("target " + V(target) +
                                        " is blocked by an operator; unblock it first or "
                                        "choose another target");
    case HoldKind::kQuarantined:
      // A lost car or one in doubt: the request may wait (it is dead, so it
      // holds nobody back, and is reported as a stall) until the car resyncs
      // elsewhere or an operator force-releases the vertex.
      return Status::Ok();
    case HoldKind::kOccupied:
    case HoldKind::kReserved:
      if (s.ActiveGrantOf(h->holder) == nullptr && s.WaitingOf(h->holder) == nullptr) {
        return Status::FailedPrecondition(h->holder + " is parked on " + V(target) +
                                          " with no grant or request taking it away; send it "
                                          "elsewhere first");
      }
      return Status::Ok();  // it is leaving, or asks to (figure-9 precedence)
  }
  return Status::Ok();
}

// Every hold of the car becomes quarantined as of audit row `seq`: a lost
// car, or one whose position is in doubt, may stand on any of them.
void QuarantineHolds(Txn& txn, const std::string& car_id, AuditSeq seq) {
  const std::set<VertexId> held = txn.state().HoldsOf(car_id);
  for (VertexId v : held) {
    HoldRecord h = *txn.state().FindHold(v);
    h.kind = HoldKind::kQuarantined;
    h.since_seq = seq;
    txn.UpdateHold(std::move(h));
  }
}

// The car's hold of `vertex`, or why it has none.
Result<const HoldRecord*> OwnHold(const LedgerState& state, const std::string& car,
                                  VertexId vertex) {
  const HoldRecord* h = state.FindHold(vertex);
  if (h == nullptr) {
    return Status::FailedPrecondition(car + " holds no vertex " + V(vertex) + " (it is free)");
  }
  if (h->holder != car) {
    return Status::PermissionDenied("vertex " + V(vertex) + " is held by " + HolderName(*h) +
                                    ", not " + car + "; a car can only touch its own holds");
  }
  return h;
}

// Rule P3: a car does not drive onto a vertex it holds in doubt.
Status CheckNoOwnDoubt(const LedgerState& state, const std::string& car,
                       const std::vector<VertexId>& path) {
  for (std::size_t i = 1; i < path.size(); ++i) {
    const HoldRecord* h = state.FindHold(path[i]);
    if (h != nullptr && h->holder == car && h->kind == HoldKind::kQuarantined) {
      return Status::FailedPrecondition(
          "vertex " + V(path[i]) + " is in doubt (quarantined by " + car +
          "'s resync elsewhere): a robot may stand on it; a path must avoid it until an "
          "operator confirms it is empty (Admin.ForceRelease)");
    }
  }
  return Status::Ok();
}

// Held vertices a car may still drive on: all but those held in doubt.
std::size_t UsableHolds(const LedgerState& state, const std::string& car) {
  std::size_t n = 0;
  for (VertexId v : state.HoldsOf(car)) n += state.FindHold(v)->kind != HoldKind::kQuarantined;
  return n;
}

std::string Join(const std::set<VertexId>& vertices) {
  std::string out;
  for (VertexId v : vertices) out += (out.empty() ? "" : ",") + V(v);
  return out;
}

std::string RobotText(const std::optional<RobotId>& robot) {
  return robot ? " robot=" + std::to_string(*robot) : std::string();
}


// F4: `grant` is cut before `before` (a vertex of its path it claims); the
// car stops on the vertex before it. What it holds beyond is released (it
// never got there: it may not pass a claim), and the rest of the path is
// queued again under the grant's request id, its old FIFO place — unless its
// car is lost, which asks for nothing.
void CutBefore(Txn& txn, const GrantRecord& grant, VertexId before, const std::string& why,
               const std::string& cause, bool requeue) {
  const LedgerState& s = txn.state();
  const auto at = static_cast<std::size_t>(
      std::find(grant.path.begin(), grant.path.end(), before) - grant.path.begin());
  GrantRecord cut = grant;
  cut.path.resize(at);
  std::vector<VertexId> rest(grant.path.begin() + static_cast<long>(at) - 1, grant.path.end());
  std::optional<RequestId> requeued;
  if (requeue) requeued = grant.request_id ? *grant.request_id : txn.NextRequestId();
  if (requeued) {
    // Cut a second time: the rest already waiting goes on from where this
    // grant ended before.
    if (auto again = s.waiting.find(*requeued); again != s.waiting.end()) {
      rest.insert(rest.end(), again->second.path.begin() + 1, again->second.path.end());
    }
  }
  const AuditSeq seq = txn.Audit(
      {.kind = AuditKind::kCut,
       .car_id = grant.car_id,
       .vertex_id = before,
       .grant_id = grant.grant_id,
       .request_id = requeued,
       .detail = "requeue=" + (requeued ? FormatPath(rest) : std::string("none")) +
                 " cause=" + (cause.empty() ? std::string("none") : cause) + " reason=" + why},
      cut.path);
  for (std::size_t i = at; i < grant.path.size(); ++i) {
    const HoldRecord* h = s.FindHold(grant.path[i]);
    if (h != nullptr && h->holder == grant.car_id && h->kind == HoldKind::kReserved) {
      ReleaseHold(txn, grant.path[i], "reason=cut");
    }
  }
  const HoldRecord* last = s.FindHold(cut.path.back());
  const bool there = last != nullptr && last->holder == grant.car_id &&
                     last->kind != HoldKind::kReserved;
  cut.state = cut.path.size() < 2 || there ? GrantState::kDone : GrantState::kActive;
  txn.PutGrant(std::move(cut));
  if (requeued) {
    txn.PutRequest(
        RequestRecord{*requeued, grant.car_id, rest, RequestState::kWaiting, std::nullopt, seq});
  }
}

// F3: a claimed vertex nobody holds goes to the first grant in its queue.
void HandOver(Txn& txn, VertexId vertex, const GrantRecord& to) {
  std::string from = "-";
  const auto& erased = txn.change().erase_holds;
  for (auto it = erased.rbegin(); it != erased.rend(); ++it) {
    if (it->vertex_id == vertex) {
      from = it->holder;
      break;
    }
  }
  const AuditSeq seq = txn.Audit({.kind = AuditKind::kHandoff,
                                  .car_id = to.car_id,
                                  .vertex_id = vertex,
                                  .grant_id = to.grant_id,
                                  .request_id = std::nullopt,
                                  .detail = "from=" + from + " to=" + to.car_id});
  txn.InsertHold(HoldRecord{vertex, to.car_id, HoldKind::kReserved, to.grant_id, seq});
}

// F4 for a car about to be quarantined: its own claims go while its holds
// still say which of them it reached; it asks for nothing until it resyncs.
void CutOwnClaims(Txn& txn, const std::string& car_id, const std::string& cause) {
  if (!txn.state().pipelining) return;
  const GrantRecord* g = txn.state().ActiveGrantOf(car_id);
  if (g == nullptr) return;
  const std::vector<VertexId> claims = follow::ClaimsOf(txn.state(), *g);
  if (claims.empty()) return;
  const GrantRecord grant = *g;
  CutBefore(txn, grant, claims.front(), car_id + " is lost: it drives no further", cause, false);
}

// F3 and F4 after every operation: first every claim whose vertex will not
// be released (F1 no longer holds for it) is cut, then every claimed vertex
// that is free is handed over; repeated until nothing changes. Each round
// shortens a grant or hands over a claim, so it ends.
void Settle(Txn& txn) {
  const LedgerState& s = txn.state();
  if (!s.pipelining) return;
  const std::string cause = txn.change().audit.empty()
                                ? std::string()
                                : std::string(AuditKindName(txn.change().audit.back().kind));
  while (true) {
    const follow::Queues queues = follow::ClaimQueues(s);
    std::optional<std::tuple<GrantId, VertexId, std::string>> cut;
    for (const auto& [id, claims] : s.claims()) {  // the grants with claims, ascending id
      const GrantRecord& g = s.active_grants.at(id);
      const CarRecord* car = s.FindCar(g.car_id);
      if (car != nullptr && !car->lost && !car->in_doubt) continue;
      cut.emplace(id, claims.front(), g.car_id + " is lost: it drives no further");
      break;
    }
    for (const auto& [v, queue] : queues) {
      if (cut) break;
      const GrantRecord& first = s.active_grants.at(queue.front());
      if (const HoldRecord* h = s.FindHold(v)) {
        if (auto why = follow::WhyNotLeading(s, *h, first.grant_id)) {
          cut.emplace(first.grant_id, v, *why);
          break;
        }
      }
      for (std::size_t k = 1; k < queue.size() && !cut; ++k) {
        for (std::size_t j = 0; j < k; ++j) {
          const GrantRecord& ahead = s.active_grants.at(queue[j]);
          if (s.paused.count(ahead.car_id) > 0) {  // F6
            cut.emplace(queue[k], v, ahead.car_id + " is paused by an operator");
            break;
          }
          if (ahead.path.back() == v) {
            cut.emplace(queue[k], v,
                        "vertex " + V(v) + " is the end of " + ahead.car_id + "'s grant " +
                            std::to_string(ahead.grant_id));
            break;
          }
        }
      }
    }
    if (cut) {
      const GrantRecord grant = s.active_grants.at(std::get<0>(*cut));
      const CarRecord* car = s.FindCar(grant.car_id);
      const bool asks = car != nullptr && !car->lost && !car->in_doubt;
      CutBefore(txn, grant, std::get<1>(*cut), std::get<2>(*cut), cause, asks);
      continue;
    }
    bool handed = false;
    for (const auto& [v, queue] : queues) {
      if (s.FindHold(v) != nullptr) continue;
      HandOver(txn, v, s.active_grants.at(queue.front()));
      handed = true;
    }
    if (!handed) return;
  }
}

}  // namespace

Result<Session> Attach(const Lot& lot, Txn& txn, const std::string& car_id, VertexId vertex,
                       std::optional<RobotId> robot, Granted& granted) {
  VALET_RETURN_IF_ERROR(CheckCarId("car id", car_id));
  VALET_RETURN_IF_ERROR(CheckVertex(lot, vertex));
  const LedgerState& s = txn.state();
  const CarRecord* known = s.FindCar(car_id);
  const HoldRecord* here = s.FindHold(vertex);
  if (here != nullptr && here->holder != car_id) {
    return Status::FailedPrecondition("vertex " + V(vertex) + " is " +
                                      std::string(HoldKindName(here->kind)) + " by " +
                                      HolderName(*here) + "; " + car_id + " cannot stand there");
  }
  if (known == nullptr || !known->active) {
    const Epoch epoch = known == nullptr ? 1 : known->epoch + 1;
    if (here != nullptr) {
      // Rule P1: what a departed car left in doubt is not where it enters.
      return Status::FailedPrecondition("vertex " + V(vertex) + " is in doubt (quarantined by " +
                                        car_id + " before it left); an operator must confirm "
                                        "it is empty (Admin.ForceRelease) before a car enters there");
    }
    const AuditSeq seq = txn.Audit({.kind = AuditKind::kEnter,
                                    .car_id = car_id,
                                    .vertex_id = vertex,
                                    .grant_id = std::nullopt,
                                    .request_id = std::nullopt,
                                    .detail = "epoch=" + std::to_string(epoch) + RobotText(robot)});
    txn.PutCar(CarRecord{car_id, epoch, false, true, robot, false});
    txn.InsertHold(HoldRecord{vertex, car_id, HoldKind::kOccupied, std::nullopt, seq});
    return Session{car_id, epoch, vertex, false, {}};
  }

  // Resync. Rule P1 (rules.h): the car stands on `vertex`; what it held
  // behind it on its grant is released only when the same robot reports
  // from further along that grant; every other vertex it held stays, in doubt.
  const Epoch epoch = known->epoch + 1;
  const bool same_robot = !(known->robot_id && robot && *known->robot_id != *robot);
  std::set<VertexId> keep = {vertex};
  std::set<VertexId> behind;
  const GrantRecord* grant = s.ActiveGrantOf(car_id);
  std::optional<GrantRecord> ended;
  GrantState end_state = GrantState::kRevoked;
  if (grant != nullptr) {
    auto at = std::find(grant->path.begin(), grant->path.end(), vertex);
    if (at == grant->path.end() || !same_robot || known->in_doubt) {
      ended = *grant;
    } else {
      behind.insert(grant->path.begin(), at);
      if (vertex == grant->path.back()) {
        ended = *grant;  // it reports from its target: the mission is done
        end_state = GrantState::kDone;
      } else {
        for (auto it = at; it != grant->path.end(); ++it) {
          const HoldRecord* h = s.FindHold(*it);
          if (h != nullptr && h->holder == car_id) keep.insert(*it);
        }
      }
    }
  }
  WithdrawAll(txn, car_id, "reason=resync");
  const std::set<VertexId> held = s.HoldsOf(car_id);
  std::set<VertexId> doubt;
  for (VertexId v : held) {
    if (keep.count(v) > 0) continue;
    if (behind.count(v) > 0) {
      ReleaseHold(txn, v, "reason=resync");
    } else {
      doubt.insert(v);
    }
  }
  if (ended) EndGrant(txn, *ended, end_state);
  const AuditSeq seq = txn.Audit(
      {.kind = AuditKind::kResync,
       .car_id = car_id,
       .vertex_id = vertex,
       .grant_id = ended ? std::nullopt : (grant ? std::optional(grant->grant_id) : std::nullopt),
       .request_id = std::nullopt,
       .detail = "epoch=" + std::to_string(epoch) + RobotText(robot) +
                 (doubt.empty() ? "" : " in_doubt=" + Join(doubt))});
  for (VertexId v : keep) {
    const HoldRecord* h = txn.state().FindHold(v);
    if (h == nullptr) {
      txn.InsertHold(HoldRecord{v, car_id, HoldKind::kOccupied, std::nullopt, seq});
    } else {
      HoldRecord updated = *h;
      updated.kind = v == vertex ? HoldKind::kOccupied : HoldKind::kReserved;
      updated.since_seq = seq;
      txn.UpdateHold(std::move(updated));
    }
  }
  for (VertexId v : doubt) {
    HoldRecord h = *txn.state().FindHold(v);
    h.kind = HoldKind::kQuarantined;
    h.since_seq = seq;
    txn.UpdateHold(std::move(h));
  }
  txn.PutCar(CarRecord{car_id, epoch, false, true, robot ? robot : known->robot_id, false});
  PromoteWaiting(txn, granted);
  return Session{car_id, epoch, vertex, true, std::vector<VertexId>(doubt.begin(), doubt.end())};
}

Result<ReserveOutcome> Reserve(const Lot& lot, Txn& txn, const ReserveRequest& r,
                               Granted& granted) {
  const LedgerState& s = txn.state();
  VALET_RETURN_IF_ERROR(CheckCar(s, r.car_id, r.epoch).status());
  VALET_RETURN_IF_ERROR(CheckPath(lot, r.path));
  VALET_RETURN_IF_ERROR(CheckNoOwnDoubt(s, r.car_id, r.path));
  const HoldRecord* start = s.FindHold(r.path.front());
  if (start == nullptr || start->holder != r.car_id || start->kind != HoldKind::kOccupied) {
    std::string stands;
    for (VertexId v : s.HoldsOf(r.car_id)) {
      if (s.FindHold(v)->kind == HoldKind::kOccupied) stands += (stands.empty() ? "" : ",") + V(v);
    }
    return Status::FailedPrecondition("the path starts at " + V(r.path.front()) + " but " +
                                      r.car_id + " stands on " +
                                      (stands.empty() ? std::string("no vertex") : stands) +
                                      "; a path must start where the car stands");
  }
  if (s.grants_closed) {
    return Status::FailedPrecondition("the lot grants no new paths: " + *s.grants_closed);
  }
  if (const GrantRecord* g = s.ActiveGrantOf(r.car_id)) {
    return Status::FailedPrecondition(r.car_id + " already has grant " +
                                      std::to_string(g->grant_id) + " (" + FormatPath(g->path) +
                                      ") in progress; finish it or stop it first");
  }
  if (const RequestRecord* w = s.WaitingOf(r.car_id)) {
    return Status::FailedPrecondition(r.car_id + " already waits with request " +
                                      std::to_string(w->request_id) + "; withdraw it first");
  }

  VALET_RETURN_IF_ERROR(CheckTarget(s, r.car_id, r.path.back()));

  ReserveOutcome out;
  out.request_id = txn.NextRequestId();
  const AuditSeq requested = txn.Audit({.kind = AuditKind::kRequest,
                                        .car_id = r.car_id,
                                        .vertex_id = r.path.back(),
                                        .grant_id = std::nullopt,
                                        .request_id = out.request_id,
                                        .detail = r.wait ? "wait=1" : "wait=0"},
                                       r.path);
  out.conflicts =
      ConflictsFor(s, WaitGraph(s), follow::ClaimQueues(s), r.car_id, r.path, out.request_id);
  if (out.conflicts.empty()) {
    out.kind = ReserveOutcome::Kind::kGranted;
    out.grant = GrantPath(txn, r.car_id, r.epoch, r.path, out.request_id);
    // A grant through a vertex makes it one that may be followed (F1): a
    // request waiting behind this car may go now.
    if (s.pipelining) PromoteWaiting(txn, granted);
    return out;
  }
  const std::string why = "blocked_by=" + DescribeConflicts(out.conflicts);
  if (r.wait) {
    out.kind = ReserveOutcome::Kind::kWaiting;
    txn.Audit({.kind = AuditKind::kWait,
               .car_id = r.car_id,
               .vertex_id = r.path.back(),
               .grant_id = std::nullopt,
               .request_id = out.request_id,
               .detail = why});
    txn.PutRequest(RequestRecord{out.request_id, r.car_id, r.path, RequestState::kWaiting,
                                 std::nullopt, requested});
  } else {
    out.kind = ReserveOutcome::Kind::kDenied;
    txn.Audit({.kind = AuditKind::kDeny,
               .car_id = r.car_id,
               .vertex_id = r.path.back(),
               .grant_id = std::nullopt,
               .request_id = out.request_id,
               .detail = why});
  }
  return out;
}

Status Withdraw(Txn& txn, const std::string& car_id, Epoch epoch, RequestId request,
                const std::string& reason, Granted& granted) {
  const LedgerState& s = txn.state();
  auto it = s.waiting.find(request);
  if (it == s.waiting.end()) {
    return Status::NotFound("no waiting request " + std::to_string(request) +
                            " (already granted, withdrawn or never made)");
  }
  if (it->second.car_id != car_id) {
    return Status::PermissionDenied("request " + std::to_string(request) + " belongs to " +
                                    it->second.car_id + ", not " + car_id);
  }
  const CarRecord* car = s.FindCar(car_id);
  if (car->epoch != epoch) {
    return Status::Aborted("stale epoch " + std::to_string(epoch) + " for " + car_id);
  }
  RequestRecord w = it->second;
  txn.Audit({.kind = AuditKind::kWithdraw,
             .car_id = car_id,
             .vertex_id = std::nullopt,
             .grant_id = std::nullopt,
             .request_id = request,
             .detail = "reason=" + reason});
  w.state = RequestState::kWithdrawn;
  txn.PutRequest(std::move(w));
  PromoteWaiting(txn, granted);
  return Status::Ok();
}

Status Arrive(const Lot& lot, Txn& txn, const std::string& car_id, Epoch epoch, VertexId vertex,
              Granted& granted) {
  const LedgerState& s = txn.state();
  VALET_RETURN_IF_ERROR(CheckCar(s, car_id, epoch).status());
  VALET_RETURN_IF_ERROR(CheckVertex(lot, vertex));
  auto hold = OwnHold(s, car_id, vertex);
  if (!hold.ok()) {
    if (hold.status().code() == Code::kFailedPrecondition) {
      return Status::FailedPrecondition(car_id + " has no reservation for vertex " + V(vertex) +
                                        "; it must not drive onto it");
    }
    return hold.status();
  }
  const GrantRecord* grant = s.ActiveGrantOf(car_id);
  // R6: entering again, on this grant, a vertex it never left since an
  // earlier one is an arrival of this grant (it may be the target).
  if ((*hold)->kind == HoldKind::kOccupied &&
      (grant == nullptr || !KeepForGrant(txn, **hold, *grant))) {
    return Status::Ok();  // repeated report
  }
  if ((*hold)->kind == HoldKind::kQuarantined) {
    return Status::FailedPrecondition("vertex " + V(vertex) + " is in doubt (quarantined): " +
                                      car_id + " has no reservation for it and must not drive "
                                      "onto it; a robot may stand there");
  }
  HoldRecord h = *s.FindHold(vertex);
  if (grant != nullptr) {
    // F3: a car enters a claimed vertex only once it is handed over, so it
    // cannot be beyond one either.
    auto to = std::find(grant->path.begin(), grant->path.end(), vertex);
    for (VertexId claimed : to == grant->path.end() ? std::vector<VertexId>{}
                                                    : follow::ClaimsOf(s, *grant)) {
      auto at = std::find(grant->path.begin(), grant->path.end(), claimed);
      if (at < to) {
        return Status::FailedPrecondition(
            car_id + " must not drive onto " + V(vertex) + " yet: vertex " + V(claimed) +
            " before it on grant " + std::to_string(grant->grant_id) +
            " is not handed to it (it follows " + follow::Leader(s, follow::ClaimQueues(s),
                                                                 claimed, grant->grant_id) +
            ")");
      }
    }
  }
  const bool done = grant != nullptr && grant->path.back() == vertex;
  const AuditSeq seq = txn.Audit({.kind = AuditKind::kArrive,
                                  .car_id = car_id,
                                  .vertex_id = vertex,
                                  .grant_id = h.grant_id,
                                  .request_id = std::nullopt,
                                  .detail = done ? "grant_done=1" : ""});
  h.kind = HoldKind::kOccupied;
  h.since_seq = seq;
  txn.UpdateHold(std::move(h));
  if (done) EndGrant(txn, *grant, GrantState::kDone);
  // The end of a cut grant lets its re-queued request go (F4).
  if (s.pipelining) PromoteWaiting(txn, granted);
  return Status::Ok();
}

Status Release(const Lot& lot, Txn& txn, const std::string& car_id, Epoch epoch, VertexId vertex,
               Granted& granted) {
  const LedgerState& s = txn.state();
  VALET_RETURN_IF_ERROR(CheckCar(s, car_id, epoch).status());
  VALET_RETURN_IF_ERROR(CheckVertex(lot, vertex));
  VALET_ASSIGN_OR_RETURN(auto hold, OwnHold(s, car_id, vertex));
  if (hold->kind == HoldKind::kQuarantined) {
    // Rule P2: the car's word does not clear a doubt, an operator's does.
    return Status::FailedPrecondition(
        "vertex " + V(vertex) + " is in doubt (quarantined): " + car_id +
        " reporting it left does not say no other robot stands there; an operator confirms "
        "it is empty with Admin.ForceRelease");
  }
  // R6: the robot left a vertex its grant drives back through: it stays
  // the car's, reserved for that grant.
  if (const GrantRecord* g = s.ActiveGrantOf(car_id); g != nullptr && KeepForGrant(txn, *hold, *g)) {
    return Status::Ok();
  }
  if (UsableHolds(s, car_id) == 1) {
    return Status::FailedPrecondition(
        "vertex " + V(vertex) + " is the only vertex " + car_id +
        " holds; a car in the lot always stands somewhere (it leaves the lot at pick-up)");
  }
  const GrantRecord* grant = s.ActiveGrantOf(car_id);
  const bool gives_up_target = grant != nullptr && grant->path.back() == vertex;
  const std::optional<GrantRecord> ended =
      gives_up_target ? std::optional<GrantRecord>(*grant) : std::nullopt;
  ReleaseHold(txn, vertex, gives_up_target ? "grant_revoked=1" : "");
  if (ended) EndGrant(txn, *ended, GrantState::kRevoked);
  PromoteWaiting(txn, granted);
  return Status::Ok();
}

Status StopAt(const Lot& lot, Txn& txn, const std::string& car_id, Epoch epoch, VertexId vertex,
              const std::string& reason, Granted& granted) {
  const LedgerState& s = txn.state();
  VALET_RETURN_IF_ERROR(CheckCar(s, car_id, epoch).status());
  VALET_RETURN_IF_ERROR(CheckVertex(lot, vertex));
  const GrantRecord* grant = s.ActiveGrantOf(car_id);
  if (grant == nullptr) return Status::FailedPrecondition(car_id + " has no grant in progress");
  auto at = std::find(grant->path.begin(), grant->path.end(), vertex);
  const HoldRecord* h = s.FindHold(vertex);
  if (at == grant->path.end() || h == nullptr || h->holder != car_id) {
    return Status::FailedPrecondition("vertex " + V(vertex) + " is not on the part of grant " +
                                      std::to_string(grant->grant_id) + " that " + car_id +
                                      " still holds");
  }
  const auto keep = static_cast<std::size_t>(at - grant->path.begin()) + 1;
  GrantRecord cut = *grant;
  cut.path.resize(keep);
  const bool arrived = h->kind == HoldKind::kOccupied;
  txn.Audit({.kind = AuditKind::kStop,
             .car_id = car_id,
             .vertex_id = vertex,
             .grant_id = grant->grant_id,
             .request_id = std::nullopt,
             .detail = "reason=" + reason},
            cut.path);
  const GrantRecord whole = *grant;
  for (std::size_t i = keep; i < whole.path.size(); ++i) {
    const HoldRecord* ahead = s.FindHold(whole.path[i]);
    if (ahead != nullptr && ahead->holder == car_id && ahead->kind == HoldKind::kReserved) {
      ReleaseHold(txn, whole.path[i], "reason=stop");
    }
  }
  cut.state = arrived || cut.path.size() < 2 ? GrantState::kDone : GrantState::kActive;
  txn.PutGrant(std::move(cut));
  PromoteWaiting(txn, granted);
  return Status::Ok();
}

Status Quarantine(Txn& txn, const std::string& car_id, Epoch epoch, const std::string& reason,
                  Granted& granted) {
  const LedgerState& s = txn.state();
  const CarRecord* car = s.FindCar(car_id);
  if (car == nullptr) return Status::NotFound("unknown car '" + car_id + "'");
  // A session's end is news only while it is the car's session: a process
  // that reconnected (a newer epoch) already stands where it says.
  if (epoch != car->epoch) {
    return Status::Aborted("stale epoch " + std::to_string(epoch) + " for " + car_id + " (current " +
                           std::to_string(car->epoch) + "): a newer session owns the car");
  }
  if (!car->active) return Status::FailedPrecondition(car_id + " has left the lot");
  if (car->lost) return Status::Ok();  // already quarantined
  CarRecord lost = *car;
  WithdrawAll(txn, car_id, "reason=lost");
  CutOwnClaims(txn, car_id, "quarantine");
  const AuditSeq seq = txn.Audit({.kind = AuditKind::kQuarantine,
                                  .car_id = car_id,
                                  .vertex_id = std::nullopt,
                                  .grant_id = std::nullopt,
                                  .request_id = std::nullopt,
                                  .detail = "reason=" + reason});
  QuarantineHolds(txn, car_id, seq);
  lost.lost = true;
  txn.PutCar(std::move(lost));
  PromoteWaiting(txn, granted);
  return Status::Ok();
}

Result<PoseOutcome> FollowPose(const Lot& lot, Txn& txn, const std::string& car_id, Epoch epoch,
                               const std::vector<VertexId>& at, const std::string& reason,
                               Granted& granted) {
  const LedgerState& s = txn.state();
  VALET_RETURN_IF_ERROR(CheckCar(s, car_id, epoch).status());
  for (VertexId v : at) VALET_RETURN_IF_ERROR(CheckVertex(lot, v));
  const std::set<VertexId> here(at.begin(), at.end());
  PoseOutcome out;
  // C3 first: the grant ahead goes, so what is left is what the robot may be on.
  std::set<VertexId> occupy = here;
  if (const GrantRecord* g = s.ActiveGrantOf(car_id)) {
    const GrantRecord grant = *g;
    std::optional<VertexId> next;  // the first vertex of the path still reserved
    for (VertexId v : grant.path) {
      const HoldRecord* h = s.FindHold(v);
      if (h != nullptr && h->holder == car_id && h->kind == HoldKind::kReserved) {
        next = v;
        break;
      }
    }
    if (next) occupy.insert(*next);
    const std::set<VertexId> held = s.HoldsOf(car_id);  // a copy: releasing changes it
    for (VertexId v : held) {
      const HoldRecord* h = s.FindHold(v);
      if (h->kind == HoldKind::kReserved && occupy.count(v) == 0) {
        ReleaseHold(txn, v, "reason=off_path");
        out.released.push_back(v);
      }
    }
    EndGrant(txn, grant, GrantState::kRevoked);
  }
  // C1, C2.
  for (VertexId v : occupy) {
    const HoldRecord* h = txn.state().FindHold(v);
    if (h != nullptr && h->holder != car_id) {
      out.contested.push_back(Conflict{v, h->holder, h->kind, std::nullopt});
      continue;
    }
    // C2: what it already occupies, or holds in doubt, stays as it is, with
    // no row (a repeated OFF_PATH report).
    if (h != nullptr && h->kind != HoldKind::kReserved) continue;
    const AuditSeq seq = txn.Audit({.kind = AuditKind::kOccupy,
                                    .car_id = car_id,
                                    .vertex_id = v,
                                    .grant_id = std::nullopt,
                                    .request_id = std::nullopt,
                                    .detail = "reason=" + reason});
    if (h == nullptr) {
      txn.InsertHold(HoldRecord{v, car_id, HoldKind::kOccupied, std::nullopt, seq});
      out.taken.push_back(v);
    } else {
      HoldRecord updated = *h;
      updated.kind = HoldKind::kOccupied;
      updated.grant_id = std::nullopt;
      updated.since_seq = seq;
      txn.UpdateHold(std::move(updated));
      out.kept.push_back(v);
    }
  }
  PromoteWaiting(txn, granted);
  return out;
}

Status MarkInDoubt(Txn& txn, const std::string& car_id, const std::string& reason,
                   Granted& granted) {
  const LedgerState& s = txn.state();
  const CarRecord* car = s.FindCar(car_id);
  if (car == nullptr) return Status::NotFound("unknown car '" + car_id + "'");
  if (!car->active) return Status::FailedPrecondition(car_id + " has left the lot");
  if (reason.empty()) return Status::InvalidArgument("putting a car in doubt needs a reason");
  CarRecord doubted = *car;
  WithdrawAll(txn, car_id, "reason=in_doubt");
  const AuditSeq seq = txn.Audit({.kind = AuditKind::kInDoubt,
                                  .car_id = car_id,
                                  .vertex_id = std::nullopt,
                                  .grant_id = std::nullopt,
                                  .request_id = std::nullopt,
                                  .detail = "reason=" + reason});
  QuarantineHolds(txn, car_id, seq);
  if (const GrantRecord* g = s.ActiveGrantOf(car_id)) EndGrant(txn, *g, GrantState::kRevoked);
  doubted.in_doubt = true;
  txn.PutCar(std::move(doubted));
  PromoteWaiting(txn, granted);
  return Status::Ok();
}

// Rules C4, C5 (rules.h): every check first, then the car stands on
// `order.vertex` alone.
Result<ResyncOutcome> ResyncCar(const Lot& lot, Txn& txn, const ResyncOrder& order,
                                Granted& granted) {
  const LedgerState& s = txn.state();
  const std::string& car_id = order.car_id;
  const std::string v = V(order.vertex);
  const CarRecord* car = s.FindCar(car_id);
  if (car == nullptr) return Status::NotFound("unknown car " + QuoteForMessage(car_id));
  const Vertex* vertex = lot.Find(order.vertex);
  if (vertex == nullptr) {
    return Status::NotFound("unknown vertex " + v + " in lot '" + lot.name() + "'");
  }
  if (order.reason.empty()) return Status::InvalidArgument("a resync needs a reason");
  if (!car->active) return Status::FailedPrecondition(car_id + " has left the lot");
  if (car->lost) {
    return Status::FailedPrecondition(car_id + " is lost (no stream to hear a resync); its next "
                                      "hello resyncs it from where its robot stands");
  }
  if (order.epoch != car->epoch) {
    return Status::Aborted("stale epoch " + std::to_string(order.epoch) + " for " + car_id +
                           " (current " + std::to_string(car->epoch) +
                           "): the pose is from an older session; try again");
  }
  if (!order.pose) {
    return Status::FailedPrecondition(
        car_id + " has reported no pose in this session, so nothing says its robot is within "
        "vertex " + v + "'s radius; wait for its OFF_PATH report or its next pose");
  }
  const double distance = std::hypot(order.pose->x - vertex->position.x,
                                     order.pose->y - vertex->position.y);
  const double radius = lot.policy().vertex_radius;
  char where[160];
  std::snprintf(where, sizeof where, "x=%.2f y=%.2f distance=%.2f", order.pose->x, order.pose->y,
                distance);
  if (!(distance <= radius)) {
    char text[200];
    std::snprintf(text, sizeof text,
                  "%s's last reported pose (%.2f, %.2f) is %.2f from vertex %d, farther than "
                  "its radius %.2f",
                  car_id.c_str(), order.pose->x, order.pose->y, distance, order.vertex, radius);
    return Status::FailedPrecondition(std::string(text) +
                                      "; resync it on the vertex its robot stands on");
  }
  const HoldRecord* here = s.FindHold(order.vertex);
  if (here != nullptr && here->holder != car_id) {
    return Status::FailedPrecondition("vertex " + v + " is " +
                                      std::string(HoldKindName(here->kind)) + " by " +
                                      HolderName(*here) + "; " + car_id +
                                      " cannot be resynced there until it is free");
  }
  if (const GrantRecord* g = s.ActiveGrantOf(car_id)) {
    return Status::FailedPrecondition(
        car_id + " drives grant " + std::to_string(g->grant_id) + " (path " +
        FormatPath(g->path) + "), so its pose may already be old; a resync is for a car that "
        "stands (off its path, or in doubt): pause it or let it finish first");
  }
  const std::set<VertexId> held = s.HoldsOf(car_id);  // a copy: releasing changes it
  if (order.automatic) {
    std::set<VertexId> doubt;
    for (VertexId h : held) {
      if (s.FindHold(h)->kind == HoldKind::kQuarantined) doubt.insert(h);
    }
    if (car->in_doubt || !doubt.empty()) {
      return Status::FailedPrecondition(
          "the position of " + car_id + " is in doubt" +
          (doubt.empty() ? std::string() : " (vertices " + Join(doubt) + ")") +
          "; its pose cannot settle a doubt about another robot, so only an operator resyncs "
          "it (Admin.ResyncCar)");
    }
  }

  const std::optional<HoldRecord> stands = here ? std::optional(*here) : std::nullopt;
  CarRecord resynced = *car;
  resynced.in_doubt = false;
  WithdrawAll(txn, car_id, "reason=resync");
  ResyncOutcome out;
  out.distance = distance;
  std::set<VertexId> released;
  for (VertexId h : held) {
    if (h == order.vertex) continue;
    ReleaseHold(txn, h, "reason=resync");
    released.insert(h);
  }
  out.released.assign(released.begin(), released.end());
  // The replay reads a resync row's "in_doubt=" list (rule P1): this one
  // leaves nothing in doubt, said before the reason so that no text of the
  // reason can be read as that list.
  const AuditSeq seq =
      txn.Audit({.kind = AuditKind::kResync,
                 .car_id = car_id,
                 .vertex_id = order.vertex,
                 .grant_id = std::nullopt,
                 .request_id = std::nullopt,
                 .detail = "epoch=" + std::to_string(car->epoch) +
                           " by=" + (order.automatic ? "server" : "operator") + " " + where +
                           (out.released.empty() ? "" : " released=" + Join(released)) +
                           " in_doubt= reason=" + order.reason});
  if (!stands) {
    txn.InsertHold(HoldRecord{order.vertex, car_id, HoldKind::kOccupied, std::nullopt, seq});
  } else {
    HoldRecord updated = *stands;
    updated.kind = HoldKind::kOccupied;
    updated.since_seq = seq;
    txn.UpdateHold(std::move(updated));
  }
  txn.PutCar(std::move(resynced));
  PromoteWaiting(txn, granted);
  return out;
}

Status Leave(Txn& txn, const std::string& car_id, Epoch epoch, const std::string& reason,
             Granted& granted) {
  const LedgerState& s = txn.state();
  VALET_ASSIGN_OR_RETURN(auto car, CheckCar(s, car_id, epoch));
  CarRecord gone = *car;
  WithdrawAll(txn, car_id, "reason=leave");
  txn.Audit({.kind = AuditKind::kLeave,
             .car_id = car_id,
             .vertex_id = std::nullopt,
             .grant_id = std::nullopt,
             .request_id = std::nullopt,
             .detail = "reason=" + reason});
  const std::set<VertexId> held = s.HoldsOf(car_id);
  for (VertexId v : held) {
    // Rule P2: a vertex in doubt stays so; the car leaving says nothing of
    // the robot that may stand there.
    if (s.FindHold(v)->kind != HoldKind::kQuarantined) ReleaseHold(txn, v, "reason=leave");
  }
  if (const GrantRecord* g = s.ActiveGrantOf(car_id)) EndGrant(txn, *g, GrantState::kRevoked);
  gone.active = false;
  txn.PutCar(std::move(gone));
  PromoteWaiting(txn, granted);
  return Status::Ok();
}

Status Block(const Lot& lot, Txn& txn, VertexId vertex, const std::string& reason) {
  VALET_RETURN_IF_ERROR(CheckVertex(lot, vertex));
  if (reason.empty()) return Status::InvalidArgument("blocking a vertex needs a reason");
  if (const HoldRecord* h = txn.state().FindHold(vertex)) {
    if (h->kind == HoldKind::kBlocked) {
      return Status::FailedPrecondition("vertex " + V(vertex) + " is already blocked");
    }
    return Status::FailedPrecondition("vertex " + V(vertex) + " is " +
                                      std::string(HoldKindName(h->kind)) + " by " + h->holder +
                                      "; wait until it is free or force-release it first");
  }
  const AuditSeq seq = txn.Audit({.kind = AuditKind::kBlock,
                                  .car_id = std::nullopt,
                                  .vertex_id = vertex,
                                  .grant_id = std::nullopt,
                                  .request_id = std::nullopt,
                                  .detail = "reason=" + reason});
  txn.InsertHold(HoldRecord{vertex, std::string(kOperatorHolder), HoldKind::kBlocked,
                            std::nullopt, seq});
  return Status::Ok();
}

Status Unblock(const Lot& lot, Txn& txn, VertexId vertex, const std::string& reason,
               Granted& granted) {
  VALET_RETURN_IF_ERROR(CheckVertex(lot, vertex));
  const HoldRecord* h = txn.state().FindHold(vertex);
  if (h == nullptr || h->kind != HoldKind::kBlocked) {
    return Status::FailedPrecondition("vertex " + V(vertex) + " is not blocked");
  }
  txn.Audit({.kind = AuditKind::kUnblock,
             .car_id = std::nullopt,
             .vertex_id = vertex,
             .grant_id = std::nullopt,
             .request_id = std::nullopt,
             .detail = "reason=" + reason});
  txn.EraseHold(vertex);
  PromoteWaiting(txn, granted);
  return Status::Ok();
}

Status CheckForceRelease(const LedgerState& state, const HoldRecord& hold) {
  if (hold.kind == HoldKind::kBlocked || hold.kind == HoldKind::kQuarantined) return Status::Ok();
  const CarRecord* car = state.FindCar(hold.holder);
  if (car == nullptr || !car->active || car->lost) return Status::Ok();
  // Rule P4: a connected car's hold is where its robot stands or drives.
  const std::string v = V(hold.vertex_id);
  const std::string instead =
      "pause it (Admin.Pause), let it finish or send it elsewhere (Admin.SendCar); if its robot "
      "was moved by hand, take the car over (Admin.TakeOverCar): its holds are then "
      "quarantined and this vertex can be force-released";
  if (hold.kind == HoldKind::kOccupied) {
    return Status::FailedPrecondition("vertex " + v + " is occupied by " + hold.holder +
                                      ", which is connected (not lost): its robot stands there, "
                                      "and freeing it would let another car be granted it. " +
                                      instead);
  }
  const GrantRecord* grant = state.ActiveGrantOf(hold.holder);
  return Status::FailedPrecondition(
      "vertex " + v + " is reserved ahead of " + hold.holder + " on its grant" +
      (grant != nullptr ? " " + std::to_string(grant->grant_id) + " (path " +
                              FormatPath(grant->path) + ")"
                        : std::string()) +
      ", and " + hold.holder + " is connected (not lost): it may be driving onto it. " + instead);
}

Status ForceRelease(const Lot& lot, Txn& txn, VertexId vertex, const std::string& reason,
                    Granted& granted) {
  VALET_RETURN_IF_ERROR(CheckVertex(lot, vertex));
  if (reason.empty()) return Status::InvalidArgument("a force-release needs a reason");
  const LedgerState& s = txn.state();
  const HoldRecord* h = s.FindHold(vertex);
  if (h == nullptr) return Status::FailedPrecondition("vertex " + V(vertex) + " is already free");
  VALET_RETURN_IF_ERROR(CheckForceRelease(s, *h));
  const HoldRecord hold = *h;
  const GrantRecord* grant = s.ActiveGrantOf(hold.holder);
  const std::optional<GrantRecord> ended =
      grant != nullptr && grant->path.back() == vertex ? std::optional(*grant) : std::nullopt;
  txn.Audit({.kind = AuditKind::kForceRelease,
             .car_id = hold.holder == kOperatorHolder ? std::nullopt : std::optional(hold.holder),
             .vertex_id = vertex,
             .grant_id = hold.grant_id,
             .request_id = std::nullopt,
             .detail = "was=" + std::string(HoldKindName(hold.kind)) + " reason=" + reason});
  txn.EraseHold(vertex);
  if (ended) EndGrant(txn, *ended, GrantState::kRevoked);
  PromoteWaiting(txn, granted);
  return Status::Ok();
}

Status Record(Txn& txn, AuditKind kind, const std::optional<std::string>& car_id,
              std::optional<VertexId> vertex, const std::string& detail) {
  if (IsLedgerKind(kind)) {
    return Status::InvalidArgument("event kind '" + std::string(AuditKindName(kind)) +
                                   "' is reserved for the ledger's own changes");
  }
  txn.Audit({.kind = kind, .car_id = car_id, .vertex_id = vertex, .grant_id = std::nullopt,
             .request_id = std::nullopt, .detail = detail});
  return Status::Ok();
}

Status Pause(Txn& txn, const std::vector<std::string>& cars,
             const std::optional<std::string>& car_id, const std::string& reason, bool paused,
             Granted& granted) {
  txn.Audit({.kind = paused ? AuditKind::kPause : AuditKind::kResume,
             .car_id = car_id,
             .vertex_id = std::nullopt,
             .grant_id = std::nullopt,
             .request_id = std::nullopt,
             .detail = "reason=" + reason + " cars=" + std::to_string(cars.size())});
  for (const std::string& car : cars) {
    if (paused) {
      txn.Pause(car);
    } else {
      txn.Resume(car);
    }
  }
  PromoteWaiting(txn, granted);  // F6: cuts behind the paused, grants after a resume
  return Status::Ok();
}

Status CloseGrants(Txn& txn, const std::string& reason) {
  if (reason.empty()) return Status::InvalidArgument("closing the lot to new grants needs a reason");
  if (txn.state().grants_closed) return Status::Ok();
  txn.Audit({.kind = AuditKind::kCloseGrants,
             .car_id = std::nullopt,
             .vertex_id = std::nullopt,
             .grant_id = std::nullopt,
             .request_id = std::nullopt,
             .detail = "reason=" + reason});
  txn.CloseGrants(reason);
  return Status::Ok();
}

void PromoteWaiting(Txn& txn, Granted& granted) {
  Settle(txn);
  const LedgerState& s = txn.state();
  if (s.grants_closed) return;
  // Granting never frees anything, so one FIFO pass finds every grantable one.
  std::vector<RequestId> order;
  for (const auto& [id, w] : s.waiting) order.push_back(id);
  // Both rebuilt only after a grant changes the state: built per waiter,
  // the claim queues alone made a pass quadratic in the waiters.
  std::optional<WaitGraph> graph;
  std::optional<follow::Queues> queues;
  for (RequestId id : order) {
    auto it = s.waiting.find(id);
    if (it == s.waiting.end()) continue;
    const RequestRecord w = it->second;
    const HoldRecord* start = s.FindHold(w.path.front());
    if (start == nullptr || start->holder != w.car_id) continue;  // left its start: stays waiting
    // A cut follower (F4) first finishes the grant it was cut to.
    if (s.ActiveGrantOf(w.car_id) != nullptr) continue;
    if (!graph) {
      graph.emplace(s);
      queues = follow::ClaimQueues(s);
    }
    if (!ConflictsFor(s, *graph, *queues, w.car_id, w.path, id).empty()) continue;
    graph.reset();
    const CarRecord* car = s.FindCar(w.car_id);
    Grant g = GrantPath(txn, w.car_id, car->epoch, w.path, id);
    RequestRecord done = w;
    done.state = RequestState::kGranted;
    done.grant_id = g.grant_id;
    txn.PutRequest(std::move(done));
    granted.emplace_back(id, std::move(g));
  }
}

std::vector<std::vector<std::string>> FindDeadlocks(const LedgerState& state) {
  // Edges are what really blocks each waiter now: holders of its path and
  // the earlier waiters it is queued behind (after the figure-9 exemption).
  // With pipelining, followers wait for the cars ahead of them (F5).
  std::map<std::string, std::set<std::string>> waits_for = follow::FollowEdges(state);
  const WaitGraph graph(state);
  const follow::Queues& queues = follow::ClaimQueues(state);
  for (const auto& [id, w] : state.waiting) {
    // A cut follower's request waits for its own grant to end first.
    if (state.ActiveGrantOf(w.car_id) != nullptr) continue;
    for (const Conflict& c : ConflictsFor(state, graph, queues, w.car_id, w.path, id)) {
      if (c.holder != kOperatorHolder) waits_for[w.car_id].insert(c.holder);
    }
  }
  // Each car waits for at most one request, so cycles are found by a DFS
  // with colours; the graph is tiny (cars, not vertices).
  std::vector<std::vector<std::string>> cycles;
  std::set<std::vector<std::string>> seen;
  std::map<std::string, int> colour;  // 0 new, 1 on stack, 2 done
  std::vector<std::string> stack;
  std::function<void(const std::string&)> visit = [&](const std::string& car) {
    colour[car] = 1;
    stack.push_back(car);
    auto edges = waits_for.find(car);
    if (edges != waits_for.end()) {
      for (const std::string& next : edges->second) {
        if (colour[next] == 1) {
          auto from = std::find(stack.begin(), stack.end(), next);
          std::vector<std::string> cycle(from, stack.end());
          std::rotate(cycle.begin(), std::min_element(cycle.begin(), cycle.end()), cycle.end());
          if (seen.insert(cycle).second) cycles.push_back(std::move(cycle));
        } else if (colour[next] == 0) {
          visit(next);
        }
      }
    }
    stack.pop_back();
    colour[car] = 2;
  };
  for (const auto& [car, edges] : waits_for) {
    if (colour[car] == 0) visit(car);
  }
  return cycles;
}

}  // namespace valet::rules

namespace valet::rules {

std::map<RequestId, std::vector<Conflict>> WaitingFor(const LedgerState& state) {
  const WaitGraph graph(state);
  const follow::Queues queues = follow::ClaimQueues(state);
  std::map<RequestId, std::vector<Conflict>> out;
  for (const auto& [id, w] : state.waiting) {
    out[id] = ConflictsFor(state, graph, queues, w.car_id, w.path, id);
  }
  return out;
}

std::vector<Stall> FindStalls(const LedgerState& state) {
  const WaitGraph graph(state);
  std::vector<Stall> out;
  for (const auto& [id, w] : state.waiting) {
    if (graph.Live(id)) continue;
    if (state.ActiveGrantOf(w.car_id) != nullptr) continue;  // a cut follower still driving
    const HoldRecord* start = state.FindHold(w.path.front());
    if (start == nullptr || start->holder != w.car_id) continue;
    // Follow the first reason each dead request is dead until it ends in
    // something no plan will free; a chain that comes back on itself is a
    // wait-for cycle, reported as a deadlock instead.
    Stall stall{id, w.car_id, w.path, {w.car_id}, 0, {}, {}};
    std::set<std::string> seen = {w.car_id};
    const RequestRecord* at = &w;
    bool ends = false;
    while (at != nullptr && !ends) {
      const RequestRecord* next = nullptr;
      for (std::size_t i = 1; i < at->path.size(); ++i) {
        const HoldRecord* h = state.FindHold(at->path[i]);
        if (h == nullptr || h->holder == at->car_id) continue;
        if (h->kind == HoldKind::kBlocked || h->holder == kOperatorHolder) {
          stall = Stall{id, w.car_id, w.path, stall.chain, at->path[i], h->holder,
                        "vertex " + V(at->path[i]) + " is blocked by an operator"};
          ends = true;
        } else if (h->kind == HoldKind::kQuarantined) {
          const CarRecord* holder = state.FindCar(h->holder);
          const bool lost = holder == nullptr || holder->lost;
          stall = Stall{id, w.car_id, w.path, stall.chain, at->path[i], h->holder,
                        lost ? h->holder + " is lost; its vertex " + V(at->path[i]) +
                                   " stays quarantined until it resyncs or an operator "
                                   "force-releases it"
                             : h->holder + "'s position is in doubt; its vertex " +
                                   V(at->path[i]) +
                                   " stays quarantined until an operator force-releases it"};
          ends = true;
        } else if (graph.Moving(h->holder)) {
          continue;
        } else if (const RequestRecord* r = state.WaitingOf(h->holder)) {
          if (graph.Live(r->request_id)) continue;
          if (!seen.insert(h->holder).second) break;  // a cycle: FindDeadlocks reports it
          stall.chain.push_back(h->holder);
          next = r;
        } else {
          stall = Stall{id, w.car_id, w.path, stall.chain, at->path[i], h->holder,
                        h->holder + " stands on " + V(at->path[i]) + " with no grant or request"};
          ends = true;
        }
        break;
      }
      at = next;
    }
    if (ends) out.push_back(std::move(stall));
  }
  return out;
}

}  // namespace valet::rules
