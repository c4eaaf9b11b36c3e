// The narrow interface between the ledger and its database. The ledger owns
// every decision and hands the store finished records; the store's only jobs
// are to make a batch of changes durable all-or-nothing, to load the latest
// committed image at start, and to read the audit log back.
#ifndef VALET_SERVER_STORE_STORE_H_
#define VALET_SERVER_STORE_STORE_H_

#include <optional>
#include <span>
#include <vector>

#include "common/status.h"
#include "server/domain/records.h"

namespace valet {

// One atomic unit of change. A hold is inserted (never upserted) so the
// store's primary key refuses a second holder; updates and erasures name the
// expected holder and fail if it is not the one there.
struct Change {
  std::vector<CarRecord> put_cars;         // insert or replace
  std::vector<GrantRecord> put_grants;     // insert or replace
  std::vector<RequestRecord> put_requests; // insert or replace
  std::vector<HoldRecord> insert_holds;    // must not exist yet
  std::vector<HoldRecord> update_holds;    // same vertex and holder must exist
  std::vector<HoldRecord> erase_holds;     // vertex and holder must match
  std::vector<AuditRecord> audit;          // appended in order
  ManagerChange manager;                   // the parking manager's rows

  bool empty() const {
    return put_cars.empty() && put_grants.empty() && put_requests.empty() &&
           insert_holds.empty() && update_holds.empty() && erase_holds.empty() && audit.empty() &&
           manager.empty();
  }
};

// Everything the ledger needs to resume after a restart.
struct LedgerImage {
  std::vector<CarRecord> cars;
  std::vector<GrantRecord> active_grants;
  std::vector<HoldRecord> holds;
  std::vector<RequestRecord> waiting_requests;  // FIFO order
  std::optional<AuditRecord> last_audit;
  GrantId max_grant_id = 0;
  RequestId max_request_id = 0;
  ManagerImage manager;  // not part of the ledger's state: handed to the manager at start
};

class Store {
 public:
  virtual ~Store() = default;

  // The last committed state.
  virtual Result<LedgerImage> Load() = 0;

  // Applies all `changes` in one transaction. OK means durable (per the
  // configured synchronous level); any error means none of it was applied.
  // UNAVAILABLE when another process holds the write lock past the busy timeout.
  virtual Status Commit(std::span<const Change> changes) = 0;
};

}  // namespace valet

#endif  // VALET_SERVER_STORE_STORE_H_
