// The reservation ledger: who holds which vertex of the lot, granted whole
// paths at a time, with an audit row for every change (docs/design.md, invariants
// 1–8). This is a library without gRPC; the RPC layer translates.
//
// Threading: one writer thread owns the Store and the in-memory state. Every
// public method hands it a task and blocks until the task's transaction is
// durable (or has failed), so callers on any thread see linearizable
// operations. Tasks queued together are committed as a group in a single
// transaction; each caller is still answered only after that commit.
#ifndef VALET_SERVER_LEDGER_LEDGER_H_
#define VALET_SERVER_LEDGER_LEDGER_H_

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "common/status.h"
#include "server/ledger/ledger_state.h"
#include "server/lot/lot.h"
#include "server/metrics/ledger_metrics.h"
#include "server/store/store.h"

namespace valet {

class Txn;

// Why a vertex of a requested path cannot be had now.
struct Conflict {
  VertexId vertex = 0;
  std::string holder;                    // a car id, or kOperatorHolder
  std::optional<HoldKind> kind;          // set when the vertex is held
  std::optional<RequestId> queued_behind; // set when an earlier waiting request needs it
  std::string Describe() const;          // "vertex 10 occupied by car-2"
};

// "vertex 6 reserved by car-a; vertex 10 wanted by earlier request 3 of car-b"
std::string DescribeConflicts(const std::vector<Conflict>& conflicts);

// A vertex of a pipelined grant its car may not enter yet: it is handed
// over (a `handoff` row, LedgerListener::on_handoff) when `after` has left it
// (rules.h F3).
struct Claim {
  VertexId vertex = 0;
  std::string after;  // the car immediately ahead of it in the vertex's queue
  bool operator==(const Claim&) const = default;
};

struct Grant {
  GrantId grant_id = 0;
  std::string car_id;
  Epoch epoch = 0;
  std::vector<VertexId> path;  // path[0] is where the car stood
  // Vertices of path[1:] not clear yet, in path order; the others are clear
  // (held by the car). Empty: the whole path is clear (always so without
  // policy.pipelining).
  std::vector<Claim> claims;
};

// A claimed vertex handed to its follower, in one transaction with the
// leader's release (rules.h F3).
struct HandOff {
  GrantId grant_id = 0;
  std::string car_id;  // the follower, now holding `vertex` reserved
  VertexId vertex = 0;
  std::string from;    // the car that left it
};

// A follower's grant cut before a vertex that will not be released
// (rules.h F4): it now ends at path.back(), where the car stops.
struct Cut {
  GrantId grant_id = 0;
  std::string car_id;
  VertexId before = 0;                 // the first vertex it may no longer enter
  std::vector<VertexId> path;          // the grant as cut
  std::optional<RequestId> requeued;   // the request waiting again for the rest, in its old place
  std::string reason;
};

struct ReserveRequest {
  std::string car_id;
  Epoch epoch = 0;
  std::vector<VertexId> path;  // starts where the car stands; ends at a role vertex
  bool wait = false;           // false: fail fast on conflict; true: queue (FIFO)
};

struct ReserveOutcome {
  enum class Kind { kGranted, kWaiting, kDenied } kind = Kind::kDenied;
  RequestId request_id = 0;
  Grant grant;                       // kGranted
  std::vector<Conflict> conflicts;   // kWaiting, kDenied
};

// A waiting request that no moving car will unblock (rules::FindStalls).
struct Stall {
  RequestId request_id = 0;
  std::string car_id;                // the waiter
  std::vector<VertexId> path;        // what it waits for
  std::vector<std::string> chain;    // waiting cars, from car_id to the last waiter
  VertexId at = 0;                   // the vertex the last waiter cannot have
  std::string blocker;               // a car id, or kOperatorHolder
  std::string why;                   // "car-0 stands on 3 with no grant or request"
  // "car-1 -> car-0: car-0 stands on 3 with no grant or request"
  std::string Describe() const;
};

struct Session {
  std::string car_id;
  Epoch epoch = 0;
  VertexId vertex = 0;
  bool resumed = false;  // true: a known car resynced; false: it entered the lot
  // Vertices the car held that its resync left in doubt (quarantined, rule
  // P1 in rules.h): a robot may stand there until an operator confirms.
  std::vector<VertexId> in_doubt;
};

// Called on the writer thread after the commit that caused them.
// REQUIRES: callbacks return quickly and never call back into the Ledger.
struct LedgerListener {
  std::function<void(const AuditRecord&)> on_audit;
  std::function<void(RequestId, const Grant&)> on_granted;  // a waiting request was granted
  std::function<void(const std::vector<std::string>& cycle)> on_deadlock;
  std::function<void(const Stall&)> on_stall;  // once per stall, when it appears
  std::function<void(const HandOff&)> on_handoff;  // a follower may enter a vertex now
  std::function<void(const Cut&)> on_cut;          // a follower's grant was cut
};

struct LedgerOptions {
  std::function<std::int64_t()> now_ms;  // default: system clock, ms since the epoch
  std::size_t max_group = 64;            // tasks committed together at most; 1 disables grouping
  LedgerListener listener;
  metrics::LedgerMetrics metrics;        // commits, their latency and size; none by default
};

// What FollowPose did: the vertices taken as occupied by the car, and the
// ones at its pose that another car (or an operator) holds.
struct PoseOutcome {
  std::vector<VertexId> taken;        // newly occupied by the car (audited "occupy")
  std::vector<VertexId> kept;         // already the car's, now occupied
  std::vector<VertexId> released;     // reserved ahead of it, given up
  std::vector<Conflict> contested;    // held by someone else: both must stop
};

// A resync: the car's robot stands within `vertex`'s radius, and the ledger
// is to have it standing there alone (rules.h, C4 and C5).
struct ResyncOrder {
  std::string car_id;
  Epoch epoch = 0;            // the session the pose came from (fencing)
  VertexId vertex = 0;
  std::optional<Point> pose;  // the car's last reported pose; unset: it reported none
  std::string reason;         // written to the audit row
  bool automatic = false;     // C5: the server's own after OFF_PATH; else an operator's (C4)
};

struct ResyncOutcome {
  double distance = 0;              // of the pose from the vertex
  std::vector<VertexId> released;   // the car's other holds, given up, ascending
};

// A consistent copy of the ledger's state, for queries.
struct LedgerSnapshot {
  std::vector<HoldRecord> holds;           // by vertex id
  std::vector<CarRecord> cars;             // by car id
  std::vector<GrantRecord> active_grants;  // by grant id
  std::vector<RequestRecord> waiting;      // FIFO
  AuditSeq last_seq = 0;
  std::vector<std::vector<std::string>> deadlocks;  // current wait-for cycles
  std::vector<Stall> stalls;                        // current stalls
  // For every waiting request: what holds it back now (DescribeConflicts).
  std::map<RequestId, std::string> waiting_for;
};

// The committed state as of one change, never modified once published:
// what readers use without entering the writer's queue (Ledger::View).
struct LedgerView {
  LedgerState state;
  std::uint64_t version = 0;  // 1, 2, ...: one per publication
  // UNAVAILABLE while the store is unhealthy; `state` is then the last one
  // the store confirmed.
  Status health;
};

// How much a snapshot computes: the records alone, or also the wait-for
// analysis (deadlocks, stalls, what each waiting request waits for), which
// walks the whole wait-for graph.
enum class SnapshotDetail { kRecords, kFull };

struct LedgerStats {
  std::uint64_t commits = 0;       // transactions
  std::uint64_t tasks = 0;         // operations committed
  std::uint64_t failed_commits = 0;
};

class Ledger {
 public:
  // Loads the committed state from `store`. `lot` must outlive the Ledger.
  static Result<std::unique_ptr<Ledger>> Open(const Lot& lot, std::unique_ptr<Store> store,
                                              LedgerOptions options = {});
  ~Ledger();  // finishes queued tasks, then stops the writer

