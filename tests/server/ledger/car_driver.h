// A model car that drives the ledger at random the way a well-behaved car
// client would (reserve, arrive, release behind, occasionally lose its
// stream and resync, stop early), and checks every answer against what its
// model says the ledger must answer. Used by the stress and crash tests.
#ifndef VALET_TESTS_SERVER_LEDGER_CAR_DRIVER_H_
#define VALET_TESTS_SERVER_LEDGER_CAR_DRIVER_H_

#include <algorithm>
#include <functional>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "server/ledger/ledger.h"
#include "server/planner/planner.h"
#include "tests/server/ledger/ledger_fixture.h"

namespace valet::testing {

class CarDriver {
 public:
  CarDriver(Ledger& ledger, Announcements& heard, std::string car, std::uint32_t seed)
      : ledger_(ledger), heard_(heard), car_(std::move(car)), rng_(seed) {
    for (const Vertex& v : ledger.lot().vertices()) {
      if (v.role != Role::kNone) targets_.push_back(v.id);
    }
  }

  // Enters at `vertex`, or resyncs where the ledger says the car stands.
  // Returns an error description, or nullopt.
  std::optional<std::string> Start(VertexId vertex) {
    const LedgerSnapshot snap = ledger_.Snapshot();
    std::set<VertexId> held;
    bool in_doubt = false;
    const HoldRecord* latest = nullptr;
    for (const HoldRecord& h : snap.holds) {
      if (h.holder != car_) continue;
      held.insert(h.vertex_id);
      if (h.kind == HoldKind::kQuarantined) {
        in_doubt = true;
        vertex = h.vertex_id;
      }
      if (h.kind == HoldKind::kOccupied && (latest == nullptr || h.since_seq > latest->since_seq)) {
        latest = &h;
      }
    }
    if (!in_doubt) {
      // A known car stands on the vertex it reached last (the server's
      // StandingVertex); what it occupies besides trails behind it, and what
      // it holds reserved or claims lies ahead.
      if (latest != nullptr) vertex = latest->vertex_id;
      return Resync(vertex);
    }
    for (const GrantRecord& g : snap.active_grants) {
      if (g.car_id != car_) continue;
      // A lost car's holds are all quarantined, which no longer says which
      // were reached; its grant was cut before its first claim (rules.h F4),
      // so it stands at the start of the held run that reaches the target.
      for (std::size_t i = g.path.size(); i-- > 0 && held.count(g.path[i]) > 0;) {
        vertex = g.path[i];
      }
    }
    return Resync(vertex);
  }

  // One random action. `on_grant` sees every grant the car was given.
  std::optional<std::string> Step(const std::function<void(const Grant&)>& on_grant) {
    ApplyCut();
    if (paused_) {  // an operator paused it mid-grant: it stands until resumed
      if (!Chance(0.2)) return std::nullopt;
      Status resumed = ledger_.Pause({car_}, car_, "test: resume", false);
      if (!resumed.ok()) return Fail("resume", resumed);
      paused_ = false;
      return std::nullopt;
    }
    if (!path_.empty() && Chance(0.01)) {  // rules.h F6: its followers are cut
      Status paused = ledger_.Pause({car_}, car_, "test: pause", true);
      if (!paused.ok()) return Fail("pause", paused);
      paused_ = true;
      return std::nullopt;
    }
    if (!path_.empty()) return Drive();
    if (!behind_.empty()) return ReleaseBehind();
    Adopt();
    if (!path_.empty()) return std::nullopt;
    if (pending_) return AwaitRequeued(on_grant);
    const VertexId target = targets_[Pick(targets_.size())];
    if (target == vertex_) return std::nullopt;
    auto path = PlanPath(ledger_.lot(), vertex_, target);
    if (!path.ok()) return "plan " + std::to_string(vertex_) + "->" + std::to_string(target) +
                          ": " + path.status().ToString();
    const bool wait = Chance(0.5);
    auto out = ledger_.Reserve({car_, epoch_, *path, wait});
    if (!out.ok() && IsBookingRefusal(out.status())) return std::nullopt;  // rules.h R3
    if (!out.ok()) return Fail("reserve", out.status());
    switch (out->kind) {
      case ReserveOutcome::Kind::kGranted:
        Take(out->grant, on_grant);
        return std::nullopt;
      case ReserveOutcome::Kind::kDenied:
        if (out->conflicts.empty()) return car_ + ": denied without a conflict";
        return std::nullopt;
      case ReserveOutcome::Kind::kWaiting:
        break;
    }
    if (auto g = heard_.WaitFor(out->request_id, std::chrono::milliseconds(Pick(30)))) {
      Take(*g, on_grant);
      return std::nullopt;
    }
    Status withdrawn = ledger_.Withdraw(car_, epoch_, out->request_id, "test timeout");
    if (withdrawn.code() == Code::kNotFound) {
      // Granted between the wait and the withdrawal; announced before this answer.
      auto g = heard_.WaitFor(out->request_id, std::chrono::seconds(30));
      if (!g) return car_ + ": request neither waiting nor granted";
      Take(*g, on_grant);
      return std::nullopt;
    }
    if (!withdrawn.ok()) return Fail("withdraw", withdrawn);
    return std::nullopt;
  }

