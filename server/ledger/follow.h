// Pipelined grants (rules.h F1-F5): which vertices of an active grant its car
// still waits to be handed (its claims), each vertex's FIFO queue of
// claimants, and whether a hold may be followed. Claims are not stored: they
// are derived from the active grants and the holds, which are, so a reload
// or a restart finds exactly the queues that were committed.
#ifndef VALET_SERVER_LEDGER_FOLLOW_H_
#define VALET_SERVER_LEDGER_FOLLOW_H_

#include <cstddef>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "server/ledger/ledger_state.h"

namespace valet::follow {

// The index on g.path of where its car is: the vertex of the path it
// reached last (the furthest it occupies or holds quarantined, when any is
// quarantined); when it occupies none of them (it is between two radii),
// the one before the first it holds reserved. A car
// holding nothing on its path is taken to be at its end (it claims nothing).
std::size_t Front(const LedgerState& s, const GrantRecord& g);

// F2: the vertices of g.path beyond Front that its car does not hold, in
// path order — what it may not enter until they are handed to it.
// Computed from the holds; LedgerState keeps the result as an index.
std::vector<VertexId> ComputeClaims(const LedgerState& s, const GrantRecord& g);
// The same, read from the state's index.
std::vector<VertexId> ClaimsOf(const LedgerState& s, const GrantRecord& g);

// Every claimed vertex's queue: the claiming grants in ascending grant id,
// which is the order they were appended in (F2). Empty without pipelining.
using Queues = std::map<VertexId, std::vector<GrantId>>;
const Queues& ClaimQueues(const LedgerState& s);

// F1: nullopt when `h`'s car will leave h.vertex_id without waiting for
// grant `follower` — it drives an earlier grant through it and it is not
// that grant's last vertex, or it already reached a later vertex on an
// earlier grant (the hold trails behind it). Else why it may not be followed.
std::optional<std::string> WhyNotLeading(const LedgerState& s, const HoldRecord& h,
                                         GrantId follower);

// The car immediately ahead of `follower` in `vertex`'s queue: the
// claimant before it, else the holder.
std::string Leader(const LedgerState& s, const Queues& queues, VertexId vertex,
                   GrantId follower);

// Follow edges of the wait-for graph (car -> car): a claimant waits for the
// holder of its claimed vertex when that holder drives a grant through it,
// and for every claimant ahead of it in the queue. A trailing hold adds no
// edge: its car frees it without waiting for anyone.
std::map<std::string, std::set<std::string>> FollowEdges(const LedgerState& s);

}  // namespace valet::follow

#endif  // VALET_SERVER_LEDGER_FOLLOW_H_
