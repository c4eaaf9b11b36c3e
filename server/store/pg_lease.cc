#include "server/store/pg_lease.h"

#include "server/store/pg_migrations.h"

namespace valet {

using pg::P;

Result<std::unique_ptr<PgLease>> PgLease::Open(const std::string& uri, std::string holder,
                                               std::chrono::milliseconds ttl) {
  VALET_ASSIGN_OR_RETURN(auto db, pg::Connection::Open(uri));
  // The lease table comes with the schema; migrate like any store would.
  VALET_RETURN_IF_ERROR(MigratePg(db, BundledPgMigrations()));
  // A take-over waits behind commits in flight (their FOR SHARE on the row);
  // it must not wait forever behind a stuck one.
  VALET_RETURN_IF_ERROR(db.Configure("SET lock_timeout = 2000"));
  const char* kStatements[][2] = {
      {"acquire",
       "UPDATE lease SET epoch = epoch + 1, holder = $1, "
       "expires_at = clock_timestamp() + $2 * interval '1 millisecond' "
       "WHERE id = 1 AND expires_at <= clock_timestamp() RETURNING epoch"},
      {"renew",
       "UPDATE lease SET expires_at = clock_timestamp() + $2 * interval '1 millisecond' "
       "WHERE id = 1 AND epoch = $1 AND expires_at > clock_timestamp() RETURNING epoch"},
      {"release",
       "UPDATE lease SET expires_at = '-infinity' WHERE id = 1 AND epoch = $1"},
      {"view",
       "SELECT epoch, holder, expires_at > clock_timestamp() FROM lease WHERE id = 1"},
  };
  for (const auto& [name, sql] : kStatements) VALET_RETURN_IF_ERROR(db.Prepare(name, sql));
  return std::unique_ptr<PgLease>(new PgLease(std::move(db), std::move(holder), ttl));
}

Status PgLease::EnsureConnected() {
  if (db_.Alive()) return Status::Ok();
  return db_.Reconnect();
}

Result<std::optional<Epoch>> PgLease::TryAcquire() {
  VALET_RETURN_IF_ERROR(EnsureConnected());
  const pg::Param params[] = {P(holder_), P(std::int64_t{ttl_.count()})};
  VALET_ASSIGN_OR_RETURN(auto taken, db_.Run("acquire", params));
  if (taken.size() == 1) {
    view_ = LeaseView{.epoch = taken.Int(0, 0), .holder = holder_, .live = true};
    return std::optional<Epoch>(view_.epoch);
  }
  VALET_ASSIGN_OR_RETURN(auto seen, db_.Run("view", {}));
  if (seen.size() != 1) return Status::DataLoss("the lease table has no row 1");
  view_ = LeaseView{.epoch = seen.Int(0, 0), .holder = seen.Text(0, 1), .live = seen.Bool(0, 2)};
  return std::optional<Epoch>();
}

Status PgLease::Renew(Epoch epoch) {
  VALET_RETURN_IF_ERROR(EnsureConnected());
  const pg::Param params[] = {P(epoch), P(std::int64_t{ttl_.count()})};
  VALET_ASSIGN_OR_RETURN(auto renewed, db_.Run("renew", params));
  if (renewed.size() == 1) return Status::Ok();
  auto seen = db_.Run("view", {});
  std::string now = "unknown";
  if (seen.ok() && seen->size() == 1) {
    now = "epoch " + seen->Text(0, 0) + " held by " +
          (seen->Text(0, 1).empty() ? std::string("nobody") : seen->Text(0, 1)) +
          (seen->Bool(0, 2) ? "" : " (lapsed)");
  }
  return Status::Aborted("lease epoch " + std::to_string(epoch) + " is lost: the database has " +
                         now);
}

Status PgLease::Release(Epoch epoch) {
  VALET_RETURN_IF_ERROR(EnsureConnected());
  const pg::Param params[] = {P(epoch)};
  auto released = db_.Run("release", params);
  return released.ok() ? Status::Ok() : released.status();
}

}  // namespace valet