  const std::string& car() const { return car_; }
  // Catches up with what the ledger announced about this car's grant (a cut,
  // a re-queued request granted again) once nothing drives any more.
  void Sync() {
    ApplyCut();
    if (index_ + 1 >= path_.size()) path_.clear();  // its grant is done
    if (path_.empty()) Adopt();
  }
  // What the model believes and what the ledger holds, for a failure message.
  std::string Describe() const { return Fail("state", Status::Ok()); }
  // The vertices the model believes the car holds: a claim (rules.h F2) is
  // held only once it was handed over.
  std::set<VertexId> ExpectedHolds() const {
    std::set<VertexId> out = behind_;
    out.insert(vertex_);
    for (std::size_t i = index_ + 1; i < path_.size(); ++i) {
      if (Cleared(path_[i])) out.insert(path_[i]);
    }
    return out;
  }

 private:
  std::optional<std::string> Drive() {
    if (Chance(0.03)) {  // the stream drops, then the car reports again
      Status lost = ledger_.Quarantine(car_, epoch_, "test: stream dropped");
      if (!lost.ok()) return Fail("quarantine", lost);
      return Resync(vertex_);
    }
    if (!behind_.empty() && Chance(0.5)) return ReleaseBehind();
    if (index_ + 1 >= path_.size()) {
      path_.clear();  // the grant is done
      return std::nullopt;
    }
    if (!Cleared(path_[index_ + 1])) {
      // Pipelined (rules.h F3): it waits on the last vertex it is cleared
      // for until the car ahead has left the next one.
      if (!behind_.empty()) return ReleaseBehind();
      std::this_thread::yield();
      return std::nullopt;
    }
    if (Chance(0.03)) {  // stop at the next vertex
      Status stopped = ledger_.StopAt(car_, epoch_, path_[index_ + 1], "test");
      if (!stopped.ok()) return Fail("stop", stopped);
      path_.resize(index_ + 2);
    }
    const VertexId next = path_[index_ + 1];
    Status arrived = ledger_.Arrive(car_, epoch_, next);
    if (!arrived.ok()) return Fail("arrive at " + std::to_string(next), arrived);
    behind_.insert(vertex_);
    behind_.erase(next);
    vertex_ = next;
    ++index_;
    return std::nullopt;
  }

  std::optional<std::string> ReleaseBehind() {
    auto it = behind_.begin();
    std::advance(it, static_cast<long>(Pick(behind_.size())));
    const VertexId v = *it;
    Status released = ledger_.Release(car_, epoch_, v);
    if (!released.ok()) return Fail("release " + std::to_string(v), released);
    behind_.erase(it);
    return std::nullopt;
  }

