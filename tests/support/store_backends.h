// Test support: one test body, two backends. A backend owns a fresh, empty
// database — a SQLite file in a temp dir, or a new database of the binary's
// PostgreSQL cluster (pg_cluster.h) — and opens stores and audit sources on
// it by its spec, the value valet-server's --db would take. Use as the
// type parameter of a typed test: TYPED_TEST_SUITE(X, StoreBackends).
#ifndef VALET_TESTS_SUPPORT_STORE_BACKENDS_H_
#define VALET_TESTS_SUPPORT_STORE_BACKENDS_H_

#include <gtest/gtest.h>

#include <memory>
#include <optional>
#include <string>

#include "server/store/open_store.h"
#include "server/store/pg_store.h"
#include "server/store/sqlite_store.h"
#include "tests/support/pg_cluster.h"
#include "tests/support/temp_dir.h"

namespace valet::testing {

class SqliteBackend {
 public:
  static constexpr const char* kName = "sqlite";
  const std::string& spec() const { return path_; }
  bool ready(std::string*) const { return true; }

  // `lock_timeout_ms`: how long a commit waits for another connection's lock.
  Result<std::unique_ptr<Store>> OpenStore(int lock_timeout_ms = 2000) const {
    SqliteOptions options;
    options.busy_timeout_ms = lock_timeout_ms;
    auto store = SqliteStore::Open(path_, options);
    if (!store.ok()) return store.status();
    return std::unique_ptr<Store>(std::move(store).value());
  }
  // Fixed SQL on a connection of its own, as a tamperer would.
  Status RawExec(const std::string& sql) const {
    auto db = sqlite::Db::Open(path_, 1000);
    if (!db.ok()) return db.status();
    return db->Exec(sql);
  }
  // Holds the lock every writer needs, from another connection.
  Status HoldWriteLock() {
    auto db = sqlite::Db::Open(path_, 1000);
    if (!db.ok()) return db.status();
    locker_.emplace(std::move(db).value());
    return locker_->Exec("BEGIN IMMEDIATE");
  }
  Status ReleaseWriteLock() {
    Status s = locker_->Exec("ROLLBACK");
    locker_.reset();
    return s;
  }

 private:
  TempDir dir_;
  std::string path_ = dir_.File("ledger.db");
  std::optional<sqlite::Db> locker_;
};

class PgBackend {
 public:
  static constexpr const char* kName = "postgresql";
  PgBackend() {
    if (PgCluster* cluster = PgClusterEnvironment::Get(&why_)) uri_ = cluster->CreateDatabase(&why_);
  }
  const std::string& spec() const { return uri_; }
  // False (and why) when the cluster or the database could not be made.
  bool ready(std::string* why) const {
    if (uri_.empty()) *why = why_;
    return !uri_.empty();
  }

  Result<std::unique_ptr<Store>> OpenStore(int lock_timeout_ms = 2000) const {
    PgOptions options;
    options.lock_timeout_ms = lock_timeout_ms;
    auto store = PgStore::Open(uri_, options);
    if (!store.ok()) return store.status();
    return std::unique_ptr<Store>(std::move(store).value());
  }
  Status RawExec(const std::string& sql) const {
    auto db = pg::Connection::Open(uri_);
    if (!db.ok()) return db.status();
    return db->Exec(sql);
  }
  // EXCLUSIVE mode conflicts with the INSERT every commit makes into audit.
  Status HoldWriteLock() {
    auto db = pg::Connection::Open(uri_);
    if (!db.ok()) return db.status();
    locker_.emplace(std::move(db).value());
    return locker_->Exec("BEGIN; LOCK TABLE audit IN EXCLUSIVE MODE");
  }
  Status ReleaseWriteLock() {
    Status s = locker_->Exec("ROLLBACK");
    locker_.reset();
    return s;
  }

 private:
  std::string why_;
  std::string uri_;
  std::optional<pg::Connection> locker_;
};

using StoreBackends = ::testing::Types<SqliteBackend, PgBackend>;

// Names typed-test instances "sqlite" and "postgresql".
struct BackendName {
  template <typename B>
  static std::string GetName(int) {
    return B::kName;
  }
};

}  // namespace valet::testing

#endif  // VALET_TESTS_SUPPORT_STORE_BACKENDS_H_
