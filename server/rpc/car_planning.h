// Where a car stands and how it gets to a target, from a ledger snapshot.
// Shared by Fleet.ReservePath (target form) and Admin.SendCar.
#ifndef VALET_SERVER_RPC_CAR_PLANNING_H_
#define VALET_SERVER_RPC_CAR_PLANNING_H_

#include <vector>

#include "common/status.h"
#include "server/ledger/ledger.h"
#include "server/lot/lot.h"

namespace valet::rpc {

// The vertex `car` occupies. A car between two vertices occupies both until
// it reports leaving the first; the one it entered last (the later `arrive`
// row) is where it is, as the ledger committed it — a session's own record
// of the arrival is set only after that commit, and the manager may plan in
// between (a car at 52 was sent from the 50 behind it). `hint` (the
// session's vertex) breaks a tie of holds taken in one row (a resync).
// FAILED_PRECONDITION when it occupies none.
Result<VertexId> StandingVertex(const LedgerSnapshot& snapshot, const std::string& car,
                                VertexId hint);

// One step of StandingVertex over a car's holds in the snapshot's order:
// whether `h` says better than `latest` (null: none yet) where it stands.
// For callers that group every car's holds in one pass.
bool StandsOnRather(const HoldRecord& h, const HoldRecord* latest, VertexId hint);

// Shortest path from where `car` stands to `target`, around vertices that
// other cars stand on (occupied or quarantined) or that are blocked — they
// will not move soon. The target itself is never avoided: an occupied target
// is requested anyway, and waits (figure-9 precedence). When avoiding leaves
// no way, the plain shortest path is used, so a waiting request can still
// queue for it. INVALID_ARGUMENT: unknown target, or one without a role;
// FAILED_PRECONDITION: the car already stands on it, or no path leads there.
Result<std::vector<VertexId>> PlanForCar(const Lot& lot, const LedgerSnapshot& snapshot,
                                         const std::string& car, VertexId from, VertexId target);

}  // namespace valet::rpc

#endif  // VALET_SERVER_RPC_CAR_PLANNING_H_