  std::optional<std::string> Resync(VertexId vertex) {
    auto session = ledger_.Attach(car_, vertex);
    if (!session.ok()) return Fail("attach at " + std::to_string(vertex), session.status());
    // What it held elsewhere stays in doubt (rules.h P1) until an operator
    // confirms no robot is there: the model car's operator does at once.
    for (VertexId v : session->in_doubt) {
      Status confirmed = ledger_.ForceRelease(v, "test: operator confirms " + car_ + " left it");
      if (!confirmed.ok()) return Fail("force-release " + std::to_string(v), confirmed);
    }
    epoch_ = session->epoch;
    vertex_ = vertex;
    history_ = "resynced at " + std::to_string(vertex);
    behind_.clear();
    path_.clear();
    index_ = 0;
    Adopt();
    return std::nullopt;
  }

  // An idle car hears what the ledger holds for it, as a real car hears its
  // Drive stream: a grant made for a request of its that was re-queued after
  // a cut (rules.h F4), or that request still waiting.
  void Adopt() {
    const LedgerSnapshot snap = ledger_.Snapshot();
    pending_.reset();
    for (const RequestRecord& r : snap.waiting) {
      if (r.car_id == car_) pending_ = r.request_id;
    }
    for (const GrantRecord& g : snap.active_grants) {
      if (g.car_id != car_) continue;
      if (g.grant_id != grant_id_) history_ = "adopted grant " + std::to_string(g.grant_id);
      path_ = g.path;
      grant_id_ = g.grant_id;
      index_ = static_cast<std::size_t>(
          std::find(path_.begin(), path_.end(), vertex_) - path_.begin());
      // What it does not hold ahead it still claims (rules.h F2).
      claims_.clear();
      for (std::size_t i = index_ + 1; i < path_.size(); ++i) {
        const bool held = std::any_of(snap.holds.begin(), snap.holds.end(), [&](const auto& h) {
          return h.vertex_id == path_[i] && h.holder == car_;
        });
        if (!held) claims_.insert(path_[i]);
      }
      auto cut = heard_.CutOf(grant_id_, std::chrono::milliseconds(0));
      if (cut && cut->path.size() >= path_.size()) {
        cut_seen_ = {grant_id_, cut->path.size()};  // already in the path read back
      }
      if (index_ + 1 >= path_.size()) path_.clear();
    }
  }

  // A cut of the car's grant (rules.h F4): it now ends earlier, and the rest
  // of the path waits again under the old request id.
  void ApplyCut() {
    if (grant_id_ == 0) return;
    auto cut = heard_.CutOf(grant_id_, std::chrono::milliseconds(0));
    // Each cut once; a grant cut again is cut shorter.
    if (!cut || (cut_seen_.first == grant_id_ && cut->path.size() >= cut_seen_.second)) return;
    cut_seen_ = {grant_id_, cut->path.size()};
    if (path_.size() > cut->path.size()) path_.resize(cut->path.size());
    pending_ = cut->requeued;
    history_ = "grant " + std::to_string(grant_id_) + " cut before " + std::to_string(cut->before);
  }

  std::optional<std::string> AwaitRequeued(const std::function<void(const Grant&)>& on_grant) {
    const RequestId id = *pending_;
    if (auto g = heard_.WaitFor(id, std::chrono::milliseconds(Pick(30)), grant_id_)) {
      pending_.reset();
      Take(*g, on_grant);
      return std::nullopt;
    }
    Status withdrawn = ledger_.Withdraw(car_, epoch_, id, "test timeout");
    if (withdrawn.code() == Code::kNotFound) {
      auto g = heard_.WaitFor(id, std::chrono::seconds(30), grant_id_);
      if (!g) return car_ + ": re-queued request " + std::to_string(id) + " neither waiting nor granted";
      pending_.reset();
      Take(*g, on_grant);
      return std::nullopt;
    }
    pending_.reset();
    if (!withdrawn.ok()) return Fail("withdraw re-queued", withdrawn);
    return std::nullopt;
  }

