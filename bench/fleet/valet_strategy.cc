#include "bench/fleet/valet_strategy.h"

#include <atomic>
#include <mutex>
#include <stdexcept>
#include <unordered_map>

#include "server/ledger/ledger.h"
#include "server/store/sqlite_store.h"

namespace valet::bench {
namespace {

std::string CarId(int car) { return "car-" + std::to_string(car + 1); }

class ValetStrategy final : public Strategy {
 public:
  ValetStrategy(const Lot& lot, int cars, FleetWorld& world, const std::string& db_path)
      : world_(world), epochs_(static_cast<std::size_t>(cars), 0) {
    SqliteOptions sqlite;
    sqlite.synchronous = SqliteOptions::Sync::kNormal;
    auto store = SqliteStore::Open(db_path, sqlite);
    if (!store.ok()) throw std::runtime_error(store.status().ToString());
    LedgerOptions options;
    options.listener.on_granted = [this](RequestId id, const Grant&) {
      std::lock_guard lock(mu_);
      granted_.push_back(id);
    };
    options.listener.on_deadlock = [this](const std::vector<std::string>&) { ++deadlocks_; };
    auto opened = Ledger::Open(lot, std::move(store).value(), std::move(options));
    if (!opened.ok()) throw std::runtime_error(opened.status().ToString());
    ledger_ = std::move(opened).value();
  }

  std::string name() const override { return "valet"; }

  void Join(int car, VertexId vertex) override {
    auto s = ledger_->Attach(CarId(car), vertex);
    Check(s.status(), "attach");
    epochs_[At(car)] = s->epoch;
  }
  void Rejoin(int car, VertexId vertex) override { Join(car, vertex); }

  bool Start(int car, const std::vector<VertexId>& path) override {
    auto out = ledger_->Reserve({CarId(car), epochs_[At(car)], path, /*wait=*/true});
    Check(out.status(), "reserve");
    if (out->kind == ReserveOutcome::Kind::kGranted) return true;
    if (out->kind == ReserveOutcome::Kind::kDenied) {
      throw std::runtime_error("fleet model: the ledger denied a waiting request of " + CarId(car));
    }
    waiting_[out->request_id] = car;
    return false;
  }

  bool Enter(int, VertexId) override { return true; }  // the whole path is granted

  void Left(int car, VertexId vertex) override {
    Check(ledger_->Release(CarId(car), epochs_[At(car)], vertex), "release");
    AnnounceGrants();
  }

  void Arrived(int car, VertexId vertex, bool) override {
    Check(ledger_->Arrive(CarId(car), epochs_[At(car)], vertex), "arrive");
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

  static void Check(const Status& s, const char* what) {
    if (!s.ok()) throw std::runtime_error(std::string("fleet model: ledger ") + what + ": " + s.ToString());
  }

  // The writer announces a commit's grants before it runs the next task, so
  // a call that changes nothing (withdrawing request 0 fails NOT_FOUND at
  // once) is a barrier: after it, every grant of the release is on the list.
  void AnnounceGrants() {
    (void)ledger_->Withdraw(CarId(0), epochs_[0], 0, "barrier");
    std::vector<RequestId> granted;
    {
      std::lock_guard lock(mu_);
      granted.swap(granted_);
    }
    for (RequestId id : granted) {
      auto it = waiting_.find(id);
      if (it == waiting_.end()) continue;
      world_.Resume(it->second);
      waiting_.erase(it);
    }
  }

  FleetWorld& world_;
  std::vector<Epoch> epochs_;
  std::unordered_map<RequestId, int> waiting_;  // request → car
  std::mutex mu_;
  std::vector<RequestId> granted_;  // guarded by mu_; filled on the writer thread
  std::atomic<int> deadlocks_{0};
  // Last, so it is destroyed first: its writer thread calls the listeners above.
  std::unique_ptr<Ledger> ledger_;
};

}  // namespace

std::unique_ptr<Strategy> MakeValetStrategy(const Lot& lot, int cars, FleetWorld& world,
                                            const std::string& db_path) {
  return std::make_unique<ValetStrategy>(lot, cars, world, db_path);
}

}  // namespace valet::bench
