// The ledger's decisions, one function per operation. Each validates first
// and changes nothing on error; once it starts mutating (through the Txn) it
// finishes. Single-threaded: only the writer thread calls these.
#ifndef VALET_SERVER_LEDGER_RULES_H_
#define VALET_SERVER_LEDGER_RULES_H_

#include <string>
#include <utility>
#include <vector>

#include "server/ledger/ledger.h"
#include "server/ledger/txn.h"

namespace valet::rules {

// Waiting requests granted by an operation, to be announced after commit.
using Granted = std::vector<std::pair<RequestId, Grant>>;

Result<Session> Attach(const Lot& lot, Txn& txn, const std::string& car_id, VertexId vertex,
                       Granted& granted);
Result<ReserveOutcome> Reserve(const Lot& lot, Txn& txn, const ReserveRequest& request);
Status Withdraw(Txn& txn, const std::string& car_id, Epoch epoch, RequestId request,
                const std::string& reason, Granted& granted);
Status Arrive(const Lot& lot, Txn& txn, const std::string& car_id, Epoch epoch, VertexId vertex);
Status Release(const Lot& lot, Txn& txn, const std::string& car_id, Epoch epoch, VertexId vertex,
               Granted& granted);
Status StopAt(const Lot& lot, Txn& txn, const std::string& car_id, Epoch epoch, VertexId vertex,
              const std::string& reason, Granted& granted);
Status Quarantine(Txn& txn, const std::string& car_id, const std::string& reason,
                  Granted& granted);
// The ledger follows the car, not the plan: rules C1-C3 (issue 20).
//
// A car reports OFF_PATH when its robot is not where its grant says (out of
// the corridor of the edge it drives, or its pose jumped). `at` are the
// vertices whose radius or lane corridor contains the reported pose.
// C1 Free vertices in `at` are taken as occupied by the car ("occupy" row,
//    replayed as such): no other car is granted where the robot actually
//    stands. Safe: it only adds holds, each on a free vertex.
// C2 A vertex in `at` that the car holds becomes occupied ("occupy"); one
//    held by another car or an operator is not touched but returned as
//    contested: the RPC layer stops both cars and tells the operator. Safe:
//    no hold moves from one holder to another.
// C3 The car's active grant ends (revoked). Every vertex it occupied
//    (reported reaching and not leaving) stays held, and the next vertex of
//    the grant — the one it drove to — becomes occupied ("occupy"): the
//    pose may be the wrong one (a localisation jump), and then the robot is
//    still there, or on the lane into that vertex, which no other car can
//    use without it. The vertices reserved beyond it are released, unless
//    in `at`. Safe: the car never reached them, so no robot of its stands
//    there, and no other car could have been granted them.
Result<PoseOutcome> FollowPose(const Lot& lot, Txn& txn, const std::string& car_id, Epoch epoch,
                               const std::vector<VertexId>& at, const std::string& reason,
                               Granted& granted);
Status Leave(Txn& txn, const std::string& car_id, Epoch epoch, const std::string& reason,
             Granted& granted);
Status Block(const Lot& lot, Txn& txn, VertexId vertex, const std::string& reason);
Status Unblock(const Lot& lot, Txn& txn, VertexId vertex, const std::string& reason,
               Granted& granted);
Status ForceRelease(const Lot& lot, Txn& txn, VertexId vertex, const std::string& reason,
                    Granted& granted);
// No grant is made from now on, neither new nor to waiting requests.
Status CloseGrants(Txn& txn, const std::string& reason);
Status Record(Txn& txn, const std::string& kind, const std::optional<std::string>& car_id,
              std::optional<VertexId> vertex, const std::string& detail);

// Grants, in FIFO order, every waiting request that no longer conflicts.
void PromoteWaiting(Txn& txn, Granted& granted);

// Wait-for cycles among cars: a waiting car → the cars holding vertices of
// its path. Each cycle is rotated to start at its smallest car id.
std::vector<std::vector<std::string>> FindDeadlocks(const LedgerState& state);

// Audit kinds that change holds; Record() refuses them.
bool IsHoldKind(std::string_view kind);

}  // namespace valet::rules

#endif  // VALET_SERVER_LEDGER_RULES_H_
