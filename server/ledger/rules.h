// The ledger's decisions, one function per operation. Each validates first
// and changes nothing on error; once it starts mutating (through the Txn) it
// finishes. Single-threaded: only the writer thread calls these.
//
// THE RULES, and why each is safe (docs/design.md numbers the invariants).
//
// R1 Exclusive holds. A vertex has at most one hold (the holds table's
//    primary key); every rule that takes a vertex checks it is free or the
//    taker's own. Safe by construction: the database refuses a second row.
//
// R2 Whole paths. Reserve grants path[1:] in one transaction with its audit
//    rows, or grants nothing. A waiting request holds nothing but the vertex
//    its car stands on (no hold-and-wait), so waiting can never be part of a
//    hold cycle that a grant would close.
//
// R3 Target booking. A vertex is the target (last vertex) of at most one
//    waiting request or active grant. Reserve refuses (FAILED_PRECONDITION,
//    naming who booked it) a target that another car's request or grant ends
//    at, a blocked target, and a vertex on
//    which a car stands with no grant or request taking it away ("car-0 is
//    parked on 3"). A target whose occupant has a grant or a waiting request
//    away is accepted: the figure-9 precedence, where the occupant leaves
//    first. Why: two requests for one spot, or a request for a spot a parked
//    car will never leave, wait forever — the freeze of the liveness issue.
//
// R4 Fairness that cannot freeze. A waiting request W is *live* when every
//    vertex of W.path[1:] held by another car is held by a car that is moving
//    (holds a reserved vertex) or whose own waiting request is live (least
//    fixed point: WaitGraph). A later request L is queued behind an earlier
//    W that shares a vertex of path[1:] only when W is live and W does not
//    wait, directly or through other waiters, for L's car (figure 9). A dead
//    W — blocked by an operator block, a quarantine, a car standing with no
//    plan, or a ring of standing waiters — holds nobody back; it regains its
//    FIFO place the moment it becomes live again (its id is its place).
//    Why no live request starves: the wait-for graph restricted to live
//    requests is acyclic. Hold edges among live requests are acyclic because
//    liveness is a least fixed point grounded in moving cars; a queue edge
//    L → W exists only when W does not reach L's car, so no cycle can return
//    through it. Its sinks wait only for moving cars, which free what they
//    pass when their drive ends (no obstruction, no lost car), after which
//    the sink is granted unless a request ahead of it in FIFO order takes a
//    shared vertex first — and that one is granted by the same argument. So
//    a live W is granted after at most the drives of the cars it waits for
//    plus the grants of the live requests older than W that share its
//    vertices (each at most one drive); it can only lose this bound by
//    becoming dead, which is reported (R5).
//
// R5 Stalls and deadlocks are reported. After every commit the writer finds
//    wait-for cycles (FindDeadlocks) and dead requests whose chain of
//    blockers ends in something no plan will free (FindStalls), and audits
//    each new one once (`deadlock`, `stall`), so the lot never freezes
//    silently. The parking manager resolves what it can (make_room).
//
// R6 Revisits. A grant may pass a vertex its car still occupies since an
//    earlier grant (a car that has just arrived is sent back through the
//    vertex behind it, as make_room does). That hold stays the car's for the
//    new grant: the car's report that its robot left it (Release) keeps it
//    reserved for the grant (a `keep` row), and a report that it entered it
//    again without leaving (Arrive) makes it that grant's arrival, after a
//    `keep` row. Why: the robot will be on that vertex again; freeing it on
//    the first report would let another car be granted a vertex a granted
//    robot is about to drive onto (rpc race_test found exactly that).
//    Only a vertex ahead of where the robot is on the grant (follow::Front,
//    the vertex it reached last) is kept: one it passed on this grant is
//    behind it for good, and is released like any other (keeping it would
//    hold a vertex no robot will enter again; crash_storm_test found that).
//
// PIPELINED GRANTS (lot policy `pipelining`, on by default; false keeps R2 as
// written: every vertex of path[1:] free or the car's own). Issue 14.
//
// F1 Following. A path may be granted while vertices of it are held by cars
//    that are leaving them: vertex v held (reserved or occupied) by car L is
//    *followed* when L drives an earlier active grant through v and v is not
//    that grant's last vertex, or when L reached v on an earlier grant and
//    has since reached another vertex (the hold trails behind L, whose robot
//    is leaving v's radius). Never followed: a vertex held by a car without
//    a grant through it (standing, parked, charging), a grant's last vertex
//    (nor a vertex some claimant already queued on ends at), an operator
//    block, a quarantined hold (a lost car's, or one in doubt). Physical
//    exclusivity is unchanged: a followed vertex is *claimed*, not held; the
//    follower may not enter it (Arrive refuses it and anything beyond it)
//    until it is handed over.
// F2 Claim queues. Each vertex's claims form a FIFO queue: the claiming
//    grants in ascending grant id. A grant appends its claims at the end of
//    every queue on its path in the same transaction that reserves its free
//    vertices (the grant row lists them: "claims=5,7 after=car-0,car-0"), so
//    R2's all-or-nothing holds for claims. Claims are the vertices of an
//    active grant ahead of its car that it does not hold (follow.h): derived
//    from grants and holds, never stored apart from them.
// F3 Hand-over. When a claimed vertex is freed (its holder released it: its
//    robot left the radius), it goes in the same transaction to the first
//    grant in its queue, reserved, with a `handoff` row naming both cars
//    ("from=car-0 to=car-1"). After every commit no claimed vertex is free.
// F4 Cuts. After every operation, a claim whose vertex will not be released
//    any more (F1 no longer holds: its holder stopped there — StopAt, an
//    ordered shutdown's stop at next vertex, Pause, an operator's re-route
//    — or is lost or in doubt, or the vertex became a grant's last vertex)
//    is cut: the follower's grant now ends on the vertex before it, where
//    the car stops; what it held beyond (never reached: it may not pass a
//    claim) is released and handed on; the rest of its path waits again
//    under the grant's request id — its old FIFO place (R4) — once the cut
//    grant is done. A `cut` row says what was kept, what waits again, the
//    operation that caused it and why ("reason=car-0 stands on 5 with no
//    grant through it"). A lost car's own claims are cut the same way, with
//    nothing re-queued (it asks for nothing until it resyncs).
// F5 No deadlock, by construction. Follow edges (follower -> the car ahead
//    of it on a claimed vertex) always point from a later grant to an
//    earlier one: a claim is only appended behind earlier grants (F2), a
//    hand-over keeps the queue's order, and a car may not be granted a path
//    through a vertex it holds while other grants queue on it (that would
//    put a later grant ahead of earlier claims: ConflictsFor makes it wait).
//    So the follow graph is acyclic, and the earliest grant of any chain
//    holds every vertex of its path except trailing holds, which their cars
//    free without waiting for anyone: it can always move. Waiting requests
//    hold nothing but their start (R2) and no grant waits for a waiting
//    request, so adding them closes no cycle either; a cut follower's
//    request waits only after its cut grant is done. R3 holds for claims:
//    a target is booked once, and a vertex a claimant ends at is never
//    followed. R4 restated: a car moving on a grant or claiming is moving,
//    and a followed hold blocks no waiter's liveness. R5 restated: a claim
//    behind a moving leader is no stall; a follower behind a leader that
//    stops is cut (F4), and its re-queued request is reported as a stall
//    if nothing will free what it waits for.
// F6 Pause. A car an operator paused is never followed (F1) until resumed:
//    its holds will not be released while it stands still, so each claim
//    queued behind it — on a vertex it holds or one it claims ahead of
//    others — is cut before that vertex (F4, cause=pause) and its request
//    re-queued in its old place; new requests wait instead of claiming. On
//    Resume it may be followed again, and the re-queued requests are granted
//    as F1 allows. Safe: a pause only removes follow edges and ends grants
//    early, so F5's argument holds as it stands; live: the paused car's
//    followers wait as requests (R4) and never behind a car that cannot move.
//
// The audit replay (server/audit/audit_replay.cc) applies R1–R4 and F1–F3 again,
// independently, to every log (with F6: a waiter behind a car that may be
// paused may be overtaken, since the paused car leaves nothing); the randomized checkers (tests/server/ledger,
// tests/server/manager/liveness_test.cc) are the judge.
#ifndef VALET_SERVER_LEDGER_RULES_H_
#define VALET_SERVER_LEDGER_RULES_H_

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "server/ledger/ledger.h"
#include "server/ledger/txn.h"

