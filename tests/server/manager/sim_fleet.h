// The real ledger and the real parking manager joined by an in-memory
// FleetPort, with model cars that drive their grants one vertex per step of
// simulated time. No network, no threads of its own: the randomized liveness
// test runs thousands of lot-days through it.
#ifndef VALET_TESTS_SERVER_MANAGER_SIM_FLEET_H_
#define VALET_TESTS_SERVER_MANAGER_SIM_FLEET_H_

#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "server/ledger/ledger.h"
#include "server/manager/fleet_port.h"
#include "server/manager/parking_manager.h"
#include "server/store/sqlite_store.h"

namespace valet::manager_testing {

class SimFleet final : public FleetPort {
 public:
  struct Car {
    Epoch epoch = 0;
    double battery = 1.0;
    bool charging = false;
    bool handed_over = false;
  };

  // Opens a ledger over a fresh SQLite database at `db_path`; the manager
  // runs with `manager` (auto_dropoff always on).
  SimFleet(const Lot& lot, const std::string& db_path, ManagerOptions manager = {});
  ~SimFleet() override;

  Ledger& ledger() { return *ledger_; }
  ParkingManager& manager() { return *manager_; }
  std::int64_t now_ms() const { return now_ms_; }
  const std::map<std::string, Car>& cars() const { return cars_; }
  const std::string& db_path() const { return db_path_; }

  // A new car enters standing on `vertex`; the manager hears of it.
  Status Enter(const std::string& car_id, VertexId vertex, double battery);
  // One step of simulated time (one second): every car with a grant drives
  // to its next vertex and leaves the one behind; chargers charge; cars
  // handed over drive off with their users; the manager ticks.
  void Step();
  // Hands the manager the ledger's reports since the last call (stalls,
  // deadlocks, rows that may unblock a decision), as the server's loop does;
  // Step does it too. For a test that changed the ledger directly.
  void DeliverReports();
  // The audit log replayed from the first row (VerifyAudit): "" when the
  // chain holds, no invariant broke and the holds match; else what failed.
  std::string VerifyLog() const;
  // Stalls and deadlocks announced since the last call.
  int TakeBlockageReports();
  std::uint64_t grants() const;
  std::uint64_t handoffs() const;  // pipelined hand-overs (rules.h F3)
  std::uint64_t cuts() const;      // followers cut (rules.h F4)

  // ---- FleetPort
  LotView View() override;
  Status Dispatch(const std::string& car_id, VertexId target, const std::string& reason) override;
  Status Withdraw(const std::string& car_id, const std::string& reason) override;
  bool Tell(const std::string& car_id, CarCommand command, const std::string& reason) override;
  Status Leave(const std::string& car_id, Epoch epoch, const std::string& reason) override;
  void Audit(AuditKind kind, const std::optional<std::string>& car_id,
             std::optional<VertexId> vertex, const std::string& detail,
             const ManagerChange& state) override;
  void SaveState(const ManagerChange& state) override;
  int StopNewGrants(const std::string& reason) override;
  void LotStopped() override {}

 private:
  void Drive(const GrantRecord& grant, const LedgerSnapshot& snap);

  const Lot& lot_;
  std::string db_path_;
  std::unique_ptr<Ledger> ledger_;
  std::unique_ptr<ParkingManager> manager_;
  std::map<std::string, Car> cars_;
  std::int64_t now_ms_ = 0;

  // Written by the ledger's writer thread (listener), read by the test thread.
  mutable std::mutex mu_;
  int blockage_reports_ = 0;  // guarded by mu_
  std::uint64_t grants_ = 0;  // guarded by mu_
  std::uint64_t handoffs_ = 0;  // guarded by mu_
  std::uint64_t cuts_ = 0;      // guarded by mu_
  bool blockage_pending_ = false;  // guarded by mu_
  bool lot_change_pending_ = false;  // guarded by mu_
};

}  // namespace valet::manager_testing

#endif  // VALET_TESTS_SERVER_MANAGER_SIM_FLEET_H_