  bool Cleared(VertexId v) const { return claims_.count(v) == 0 || heard_.Handed(grant_id_, v); }

  void Take(const Grant& g, const std::function<void(const Grant&)>& on_grant) {
    history_ = "took grant " + std::to_string(g.grant_id);
    path_ = g.path;
    index_ = 0;
    grant_id_ = g.grant_id;
    claims_.clear();
    for (const Claim& c : g.claims) claims_.insert(c.vertex);
    if (on_grant) on_grant(g);
  }

  // Says what the model believed and what the ledger holds, so a failure
  // can be understood from its message alone.
  std::string Fail(const std::string& what, const Status& s) const {
    std::string out = car_ + " " + what + ": " + s.ToString() + " | model: at " +
                      std::to_string(vertex_) + " path " + FormatPath(path_) + " index " +
                      std::to_string(index_) + " | ledger:";
    const LedgerSnapshot snap = ledger_.Snapshot();
    for (const HoldRecord& h : snap.holds) {
      if (h.holder == car_) {
        out += " " + std::to_string(h.vertex_id) + "=" + std::string(HoldKindName(h.kind));
      }
    }
    for (const GrantRecord& g : snap.active_grants) {
      if (g.car_id == car_) out += " grant " + std::to_string(g.grant_id) + " " + FormatPath(g.path);
    }
    for (const RequestRecord& r : snap.waiting) {
      if (r.car_id == car_) out += " waits " + std::to_string(r.request_id) + " " + FormatPath(r.path);
    }
    if (auto cut = heard_.CutOf(grant_id_, std::chrono::milliseconds(0))) {
      out += " | grant " + std::to_string(grant_id_) + " was cut to " + FormatPath(cut->path) +
             " (" + cut->reason + ")";
    }
    return out + " | " + history_ + " | seen cut " + std::to_string(cut_seen_.first) + "/" +
           std::to_string(cut_seen_.second) +
           (pending_ ? " pending " + std::to_string(*pending_) : std::string());
  }
  // Target booking refuses a target that another car's request or grant ends
  // at, or that a car stands on with no plan to leave: random targets meet it.
  static bool IsBookingRefusal(const Status& s) {
    const std::string& m = s.message();
    return s.code() == Code::kFailedPrecondition &&
           (m.find(" is booked by ") != std::string::npos ||
            m.find(" is parked on ") != std::string::npos ||
            m.find(" is blocked by an operator") != std::string::npos ||
            m.find(", which is lost (quarantined)") != std::string::npos ||
            m.find(", whose position is in doubt") != std::string::npos);
  }
  std::size_t Pick(std::size_t n) { return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_); }
  bool Chance(double p) { return std::bernoulli_distribution(p)(rng_); }

  Ledger& ledger_;
  Announcements& heard_;
  std::string car_;
  std::mt19937 rng_;
  std::vector<VertexId> targets_;
  Epoch epoch_ = 0;
  VertexId vertex_ = 0;            // where it stands (occupied)
  std::set<VertexId> behind_;      // occupied, not yet left
  std::vector<VertexId> path_;     // the grant being driven, empty when idle
  std::size_t index_ = 0;          // path_[index_] == vertex_
  GrantId grant_id_ = 0;           // the grant path_ came from
  std::set<VertexId> claims_;      // its vertices not clear when granted
  std::optional<RequestId> pending_;  // re-queued after a cut, not granted yet
  bool paused_ = false;               // by its operator (rules.h F6)
  std::pair<GrantId, std::size_t> cut_seen_{0, 0};  // the last cut applied: grant, its length
  std::string history_;            // the last session or grant event, for failure messages
};

}  // namespace valet::testing

#endif  // VALET_TESTS_SERVER_LEDGER_CAR_DRIVER_H_
