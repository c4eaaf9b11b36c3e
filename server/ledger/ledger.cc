#include "server/ledger/ledger.h"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <future>
#include <mutex>
#include <set>
#include <thread>
#include <utility>

#include "common/mutex.h"
#include "server/ledger/rules.h"
#include "server/ledger/txn.h"

namespace valet {

std::string Conflict::Describe() const {
  const std::string who = holder == kOperatorHolder ? std::string("an operator block") : holder;
  if (queued_behind) {
    return "vertex " + std::to_string(vertex) + " wanted by earlier request " +
           std::to_string(*queued_behind) + " of " + who;
  }
  return "vertex " + std::to_string(vertex) + " " +
         std::string(kind ? HoldKindName(*kind) : "held") + " by " + who;
}

std::string DescribeConflicts(const std::vector<Conflict>& conflicts) {
  std::string out;
  for (const Conflict& c : conflicts) {
    if (!out.empty()) out += "; ";
    out += c.Describe();
  }
  return out;
}

std::string Stall::Describe() const {
  std::string out;
  for (const std::string& car : chain) out += (out.empty() ? "" : " -> ") + car;
  return out + ": " + why;
}

// A unit of work for the writer. `run` decides and mutates through the Txn
// and returns its status; `finish` delivers the answer once the outcome of
// the commit is known (`commit` is OK or the store's error).
struct Ledger::Task {
  std::function<Status(Txn&, rules::Granted&)> run;
  std::function<void(const Status& commit)> finish;
};

// Views no reader holds any more, handed back by the shared_ptr's deleter
// on whichever thread dropped the last reference; the mutex orders that
// reader's last read before the writer's next change to the view.
class ViewPool {
 public:
  void Give(const LedgerView* view) {
    std::unique_ptr<LedgerView> owned(const_cast<LedgerView*>(view));
    MutexLock lock(mu_);
    // The newest is the one to bring up to date; an older one is freed
    // (by `owned`, after the lock).
    if (free_ == nullptr || free_->version < owned->version) std::swap(free_, owned);
  }
  std::unique_ptr<LedgerView> Take() {
    MutexLock lock(mu_);
    return std::move(free_);
  }

 private:
  Mutex mu_;
  std::unique_ptr<LedgerView> free_ VALET_GUARDED_BY(mu_);
};

class Ledger::Writer {
 public:
  Writer(const Lot& lot, std::unique_ptr<Store> store, LedgerOptions options, LedgerState state)
      : lot_(lot), store_(std::move(store)), options_(std::move(options)),
        state_(std::move(state)) {
    if (!options_.now_ms) {
      options_.now_ms = [] {
        return std::chrono::duration_cast<std::chrono::milliseconds>(
                   std::chrono::system_clock::now().time_since_epoch())
            .count();
      };
    }
    if (options_.max_group == 0) options_.max_group = 1;
    state_.pipelining = lot_.policy().pipelining;
    for (auto& cycle : rules::FindDeadlocks(state_)) reported_.insert(cycle);
    for (const Stall& stall : rules::FindStalls(state_)) reported_stalls_.insert(StallKey(stall));
    Publish();
    thread_ = std::thread([this] { Loop(); });
  }

  ~Writer() {
    {
      std::lock_guard lock(mu_);
      stopping_ = true;
    }
    cv_.notify_one();
    thread_.join();
  }

  void Post(Task task) {
    {
      std::lock_guard lock(mu_);
      queue_.push_back(std::move(task));
    }
    cv_.notify_one();
  }

  LedgerStats stats() {
    std::lock_guard lock(mu_);
    return stats_;
  }

  std::shared_ptr<const LedgerView> view() {
    MutexLock lock(view_mu_);
    return view_;
  }

 private:
  struct Outcome {
    Status run;
    rules::Granted granted;
    std::size_t audit_rows = 0;
  };

  void Loop() {
    while (true) {
      std::vector<Task> batch;
      {
        std::unique_lock lock(mu_);
        cv_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
        if (queue_.empty()) return;  // stopping, and everything answered
        while (!queue_.empty() && batch.size() < options_.max_group) {
          batch.push_back(std::move(queue_.front()));
          queue_.pop_front();
        }
      }
      RunBatch(batch);
    }
  }