  Ledger(const Ledger&) = delete;
  Ledger& operator=(const Ledger&) = delete;

  // A car starts a session standing on `vertex`, driving `robot` (unset: not
  // said). A new (or departed) car enters: the vertex must be free. A known
  // car resyncs: its epoch is bumped (fencing the old session), it keeps
  // `vertex` and the part of its grant ahead of it. What lies behind on that
  // grant is released only when the same robot reports from further along
  // it; any other vertex it held stays quarantined, in doubt (rules.h, P1).
  Result<Session> Attach(const std::string& car_id, VertexId vertex,
                         std::optional<RobotId> robot = std::nullopt);

  // All or nothing (invariant 2). Waiting requests hold nothing (3) and are
  // granted FIFO against conflicting ones (4). A vertex held by another car —
  // the target included (5) — is a conflict.
  Result<ReserveOutcome> Reserve(const ReserveRequest& request);
  // A waiting request is given up (cancelled or expired call).
  Status Withdraw(const std::string& car_id, Epoch epoch, RequestId request, std::string reason);

  // The car reached a reserved vertex; it now occupies it. Reaching the end
  // of its grant completes the grant. A vertex behind one it still claims
  // (rules.h F3) is refused: it may not drive past its leader.
  // `grant_done`, when given, says whether this arrival completed the car's
  // grant — decided in the same transaction, so no cut or hand-over
  // committed between a look and the arrival can make it wrong.
  Status Arrive(const std::string& car_id, Epoch epoch, VertexId vertex,
                bool* grant_done = nullptr);
  // The car has left `vertex`'s radius (or gives up a reserved vertex ahead).
  Status Release(const std::string& car_id, Epoch epoch, VertexId vertex);