namespace valet::rules {

// Waiting requests granted by an operation, to be announced after commit.
using Granted = std::vector<std::pair<RequestId, Grant>>;

// Where robots can physically be: rules P1-P5.
//
// The ledger's guarantee "a vertex with a robot on it is never granted"
// rests on holds following robots. Nothing but a car's own reports moves its
// holds, so wherever those reports cannot be trusted to tell where a robot
// is, the vertex stays held. "Position in doubt" names that state: a
// quarantined hold of a car that is not lost (HoldKind::kQuarantined, holder
// the car whose robot may be there), and, for the car, CarRecord::in_doubt.
//
// P1 Resync never frees a vertex a robot may stand on. Attach of a known car
//    from `vertex` keeps `vertex` (occupied) and, if `vertex` is on its
//    active grant, the part of the grant ahead. It releases the vertices
//    behind `vertex` on that grant only when the hello names the same robot
//    as the car's last hello (or either is unknown) and the car is not in
//    doubt: that robot was allowed to drive the grant and is one body, now
//    within `vertex`'s radius, so it is on none of them, and nobody else was
//    granted them. Every other vertex the car held (an off-grant reappearance,
//    another robot, or a car in doubt) becomes quarantined: its robot, or
//    another one, may still stand there. The resync row lists them
//    ("in_doubt=2,5"); the audit replay applies the same. Claims (F2) of
//    that grant at or behind `vertex` are dropped with it: the robot is past
//    them, so waiting to be handed them would hold nothing but a queue.
// P2 Only an operator clears a doubt. A quarantined hold of a car that is
//    not lost is released by ForceRelease alone: the car's own reports
//    (Release, Arrive), its leaving the lot (Leave) and its next resync
//    elsewhere leave it in place. Safe: the doubt is about a robot the car
//    may not be; its word cannot settle it.
// P3 No path through a doubt. Reserve refuses a path through a vertex the car
//    holds in doubt (other cars already conflict with any hold); a car with
//    only in-doubt holds besides the one it stands on cannot release that
//    last one (UsableHolds).
// P4 ForceRelease is for vertices no connected car stands or drives on: a
//    blocked vertex, or a quarantined one. A vertex occupied or reserved by a
//    car that is not lost is refused (FAILED_PRECONDITION naming the car and
//    what to do instead: pause, send elsewhere, or take the car over).
//    Safe: a connected car's holds are exactly where its robot stands or is
//    allowed to drive; freeing one would let another car be granted it.
// P5 MarkInDoubt(car): the car's position is unknown (an operator took it
//    over; the corridor rule for a car off its path). Its waiting requests
//    are withdrawn, its grant ends, every hold it has becomes quarantined
//    and CarRecord::in_doubt is set: CheckCar refuses its calls until it
//    resyncs, and that resync follows P1 as a car in doubt (nothing behind is
//    released). Safe: it only ever keeps more held.
Result<Session> Attach(const Lot& lot, Txn& txn, const std::string& car_id, VertexId vertex,
                       std::optional<RobotId> robot, Granted& granted);
Result<ReserveOutcome> Reserve(const Lot& lot, Txn& txn, const ReserveRequest& request,
                               Granted& granted);
Status Withdraw(Txn& txn, const std::string& car_id, Epoch epoch, RequestId request,
                const std::string& reason, Granted& granted);
Status Arrive(const Lot& lot, Txn& txn, const std::string& car_id, Epoch epoch, VertexId vertex,
              Granted& granted);
Status Release(const Lot& lot, Txn& txn, const std::string& car_id, Epoch epoch, VertexId vertex,
               Granted& granted);
Status StopAt(const Lot& lot, Txn& txn, const std::string& car_id, Epoch epoch, VertexId vertex,
              const std::string& reason, Granted& granted);
Status Quarantine(Txn& txn, const std::string& car_id, Epoch epoch, const std::string& reason,
                  Granted& granted);
// F6: an operator's Pause or Resume of `cars` (rules.h F6).
Status Pause(Txn& txn, const std::vector<std::string>& cars,
             const std::optional<std::string>& car_id, const std::string& reason, bool paused,
             Granted& granted);
// The ledger follows the car, not the plan: rules C1-C3 (issue 20).
//
// A car reports OFF_PATH when its robot is not where its grant says (out of
// the corridor of the edge it drives, or its pose jumped). `at` are the
// vertices whose radius or lane corridor contains the reported pose.
// C1 Free vertices in `at` are taken as occupied by the car ("occupy" row,
//    replayed as such): no other car is granted where the robot actually
//    stands. Safe: it only adds holds, each on a free vertex.
// C2 A vertex in `at` that the car holds reserved becomes occupied
//    ("occupy"); one it already occupies, or holds in doubt (quarantined,
//    P2: its word does not clear a doubt), stays as it is, with no row: a
//    repeated OFF_PATH report writes nothing for what it already holds. One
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
Status MarkInDoubt(Txn& txn, const std::string& car_id, const std::string& reason,
                   Granted& granted);
// Recovery: the ledger has the car where its robot stands (issue 20).
//
// C4 Resync where the robot stands (Admin.ResyncCar, an operator's call).
//    When the car's last reported pose lies within `vertex`'s radius, no
//    other car nor an operator block holds `vertex`, and the car drives no
//    grant, the car stands on `vertex` alone: its waiting requests are
//    withdrawn, every other hold it has (occupied, reserved or quarantined)
//    is released ("release" rows, reason=resync), `vertex` becomes occupied
//    and CarRecord::in_doubt is cleared; the "resync" row says who
//    (by=operator), the pose, its distance and the reason. Refused, changing
//    nothing: unknown car or vertex (NOT_FOUND); a car that left the lot or
//    is lost (it has no stream to hear the resync; its hello resyncs it);
//    a stale epoch (ABORTED: the pose is another session's); no pose
//    reported, or the pose farther from `vertex` than the radius
//    (FAILED_PRECONDITION naming the distance); `vertex` held by another
//    (FAILED_PRECONDITION naming the holder); an active grant
//    (FAILED_PRECONDITION: the car may be moving, its pose already old).
//    Why it never frees a vertex under a robot: a vertex is released only
//    if this car held it, so no other car was granted it (R1) and no other
//    car's robot was allowed onto it; this car's robot is one body whose
//    centre is within `vertex`'s radius, and a car with no grant does not
//    move, so that robot is on none of them. A vertex it held in doubt was
//    held because some robot may be there; the operator's call is the
//    confirmation P2 asks for, as ForceRelease is. The car hears the resync
//    (ServerCommand.resync) and refuses it by reporting OFF_PATH again when
//    its robot is not there: C1 then takes what is at its pose again.
// C5 Automatic resync (by=server). After C1-C3 for an OFF_PATH report, the
//    server resyncs the car as in C4 on its own when the reported pose lies
//    within a vertex's radius, that vertex is free or the car's, no vertex
//    at the pose was contested, and nothing of the car is in doubt (no
//    quarantined hold, CarRecord::in_doubt unset). Why it is safe: it
//    releases only what C1-C3 kept because the car's pose and its plan
//    disagreed (the vertex it last reached, the one it drove to, the lane
//    ends at its pose), each held by this car alone; it takes the car's
//    word for where its own robot stands just as every Release does (a car
//    frees a vertex by reporting it has left its radius). A quarantined hold
//    is a doubt about a robot the car may not be (P1, P2): its pose cannot
//    settle that, so then only an operator resyncs (C4). The stopped car
//    checks its robot's pose again before it takes the resync.
Result<ResyncOutcome> ResyncCar(const Lot& lot, Txn& txn, const ResyncOrder& order,
                                Granted& granted);
Status Leave(Txn& txn, const std::string& car_id, Epoch epoch, const std::string& reason,
             Granted& granted);
Status Block(const Lot& lot, Txn& txn, VertexId vertex, const std::string& reason);
Status Unblock(const Lot& lot, Txn& txn, VertexId vertex, const std::string& reason,
               Granted& granted);
// OK when an operator may free `hold` (P4), else why not and what to do instead.
Status CheckForceRelease(const LedgerState& state, const HoldRecord& hold);
Status ForceRelease(const Lot& lot, Txn& txn, VertexId vertex, const std::string& reason,
                    Granted& granted);
// No grant is made from now on, neither new nor to waiting requests.
Status CloseGrants(Txn& txn, const std::string& reason);
// An event (audit_kind.h); a ledger kind is refused.
Status Record(Txn& txn, AuditKind kind, const std::optional<std::string>& car_id,
              std::optional<VertexId> vertex, const std::string& detail);

// Grants, in FIFO order, every waiting request that no longer conflicts.
void PromoteWaiting(Txn& txn, Granted& granted);

// Wait-for cycles among cars: a waiting car → the cars holding vertices of
// its path. Each cycle is rotated to start at its smallest car id.
std::vector<std::vector<std::string>> FindDeadlocks(const LedgerState& state);

// What holds each waiting request back now: holders of its path and the
// earlier live requests it is queued behind (after the exemptions).
std::map<RequestId, std::vector<Conflict>> WaitingFor(const LedgerState& state);

// Waiting requests that are not live (wait_graph.h) and whose chain of
// blockers ends in a car with no plan to move, an operator block or a lost
// car's quarantine. Chains that loop are deadlocks (FindDeadlocks).
std::vector<Stall> FindStalls(const LedgerState& state);

}  // namespace valet::rules

#endif  // VALET_SERVER_LEDGER_RULES_H_