  // Runs tasks against the state, commits their changes together, and
  // answers them. On any failure the state is reloaded and tasks are redone
  // one at a time, so one bad task cannot fail its neighbours.
  void RunBatch(std::vector<Task>& batch) {
    if (!healthy_ && !Reload()) {
      for (Task& t : batch) t.finish(unhealthy_);
      return;
    }
    if (batch.size() > 1) {
      std::vector<Change> changes;
      std::vector<Outcome> outcomes;
      bool clean = true;
      const std::int64_t now = options_.now_ms();
      for (Task& t : batch) {
        Txn txn(state_, now);
        Outcome o;
        o.run = t.run(txn, o.granted);
        if (!o.run.ok() && !txn.empty()) clean = false;  // a rule broke its contract
        o.audit_rows = txn.change().audit.size();
        if (!txn.empty()) changes.push_back(txn.TakeChange());
        outcomes.push_back(std::move(o));
      }
      if (clean) {
        Status commit = changes.empty() ? Status::Ok() : Commit(changes, batch.size());
        if (commit.ok()) {
          Count(changes.empty() ? 0 : 1, batch.size(), false);
          if (changes.empty()) {
            for (Task& t : batch) t.finish(Status::Ok());
            return;
          }
          // The cycles and stalls this group made are committed before any
          // of its callers is answered, so a caller that reads next sees
          // them (invariant 8); announced after the group's own rows.
          reloaded_ = false;
          std::optional<Report> report = CommitReport();
          Publish(reloaded_ ? nullptr : &changes);  // a reload already published them
          for (std::size_t i = 0; i < batch.size(); ++i) batch[i].finish(Status::Ok());
          Announce(changes, outcomes);
          if (report) AnnounceReport(*report);
          return;
        }
        Count(0, 0, true);
      }
      if (!Reload()) {
        for (Task& t : batch) t.finish(unhealthy_);
        return;
      }
    }
    for (Task& t : batch) RunOne(t);
  }

  void RunOne(Task& task) {
    Txn txn(state_, options_.now_ms());
    Outcome o;
    o.run = task.run(txn, o.granted);
    if (txn.empty()) {
      task.finish(Status::Ok());
      return;
    }
    if (!o.run.ok()) {
      // A rule mutated and then failed: never commit half an operation.
      Reload();
      task.finish(Status::Ok());
      return;
    }
    std::vector<Change> changes;
    changes.push_back(txn.TakeChange());
    Status commit = Commit(changes, 1);
    if (!commit.ok()) {
      Count(0, 0, true);
      Reload();
      task.finish(commit);
      return;
    }
    Count(1, 1, false);
    reloaded_ = false;
    std::optional<Report> report = CommitReport();
    Publish(reloaded_ ? nullptr : &changes);  // a reload already published them
    task.finish(Status::Ok());
    std::vector<Outcome> outcomes;
    outcomes.push_back(std::move(o));
    Announce(changes, outcomes);
    if (report) AnnounceReport(*report);
  }

  void Announce(const std::vector<Change>& changes, const std::vector<Outcome>& outcomes) {
    const LedgerListener& l = options_.listener;
    if (l.on_audit) {
      for (const Change& c : changes) {
        for (const AuditRecord& row : c.audit) l.on_audit(row);
      }
    }
    if (l.on_granted) {
      for (const Outcome& o : outcomes) {
        for (const auto& [request, grant] : o.granted) l.on_granted(request, grant);
      }
    }
    if (l.on_handoff || l.on_cut) {
      for (const Change& c : changes) {
        for (const AuditRecord& row : c.audit) AnnounceFollow(row);
      }
    }
  }

  // The value of `key` ("from=") in a row's detail, up to the next space.
  static std::string Word(const std::string& detail, std::string_view key) {
    std::size_t at = detail.find(key);
    while (at != std::string::npos && at > 0 && detail[at - 1] != ' ') at = detail.find(key, at + 1);
    if (at == std::string::npos) return {};
    const std::size_t from = at + key.size();
    const std::size_t end = key == "reason=" ? std::string::npos : detail.find(' ', from);
    return detail.substr(from, end == std::string::npos ? std::string::npos : end - from);
  }

