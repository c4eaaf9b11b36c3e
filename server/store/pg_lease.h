// The lease that makes exactly one of several valet-server processes on one
// PostgreSQL database the active (migration 0006_lease, table `lease`). Times are
// the database's clock (clock_timestamp()), so the processes' clocks need
// not agree. Taking the lease bumps its fencing epoch; the active hands that
// epoch to its PgStore (SetFence), whose every commit checks it inside the
// database. A lease connection is its own session, never the ledger's.
#ifndef VALET_SERVER_STORE_PG_LEASE_H_
#define VALET_SERVER_STORE_PG_LEASE_H_

#include <chrono>
#include <memory>
#include <optional>
#include <string>

#include "common/status.h"
#include "server/domain/records.h"
#include "server/store/pg_conn.h"

namespace valet {

struct LeaseView {
  Epoch epoch = 0;
  std::string holder;  // the active's address; empty before any
  bool live = false;   // not lapsed
};

class PgLease {
 public:
  // `holder`: this process's address as clients should dial it.
  static Result<std::unique_ptr<PgLease>> Open(const std::string& uri, std::string holder,
                                               std::chrono::milliseconds ttl);

  // Takes the lease when it has lapsed (or was released): the new epoch.
  // nullopt: another process holds it; view() says who.
  Result<std::optional<Epoch>> TryAcquire();
  // Extends the lease for another ttl. ABORTED when it is no longer ours:
  // the epoch moved on (someone took over) or it lapsed first.
  Status Renew(Epoch epoch);
  // Lets it lapse now, so a standby takes over without waiting (clean stop).
  Status Release(Epoch epoch);

  // The lease as last read by TryAcquire.
  const LeaseView& view() const { return view_; }
  std::chrono::milliseconds ttl() const { return ttl_; }

 private:
  PgLease(pg::Connection db, std::string holder, std::chrono::milliseconds ttl)
      : db_(std::move(db)), holder_(std::move(holder)), ttl_(ttl) {}
  Status EnsureConnected();

  pg::Connection db_;
  std::string holder_;
  std::chrono::milliseconds ttl_;
  LeaseView view_;
};

}  // namespace valet

#endif  // VALET_SERVER_STORE_PG_LEASE_H_
