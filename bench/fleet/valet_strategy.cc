#include "bench/fleet/valet_strategy.h"

#include <atomic>
#include <mutex>
#include <set>
#include <stdexcept>
#include <unordered_map>

#include "server/ledger/ledger.h"
#include "server/store/sqlite_store.h"

namespace valet::bench {
namespace {

std::string CarId(int car) { return "car-" + std::to_string(car + 1); }

class ValetStrategy final : public Strategy {
 public:
  ValetStrategy(const Lot& lot, int cars, FleetWorld& world, const std::string& db_path,
                bool pipelined)
      : world_(world), pipelined_(pipelined), epochs_(static_cast<std::size_t>(cars), 0),
        claims_(static_cast<std::size_t>(cars)), entering_(static_cast<std::size_t>(cars), 0) {
    SqliteOptions sqlite;
    sqlite.synchronous = SqliteOptions::Sync::kNormal;
    auto store = SqliteStore::Open(db_path, sqlite);
    if (!store.ok()) throw std::runtime_error(store.status().ToString());
    LedgerOptions options;
    options.listener.on_granted = [this](RequestId id, const Grant& g) {
      std::lock_guard lock(mu_);
      granted_.push_back(id);
      SetClaims(g);
    };
    // Hand-overs (rules.h F3) and cuts (F4) of pipelined grants.
    options.listener.on_handoff = [this](const HandOff& h) {
      std::lock_guard lock(mu_);
      claims_[CarIndex(h.car_id)].erase(h.vertex);
    };
    // A cut (F4) needs nothing here: the car waits at its claim, and its
    // re-queued request's grant (on_granted) clears what it needs.
    options.listener.on_deadlock = [this](const std::vector<std::string>&) { ++deadlocks_; };
    Policy policy = lot.policy();
    policy.pipelining = pipelined;
    auto built = Lot::Build(lot.name(), lot.vertices(), policy);
    if (!built.ok()) throw std::runtime_error(built.status().ToString());
    lot_ = std::make_unique<Lot>(std::move(built).value());
    auto opened = Ledger::Open(*lot_, std::move(store).value(), std::move(options));
    if (!opened.ok()) throw std::runtime_error(opened.status().ToString());
    ledger_ = std::move(opened).value();
  }

  std::string name() const override { return pipelined_ ? "valet-pipelined" : "valet"; }

  void Join(int car, VertexId vertex) override {
    auto s = ledger_->Attach(CarId(car), vertex);
    Check(s.status(), "attach");
    epochs_[At(car)] = s->epoch;
  }
  void Rejoin(int car, VertexId vertex) override { Join(car, vertex); }

  bool Start(int car, const std::vector<VertexId>& path) override {
    auto out = ledger_->Reserve({CarId(car), epochs_[At(car)], path, /*wait=*/true});
    Check(out.status(), "reserve");
    if (out->kind == ReserveOutcome::Kind::kGranted) {
      {
        std::lock_guard lock(mu_);
        SetClaims(out->grant);
      }
      if (pipelined_) AnnounceGrants();  // a grant through a vertex lets a follower go
      return true;
    }
    if (out->kind == ReserveOutcome::Kind::kDenied) {
      throw std::runtime_error("fleet model: the ledger denied a waiting request of " + CarId(car));
    }
    waiting_[out->request_id] = car;
    return false;
  }

  // Whole paths are granted at once; a pipelined car waits on the last
  // vertex it is cleared for until the next one is handed over.
  bool Enter(int car, VertexId next) override {
    std::lock_guard lock(mu_);
    if (claims_[At(car)].count(next) == 0) return true;
    entering_[At(car)] = next;
    return false;
  }

  void Left(int car, VertexId vertex) override {
    Check(ledger_->Release(CarId(car), epochs_[At(car)], vertex), "release");
    AnnounceGrants();
  }

  void Arrived(int car, VertexId vertex, bool) override {
    Check(ledger_->Arrive(CarId(car), epochs_[At(car)], vertex), "arrive");
    if (pipelined_) AnnounceGrants();  // the end of a cut grant lets its request go
  }

  void Abort(int car) override {
    for (auto it = waiting_.begin(); it != waiting_.end(); ++it) {
      if (it->second == car) {
        waiting_.erase(it);
        break;
      }
    }
    Check(ledger_->Leave(CarId(car), epochs_[At(car)], "towed"), "leave");
    AnnounceGrants();
  }

  int reported_deadlocks() const override { return deadlocks_.load(); }

 private:
  static std::size_t At(int car) { return static_cast<std::size_t>(car); }
  static std::size_t CarIndex(const std::string& id) {
    return static_cast<std::size_t>(std::stoi(id.substr(4)) - 1);  // "car-N", N from 1
  }
  // REQUIRES: mu_ held.
  void SetClaims(const Grant& g) {
    std::set<VertexId>& c = claims_[CarIndex(g.car_id)];
    c.clear();
    for (const Claim& claim : g.claims) c.insert(claim.vertex);
  }

  static void Check(const Status& s, const char* what) {
    if (!s.ok()) throw std::runtime_error(std::string("fleet model: ledger ") + what + ": " + s.ToString());
  }

  // The writer announces a commit's grants before it runs the next task, so
  // a call that changes nothing (withdrawing request 0 fails NOT_FOUND at
  // once) is a barrier: after it, every grant of the release is on the list.
  void AnnounceGrants() {
    (void)ledger_->Withdraw(CarId(0), epochs_[0], 0, "barrier");
    std::vector<RequestId> granted;
    std::vector<int> cleared;
    {
      std::lock_guard lock(mu_);
      granted.swap(granted_);
      // A car waiting to enter a vertex it claimed goes once it was handed
      // over, or once its re-queued request was granted with it clear.
      for (std::size_t car = 0; car < entering_.size(); ++car) {
        if (entering_[car] != 0 && claims_[car].count(entering_[car]) == 0) {
          entering_[car] = 0;
          cleared.push_back(static_cast<int>(car));
        }
      }
    }
    for (RequestId id : granted) {
      auto it = waiting_.find(id);
      if (it == waiting_.end()) continue;
      world_.Resume(it->second);
      waiting_.erase(it);
    }
    for (int car : cleared) world_.Resume(car);
  }

  FleetWorld& world_;
  const bool pipelined_;
  std::unique_ptr<Lot> lot_;  // the lot with policy.pipelining set; outlives ledger_
  std::vector<Epoch> epochs_;
  std::unordered_map<RequestId, int> waiting_;  // request → car
  std::mutex mu_;
  std::vector<RequestId> granted_;  // guarded by mu_; filled on the writer thread
  std::vector<std::set<VertexId>> claims_;  // guarded by mu_: each car's vertices not clear yet
  std::vector<VertexId> entering_;          // guarded by mu_: the claimed vertex it waits at, 0: none
  std::atomic<int> deadlocks_{0};
  // Last, so it is destroyed first: its writer thread calls the listeners above.
  std::unique_ptr<Ledger> ledger_;
};

}  // namespace

std::unique_ptr<Strategy> MakeValetStrategy(const Lot& lot, int cars, FleetWorld& world,
                                            const std::string& db_path, bool pipelined) {
  return std::make_unique<ValetStrategy>(lot, cars, world, db_path, pipelined);
}

}  // namespace valet::bench