  // Hand-overs and cuts are announced from their audit rows: the rows are
  // what the ledger committed, so a listener hears exactly that.
  void AnnounceFollow(const AuditRecord& row) {
    const LedgerListener& l = options_.listener;
    if (row.kind == AuditKind::kHandoff && l.on_handoff && row.car_id && row.vertex_id &&
        row.grant_id) {
      l.on_handoff(HandOff{*row.grant_id, *row.car_id, *row.vertex_id, Word(row.detail, "from=")});
    } else if (row.kind == AuditKind::kCut && l.on_cut && row.car_id && row.vertex_id &&
               row.grant_id) {
      l.on_cut(Cut{*row.grant_id, *row.car_id, *row.vertex_id, row.path, row.request_id,
                   Word(row.detail, "reason=")});
    }
  }

  static std::string StallKey(const Stall& stall) {
    return std::to_string(stall.request_id) + " " + stall.Describe();
  }

  // New wait-for cycles and stalls, committed, for AnnounceReport.
  struct Report {
    std::vector<AuditRecord> rows;
    std::vector<std::vector<std::string>> cycles;
    std::vector<Stall> stalls;
  };

  // Invariant 8: a new wait-for cycle or stall is audited once, when it
  // appears (again after it has gone and come back). Commits the rows;
  // nullopt when there is nothing new (or the commit failed: then it is
  // tried again after the next change).
  std::optional<Report> CommitReport() {
    std::set<std::vector<std::string>> now;
    for (auto& cycle : rules::FindDeadlocks(state_)) now.insert(std::move(cycle));
    std::vector<std::vector<std::string>> fresh;
    for (const auto& cycle : now) {
      if (reported_.count(cycle) == 0) fresh.push_back(cycle);
    }
    reported_ = now;
    std::set<std::string> stalls_now;
    std::vector<Stall> fresh_stalls;
    for (Stall& stall : rules::FindStalls(state_)) {
      std::string key = StallKey(stall);
      if (reported_stalls_.count(key) == 0) fresh_stalls.push_back(std::move(stall));
      stalls_now.insert(std::move(key));
    }
    reported_stalls_ = std::move(stalls_now);
    if (fresh.empty() && fresh_stalls.empty()) return std::nullopt;
    Txn txn(state_, options_.now_ms());
    for (const Stall& stall : fresh_stalls) {
      txn.Audit({.kind = AuditKind::kStall,
                 .car_id = stall.car_id,
                 .vertex_id = stall.at,
                 .grant_id = std::nullopt,
                 .request_id = stall.request_id,
                 .detail = "chain=" + stall.Describe()});
    }
    for (const auto& cycle : fresh) {
      std::string text;
      for (const std::string& car : cycle) text += car + " -> ";
      text += cycle.front();
      txn.Audit({.kind = AuditKind::kDeadlock,
                 .car_id = cycle.front(),
                 .vertex_id = std::nullopt,
                 .grant_id = std::nullopt,
                 .request_id = std::nullopt,
                 .detail = "cycle=" + text});
    }
    std::vector<Change> changes;
    changes.push_back(txn.TakeChange());
    if (!Commit(changes, 0).ok()) {
      Count(0, 0, true);
      reported_.clear();  // try again after the next commit
      reported_stalls_.clear();
      Reload();
      return std::nullopt;
    }
    Count(1, 0, false);
    return Report{std::move(changes[0].audit), std::move(fresh), std::move(fresh_stalls)};
  }

  void AnnounceReport(const Report& report) {
    const LedgerListener& l = options_.listener;
    if (l.on_audit) {
      for (const AuditRecord& row : report.rows) l.on_audit(row);
    }
    if (l.on_deadlock) {
      for (const auto& cycle : report.cycles) l.on_deadlock(cycle);
    }
    if (l.on_stall) {
      for (const Stall& stall : report.stalls) l.on_stall(stall);
    }
  }

  bool Reload() {
    reloaded_ = true;
    auto image = store_->Load();
    if (!image.ok()) {
      healthy_ = false;
      unhealthy_ = Status::Unavailable("ledger store unavailable: " + image.status().message());
      Publish();
      return false;
    }
    const auto closed = state_.grants_closed;  // not stored: see LedgerState
    const auto paused = state_.paused;
    state_ = LedgerState::FromImage(*image);
    state_.grants_closed = closed;
    state_.paused = paused;
    state_.pipelining = lot_.policy().pipelining;
    healthy_ = true;
    Publish();
    return true;
  }