  // Reserve, Arrive and Release without a thread waiting for the commit:
  // `done` gets the same answer on the writer's thread once the commit's
  // outcome is known. It must be quick and must not call the ledger's
  // blocking forms (the writer would wait for itself); hand the answer to
  // another thread for anything more. A thousand cars' reports then group
  // into one commit however few threads serve the calls.
  void Reserve(const ReserveRequest& request,
               std::function<void(Result<ReserveOutcome>)> done);
  // `done`'s bool is Arrive's `grant_done`.
  void Arrive(const std::string& car_id, Epoch epoch, VertexId vertex,
              std::function<void(Result<bool>)> done);
  void Release(const std::string& car_id, Epoch epoch, VertexId vertex,
               std::function<void(Status)> done);
  // The car's grant now ends at `vertex` (stop at next vertex); the rest of
  // the path is released.
  Status StopAt(const std::string& car_id, Epoch epoch, VertexId vertex, std::string reason);
  // The car's stream is lost: everything it holds stays blocked, quarantined,
  // until it resyncs (Attach) or an operator force-releases. `epoch` is the
  // lost session's: once the car has a newer one it is Aborted, and changes
  // nothing (the end of a replaced stream must not quarantine its successor).
  Status Quarantine(const std::string& car_id, Epoch epoch, std::string reason);
  // The car reports it is not where its grant says (OFF_PATH): the ledger
  // follows the robot, not the plan (rules.h, C1-C3). `at` are the vertices
  // whose radius or lane corridor contains its reported pose
  // (server/lot/corridor.h VerticesAt).
  Result<PoseOutcome> FollowPose(const std::string& car_id, Epoch epoch,
                                 const std::vector<VertexId>& at, std::string reason);
  // The car's position is in doubt (an operator took it over, or it is off
  // its path): its waiting requests are withdrawn, its grant ends, every
  // vertex it holds is quarantined, and it may do nothing until it resyncs
  // (rules.h, P5). Connected or not.
  Status MarkInDoubt(const std::string& car_id, std::string reason);
  // The car's robot stands within `order.vertex`'s radius: the car stands
  // there alone, its other holds released, its doubt cleared (rules.h, C4;
  // C5 when automatic). Refused, changing nothing, when the pose is not
  // within the radius, another holds the vertex, or the car drives a grant.
  Result<ResyncOutcome> ResyncCar(const ResyncOrder& order);
  // The car leaves the lot (handed over to its user): all its holds end,
  // except those in doubt (rules.h, P2).
  Status Leave(const std::string& car_id, Epoch epoch, std::string reason);

  // Operator overrides.
  Status Block(VertexId vertex, std::string reason);
  Status Unblock(VertexId vertex, std::string reason);
  // Frees a blocked vertex, or a quarantined one (a lost car's, or one in
  // doubt): the operator confirms no robot stands there. A vertex occupied
  // or reserved by a car that is not lost is refused (rules.h, P4).
  Status ForceRelease(VertexId vertex, std::string reason);

  // An operator pauses `cars` (paused = true) or resumes them: one audit
  // row (`kind` "pause" or "resume", for `car_id` or, when empty, the lot),
  // and with pipelining the followers behind a paused car are cut and
  // re-queued, granted again once it resumes (rules.h F6).
  Status Pause(const std::vector<std::string>& cars, std::optional<std::string> car_id,
               std::string reason, bool paused);

  // Ordered shutdown, step one: no grant is made from now on — Reserve is
  // refused (FAILED_PRECONDITION) and waiting requests stay waiting. Held
  // vertices are untouched, so moving cars can still stop at their next vertex.
  Status CloseGrants(std::string reason);

  // Audits a server event that changes no hold (obstruction, shutdown, …),
  // in one transaction with the parking manager's rows that changed with it.
  Status Record(AuditKind kind, std::optional<std::string> car_id, std::optional<VertexId> vertex,
                std::string detail, ManagerChange manager = {});
  // The parking manager's rows alone, for a change no audit row of its own
  // records (a car that left the lot: the ledger's leave row did).
  Status SaveManager(ManagerChange manager);
  // The parking manager's state as the database held it at Open.
  const ManagerImage& manager_at_open() const { return manager_at_open_; }

  // The newest committed state, without entering the writer's queue.
  std::shared_ptr<const LedgerView> View();
  // The committed state (from View); UNAVAILABLE, with the store's cause,
  // while the store is unhealthy.
  Result<LedgerSnapshot> ReadSnapshot(SnapshotDetail detail = SnapshotDetail::kFull);
  // The same, empty while the store is unhealthy: for callers that only
  // report (a query answered from an empty lot is still true to the caller
  // that cannot tell). Where an empty answer would mislead ("unknown car"),
  // use ReadSnapshot.
  LedgerSnapshot Snapshot();
  LedgerStats Stats();
  const Lot& lot() const { return lot_; }

 private:
  struct Task;
  class Writer;
  Ledger(const Lot& lot, std::unique_ptr<Store> store, LedgerOptions options, LedgerState state,
         ManagerImage manager);

  using GrantedList = std::vector<std::pair<RequestId, Grant>>;
  template <typename T>
  void Post(std::function<Result<T>(Txn&, GrantedList&)> op,
            std::function<void(Result<T>)> done);
  template <typename T>
  Result<T> Call(std::function<Result<T>(Txn&, GrantedList&)> op);
  Status CallStatus(std::function<Status(Txn&, GrantedList&)> op);

  const Lot& lot_;
  const ManagerImage manager_at_open_;
  std::unique_ptr<Writer> writer_;
};

}  // namespace valet

#endif  // VALET_SERVER_LEDGER_LEDGER_H_