  // The readers' copy of the committed state (Ledger::View), replaced after
  // every change and before the changing call is answered, so a caller
  // reads its own writes; it keeps every read out of the writer's queue.
  //
  // Copying the whole state per commit took a fifth of the writer's CPU
  // with a thousand cars (issue 15), so a view the readers have let go of
  // comes back to the writer (ViewPool) and is brought up to date by
  // replaying the records of the commits it missed, through the same
  // LedgerState mutators the Txn used. `changes` are this publication's;
  // without them (start, reload) the state is copied whole.
  void Publish(const std::vector<Change>* changes = nullptr) {
    ++published_;
    if (changes == nullptr) {
      missed_.clear();  // a reload: no older view can catch up
    } else {
      missed_.push_back(Missed{published_, RecordsOf(*changes)});
      if (missed_.size() > kMissedKept) missed_.pop_front();
    }
    std::unique_ptr<LedgerView> view = pool_->Take();
    if (view == nullptr || changes == nullptr || !CatchUp(*view)) {
      view = std::make_unique<LedgerView>();
      view->state = state_;
    }
    // What no Change carries: the chain's head, the counters, memory-only flags.
    LedgerState& v = view->state;
    v.last_seq = state_.last_seq;
    v.last_hash = state_.last_hash;
    v.last_grant_id = state_.last_grant_id;
    v.last_request_id = state_.last_request_id;
    v.grants_closed = state_.grants_closed;
    v.pipelining = state_.pipelining;
    v.paused = state_.paused;
    view->version = published_;
    view->health = healthy_ ? Status::Ok() : unhealthy_;
    std::shared_ptr<const LedgerView> shared(
        view.release(), [pool = pool_](const LedgerView* done) { pool->Give(done); });
    std::shared_ptr<const LedgerView> previous;  // let go after the lock: it may be freed
    {
      MutexLock lock(view_mu_);
      previous = std::exchange(view_, std::move(shared));
    }
  }

  // The records a publication changed, one Change per commit in order,
  // without their audit rows or the manager's rows (a view holds neither).
  static std::vector<Change> RecordsOf(const std::vector<Change>& changes) {
    std::vector<Change> out;
    for (const Change& c : changes) {
      Change records;
      records.put_cars = c.put_cars;
      records.put_grants = c.put_grants;
      records.put_requests = c.put_requests;
      records.insert_holds = c.insert_holds;
      records.update_holds = c.update_holds;
      records.erase_holds = c.erase_holds;
      out.push_back(std::move(records));
    }
    return out;
  }

  // Brings `view` (an earlier publication) to the newest records, when
  // every publication since is still kept; false when it is too old.
  bool CatchUp(LedgerView& view) {
    if (missed_.empty() || view.version + missed_.size() < published_) return false;
    for (const Missed& m : missed_) {
      if (m.version <= view.version) continue;
      for (const Change& c : m.changes) Apply(c, view.state);
    }
    return true;
  }

  // In the store's order (records.h): erases, then updates, then inserts,
  // one change after another, which is the order that gives the Txn's state.
  static void Apply(const Change& c, LedgerState& s) {
    for (const HoldRecord& h : c.erase_holds) s.EraseHold(h.vertex_id);
    for (const HoldRecord& h : c.update_holds) s.PutHold(h);
    for (const HoldRecord& h : c.insert_holds) s.PutHold(h);
    for (const CarRecord& car : c.put_cars) s.PutCar(car);
    for (const GrantRecord& g : c.put_grants) s.PutGrant(g);
    for (const RequestRecord& r : c.put_requests) s.PutRequest(r);
  }

  // The store's commit, timed and counted for the metrics: a few relaxed
  // atomic increments, no lock.
  Status Commit(const std::vector<Change>& changes, std::size_t tasks) {
    const metrics::LedgerMetrics& m = options_.metrics;
    const auto start = std::chrono::steady_clock::now();
    Status s = store_->Commit(changes);
    if (m.commit_seconds != nullptr) {
      m.commit_seconds->Observe(
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
    if (!s.ok()) {
      if (m.failed_commits != nullptr) m.failed_commits->Add();
      return s;
    }
    if (m.commits != nullptr) m.commits->Add();
    if (m.tasks_per_commit != nullptr && tasks > 0) {
      m.tasks_per_commit->Observe(static_cast<double>(tasks));
    }
    return s;
  }

  void Count(std::uint64_t commits, std::uint64_t tasks, bool failed) {
    std::lock_guard lock(mu_);
    stats_.commits += commits;
    stats_.tasks += tasks;
    if (failed) ++stats_.failed_commits;
  }

  const Lot& lot_;
  std::unique_ptr<Store> store_;
  LedgerOptions options_;
  LedgerState state_;  // writer thread only
  bool healthy_ = true;
  Status unhealthy_;
  std::set<std::vector<std::string>> reported_;
  std::set<std::string> reported_stalls_;  // StallKey
  std::uint64_t published_ = 0;
  bool reloaded_ = false;  // since the last commit: its changes are in the reloaded state

  // The records of the last few publications, for CatchUp. A reader holds
  // a view for one read, so the one it returns is a publication or two old.
  struct Missed {
    std::uint64_t version;
    std::vector<Change> changes;
  };
  static constexpr std::size_t kMissedKept = 4;
  std::deque<Missed> missed_;
  std::shared_ptr<ViewPool> pool_ = std::make_shared<ViewPool>();

  Mutex view_mu_;
  std::shared_ptr<const LedgerView> view_ VALET_GUARDED_BY(view_mu_);

  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<Task> queue_;  // guarded by mu_
  bool stopping_ = false;   // guarded by mu_
  LedgerStats stats_;       // guarded by mu_
  std::thread thread_;
};

Result<std::unique_ptr<Ledger>> Ledger::Open(const Lot& lot, std::unique_ptr<Store> store,
                                             LedgerOptions options) {
  VALET_ASSIGN_OR_RETURN(auto image, store->Load());
  for (const HoldRecord& h : image.holds) {
    if (!lot.Contains(h.vertex_id)) {
      return Status::FailedPrecondition(
          "the database holds vertex " + std::to_string(h.vertex_id) + " which lot '" +
          lot.name() + "' does not have; is this the database of another lot?");
    }
  }
  LedgerState state = LedgerState::FromImage(image);
  return std::unique_ptr<Ledger>(new Ledger(lot, std::move(store), std::move(options),
                                            std::move(state), std::move(image.manager)));
}

Ledger::Ledger(const Lot& lot, std::unique_ptr<Store> store, LedgerOptions options,
               LedgerState state, ManagerImage manager)
    : lot_(lot),
      manager_at_open_(std::move(manager)),
      writer_(std::make_unique<Writer>(lot, std::move(store), std::move(options),
                                       std::move(state))) {}

Ledger::~Ledger() = default;

template <typename T>
void Ledger::Post(std::function<Result<T>(Txn&, GrantedList&)> op,
                  std::function<void(Result<T>)> done) {
  auto out = std::make_shared<std::optional<Result<T>>>();
  writer_->Post(Task{
      .run = [op = std::move(op), out](Txn& txn, rules::Granted& granted) {
        out->emplace(op(txn, granted));
        return (*out)->status();
      },
      .finish = [out, done = std::move(done)](const Status& commit) {
        if (!commit.ok()) {
          done(commit);
        } else if (!out->has_value()) {
          done(Status::Internal("ledger task did not run"));
        } else {
          done(std::move(**out));
        }
      }});
}

template <typename T>
Result<T> Ledger::Call(std::function<Result<T>(Txn&, GrantedList&)> op) {
  std::promise<Result<T>> promise;
  auto future = promise.get_future();
  Post<T>(std::move(op), [&promise](Result<T> answer) { promise.set_value(std::move(answer)); });
  return future.get();
}

namespace {
struct Done {};  // the value of operations that only succeed or fail
}  // namespace

Status Ledger::CallStatus(std::function<Status(Txn&, GrantedList&)> op) {
  return Call<Done>([op = std::move(op)](Txn& txn, GrantedList& g) -> Result<Done> {
           Status s = op(txn, g);
           if (!s.ok()) return s;
           return Done{};
         })
      .status();
}

Result<Session> Ledger::Attach(const std::string& car_id, VertexId vertex,
                               std::optional<RobotId> robot) {
  return Call<Session>([&](Txn& txn, GrantedList& g) {
    return rules::Attach(lot_, txn, car_id, vertex, robot, g);
  });
}

Result<ReserveOutcome> Ledger::Reserve(const ReserveRequest& request) {
  return Call<ReserveOutcome>(
      [&](Txn& txn, GrantedList& g) { return rules::Reserve(lot_, txn, request, g); });
}

void Ledger::Reserve(const ReserveRequest& request,
                     std::function<void(Result<ReserveOutcome>)> done) {
  Post<ReserveOutcome>(
      [this, request](Txn& txn, GrantedList& g) { return rules::Reserve(lot_, txn, request, g); },
      std::move(done));
}

Status Ledger::Withdraw(const std::string& car_id, Epoch epoch, RequestId request,
                        std::string reason) {
  return CallStatus([&](Txn& txn, GrantedList& g) {
    return rules::Withdraw(txn, car_id, epoch, request, reason, g);
  });
}

namespace {
// Arrive's decision; true when it completed the car's grant.
Result<bool> ArriveIn(const Lot& lot, Txn& txn, const std::string& car_id, Epoch epoch,
                      VertexId vertex, rules::Granted& g) {
  const GrantRecord* grant = txn.state().ActiveGrantOf(car_id);
  const std::optional<GrantId> before =
      grant != nullptr ? std::optional<GrantId>(grant->grant_id) : std::nullopt;
  VALET_RETURN_IF_ERROR(rules::Arrive(lot, txn, car_id, epoch, vertex, g));
  return before && txn.state().active_grants.count(*before) == 0;
}
}  // namespace

Status Ledger::Arrive(const std::string& car_id, Epoch epoch, VertexId vertex,
                      bool* grant_done) {
  auto done = Call<bool>(
      [&](Txn& txn, GrantedList& g) { return ArriveIn(lot_, txn, car_id, epoch, vertex, g); });
  if (done.ok() && grant_done != nullptr) *grant_done = *done;
  return done.status();
}

void Ledger::Arrive(const std::string& car_id, Epoch epoch, VertexId vertex,
                    std::function<void(Result<bool>)> done) {
  Post<bool>(
      [this, car_id, epoch, vertex](Txn& txn, GrantedList& g) {
        return ArriveIn(lot_, txn, car_id, epoch, vertex, g);
      },
      std::move(done));
}

Status Ledger::Release(const std::string& car_id, Epoch epoch, VertexId vertex) {
  return CallStatus([&](Txn& txn, GrantedList& g) {
    return rules::Release(lot_, txn, car_id, epoch, vertex, g);
  });
}

void Ledger::Release(const std::string& car_id, Epoch epoch, VertexId vertex,
                     std::function<void(Status)> done) {
  Post<Done>(
      [this, car_id, epoch, vertex](Txn& txn, GrantedList& g) -> Result<Done> {
        VALET_RETURN_IF_ERROR(rules::Release(lot_, txn, car_id, epoch, vertex, g));
        return Done{};
      },
      [done = std::move(done)](Result<Done> answer) { done(answer.status()); });
}

Status Ledger::StopAt(const std::string& car_id, Epoch epoch, VertexId vertex,
                      std::string reason) {
  return CallStatus([&](Txn& txn, GrantedList& g) {
    return rules::StopAt(lot_, txn, car_id, epoch, vertex, reason, g);
  });
}

Status Ledger::Pause(const std::vector<std::string>& cars, std::optional<std::string> car_id,
                     std::string reason, bool paused) {
  return CallStatus([&](Txn& txn, GrantedList& g) {
    return rules::Pause(txn, cars, car_id, reason, paused, g);
  });
}

Status Ledger::Quarantine(const std::string& car_id, Epoch epoch, std::string reason) {
  return CallStatus(
      [&](Txn& txn, GrantedList& g) { return rules::Quarantine(txn, car_id, epoch, reason, g); });
}

Result<PoseOutcome> Ledger::FollowPose(const std::string& car_id, Epoch epoch,
                                       const std::vector<VertexId>& at, std::string reason) {
  return Call<PoseOutcome>([&](Txn& txn, GrantedList& g) {
    return rules::FollowPose(lot_, txn, car_id, epoch, at, reason, g);
  });
}

Status Ledger::MarkInDoubt(const std::string& car_id, std::string reason) {
  return CallStatus(
      [&](Txn& txn, GrantedList& g) { return rules::MarkInDoubt(txn, car_id, reason, g); });
}

Result<ResyncOutcome> Ledger::ResyncCar(const ResyncOrder& order) {
  return Call<ResyncOutcome>(
      [&](Txn& txn, GrantedList& g) { return rules::ResyncCar(lot_, txn, order, g); });
}

Status Ledger::Leave(const std::string& car_id, Epoch epoch, std::string reason) {
  return CallStatus(
      [&](Txn& txn, GrantedList& g) { return rules::Leave(txn, car_id, epoch, reason, g); });
}

Status Ledger::Block(VertexId vertex, std::string reason) {
  return CallStatus(
      [&](Txn& txn, GrantedList&) { return rules::Block(lot_, txn, vertex, reason); });
}

Status Ledger::Unblock(VertexId vertex, std::string reason) {
  return CallStatus(
      [&](Txn& txn, GrantedList& g) { return rules::Unblock(lot_, txn, vertex, reason, g); });
}

Status Ledger::ForceRelease(VertexId vertex, std::string reason) {
  return CallStatus([&](Txn& txn, GrantedList& g) {
    return rules::ForceRelease(lot_, txn, vertex, reason, g);
  });
}

Status Ledger::CloseGrants(std::string reason) {
  return CallStatus([&](Txn& txn, GrantedList&) { return rules::CloseGrants(txn, reason); });
}

Status Ledger::Record(AuditKind kind, std::optional<std::string> car_id,
                      std::optional<VertexId> vertex, std::string detail, ManagerChange manager) {
  return CallStatus([&](Txn& txn, GrantedList&) {
    VALET_RETURN_IF_ERROR(rules::Record(txn, kind, car_id, vertex, detail));
    if (!manager.empty()) txn.SaveManager(manager, txn.state().last_seq);
    return Status::Ok();
  });
}

Status Ledger::SaveManager(ManagerChange manager) {
  if (manager.empty()) return Status::Ok();
  return CallStatus([&](Txn& txn, GrantedList&) {
    txn.SaveManager(manager, txn.state().last_seq);
    return Status::Ok();
  });
}

LedgerSnapshot Ledger::Snapshot() {
  auto snap = ReadSnapshot();
  return snap.ok() ? std::move(snap).value() : LedgerSnapshot{};
}

std::shared_ptr<const LedgerView> Ledger::View() { return writer_->view(); }

namespace {

LedgerSnapshot SnapshotOf(const LedgerState& s, SnapshotDetail detail) {
  LedgerSnapshot out;
  out.holds.reserve(s.holds.size());
  for (const auto& [v, h] : s.holds) out.holds.push_back(h);
  std::sort(out.holds.begin(), out.holds.end(),
            [](const HoldRecord& a, const HoldRecord& b) { return a.vertex_id < b.vertex_id; });
  for (const auto& [id, c] : s.cars) out.cars.push_back(c);
  for (const auto& [id, g] : s.active_grants) out.active_grants.push_back(g);
  for (const auto& [id, r] : s.waiting) out.waiting.push_back(r);
  out.last_seq = s.last_seq;
  if (detail == SnapshotDetail::kRecords) return out;
  out.deadlocks = rules::FindDeadlocks(s);
  out.stalls = rules::FindStalls(s);
  for (auto& [id, conflicts] : rules::WaitingFor(s)) out.waiting_for[id] = DescribeConflicts(conflicts);
  return out;
}

}  // namespace

Result<LedgerSnapshot> Ledger::ReadSnapshot(SnapshotDetail detail) {
  const std::shared_ptr<const LedgerView> view = View();
  if (view->health.ok()) return SnapshotOf(view->state, detail);
  // The store failed at the last change: through the queue, which tries to
  // reload it first and answers UNAVAILABLE with the cause if it cannot.
  return Call<LedgerSnapshot>([detail](Txn& txn, GrantedList&) -> Result<LedgerSnapshot> {
    return SnapshotOf(txn.state(), detail);
  });
}

LedgerStats Ledger::Stats() { return writer_->stats(); }

}  // namespace valet
