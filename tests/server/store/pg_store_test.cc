// What only the PostgreSQL backend has: its migration runner on a database
// server (several processes may start at once), reconnection after the
// database restarts, and the lease's fencing check inside every commit.
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/store_backends.h"

namespace valet {
namespace {

[[maybe_unused]] ::testing::Environment* const kPgCluster =
    ::testing::AddGlobalTestEnvironment(new testing::PgClusterEnvironment);

AuditRecord Row(AuditSeq seq, std::string kind) {
  AuditRecord a;
  a.seq = seq;
  a.at_ms = 1000 + seq;
  a.kind = ParseAuditKind(kind).value();  // throws (fails the test) on a typo
  a.prev_hash = "p";
  a.hash = "h";
  return a;
}

class PgStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string why;
    ASSERT_TRUE(backend_.ready(&why)) << why;
  }
  const std::string& uri() const { return backend_.spec(); }

  std::int64_t Version() {
    auto db = pg::Connection::Open(uri());
    EXPECT_TRUE(db.ok()) << db.status().ToString();
    auto v = PgSchemaVersion(*db);
    EXPECT_TRUE(v.ok()) << v.status().ToString();
    return v.ok() ? *v : -1;
  }
  std::int64_t Count(const std::string& sql) {
    auto db = pg::Connection::Open(uri());
    auto rows = db->Query(sql);
    EXPECT_TRUE(rows.ok()) << rows.status().ToString();
    return rows.ok() ? rows->Int(0, 0) : -1;
  }

  testing::PgBackend backend_;
};

TEST(PgMigrations, BundledMirrorTheSqliteSteps) {
  auto pg = BundledPgMigrations();
  auto sqlite = BundledMigrations();
  for (std::size_t i = 0; i < pg.size(); ++i) EXPECT_EQ(pg[i].version, static_cast<int>(i) + 1);
  // The same steps in the same order on both backends, named alike after
  // their numbers; each has steps of its own besides. PostgreSQL's lease:
  // SQLite has one server per file. SQLite's bucketed audit indexes: its
  // WAL writes a whole page for each page a commit dirties, where
  // PostgreSQL's logs the entry (the whole page only at its first change
  // after a checkpoint), so PostgreSQL keeps (car_id, seq) and (vertex_id,
  // seq). Not measured on PostgreSQL.
  const std::set<std::string> pg_only = {"lease"};
  const std::set<std::string> sqlite_only = {"audit_bucket_indexes"};
  auto step = [](std::string_view name) { return std::string(name.substr(name.find('_') + 1)); };
  std::vector<std::string> mirrored, of_sqlite;
  for (const Migration& m : pg) {
    if (pg_only.count(step(m.name)) == 0) mirrored.push_back(step(m.name));
  }
  for (const Migration& m : sqlite) {
    if (sqlite_only.count(step(m.name)) == 0) of_sqlite.push_back(step(m.name));
  }
  EXPECT_EQ(mirrored, of_sqlite);
  EXPECT_EQ(pg.size() - pg_only.size(), sqlite.size() - sqlite_only.size());
}

TEST_F(PgStoreTest, FreshDatabaseGetsEveryMigration) {
  EXPECT_EQ(Version(), 0);
  ASSERT_TRUE(PgStore::Open(uri()).ok());
  EXPECT_EQ(Version(), static_cast<std::int64_t>(BundledPgMigrations().size()));
  EXPECT_EQ(Count("SELECT count(*) FROM pg_indexes WHERE indexname = 'audit_by_car'"), 1);
}

TEST_F(PgStoreTest, UpgradesAVersionOneDatabaseAndKeepsItsRows) {
  {
    // A database as version 1 of the code left it (today's store would
    // write columns version 1 lacks, so the row goes in as SQL).
    auto v1 = pg::Connection::Open(uri());
    ASSERT_TRUE(v1.ok()) << v1.status().ToString();
    ASSERT_TRUE(MigratePg(*v1, BundledPgMigrations().subspan(0, 1)).ok());
  }
  ASSERT_TRUE(backend_.RawExec("INSERT INTO cars(car_id, epoch, lost, active) "
                               "VALUES ('car-7', 3, false, true)").ok());
  EXPECT_EQ(Version(), 1);
  auto upgraded = PgStore::Open(uri());
  ASSERT_TRUE(upgraded.ok()) << upgraded.status().ToString();
  EXPECT_EQ(Version(), static_cast<std::int64_t>(BundledPgMigrations().size()));
  auto image = (*upgraded)->Load();
  ASSERT_TRUE(image.ok()) << image.status().ToString();
  ASSERT_EQ(image->cars.size(), 1u);
  EXPECT_EQ(image->cars[0], (CarRecord{"car-7", 3, false, true, std::nullopt, false}));
}

TEST_F(PgStoreTest, RefusesADatabaseNewerThanTheCode) {
  ASSERT_TRUE(PgStore::Open(uri()).ok());
  ASSERT_TRUE(backend_.RawExec("UPDATE valet_schema SET version = 99").ok());
  auto refused = PgStore::Open(uri());
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), Code::kFailedPrecondition);
  EXPECT_NE(refused.status().message().find("schema is version 99"), std::string::npos)
      << refused.status().message();
  EXPECT_NE(refused.status().message().find(
                "knows versions up to " + std::to_string(BundledPgMigrations().size())),
            std::string::npos)
      << refused.status().message();
  EXPECT_EQ(Version(), 99);  // untouched
}

TEST_F(PgStoreTest, AFailingMigrationLeavesThePreviousVersion) {
  const Migration broken[] = {BundledPgMigrations()[0],
                              {2, "0002_broken", "CREATE TABLE extra(x int); SELECT * FROM nowhere;"}};
  auto opened = PgStore::Open(uri(), {}, broken);
  ASSERT_FALSE(opened.ok());
  EXPECT_NE(opened.status().message().find("0002_broken"), std::string::npos)
      << opened.status().message();
  EXPECT_EQ(Version(), 1);
  EXPECT_EQ(Count("SELECT count(*) FROM pg_tables WHERE tablename = 'extra'"), 0);
}

// Several valet-server processes start on one new database at once: the
// advisory lock makes exactly one of them run each step.
TEST_F(PgStoreTest, ConcurrentOpenersMigrateOnce) {
  constexpr int kOpeners = 4;
  std::vector<Status> results(kOpeners);
  std::vector<std::thread> threads;
  for (int i = 0; i < kOpeners; ++i) {
    threads.emplace_back([&, i] {
      auto store = PgStore::Open(uri());
      results[static_cast<std::size_t>(i)] = store.ok() ? Status::Ok() : store.status();
    });
  }
  for (auto& t : threads) t.join();
  for (const Status& s : results) EXPECT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(Version(), static_cast<std::int64_t>(BundledPgMigrations().size()));
  EXPECT_EQ(Count("SELECT count(*) FROM manager_counters"), 1);  // 0004's row, inserted once
}

TEST_F(PgStoreTest, TruncateOfTheAuditLogIsRefused) {
  ASSERT_TRUE(PgStore::Open(uri()).ok());
  Status s = backend_.RawExec("TRUNCATE audit");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("append-only"), std::string::npos) << s.message();
}

TEST_F(PgStoreTest, AnUnreachableDatabaseIsUnavailableAndNamed) {
  auto store = PgStore::Open("postgresql:///valet?host=/nonexistent-valet-dir&user=valet");
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().code(), Code::kUnavailable) << store.status().ToString();
  EXPECT_NE(store.status().message().find("cannot connect to postgresql:///valet"),
            std::string::npos)
      << store.status().message();
  EXPECT_EQ(pg::Redact("postgresql://u:secret@h:5432/db"), "postgresql://u:***@h:5432/db");
  EXPECT_EQ(DescribeStore("postgresql://u:secret@h/db"), "postgresql://u:***@h/db");
  EXPECT_EQ(DescribeStore("valet.db"), "valet.db");
}

// pg_ctl restart: commits are UNAVAILABLE while the database is down and
// succeed again afterwards on a fresh session, with nothing committed lost.
TEST_F(PgStoreTest, ReconnectsAfterTheDatabaseRestarts) {
  auto store = PgStore::Open(uri());
  ASSERT_TRUE(store.ok()) << store.status().ToString();
  Change first;
  first.audit.push_back(Row(1, "enter"));
  ASSERT_TRUE((*store)->Commit({&first, 1}).ok());

  std::string why;
  testing::PgCluster* cluster = testing::PgClusterEnvironment::Get(&why);
  ASSERT_NE(cluster, nullptr) << why;
  ASSERT_TRUE(cluster->StopServer(&why)) << why;
  Change second;
  second.audit.push_back(Row(2, "grant"));
  Status down = (*store)->Commit({&second, 1});
  EXPECT_EQ(down.code(), Code::kUnavailable) << down.ToString();
  EXPECT_EQ((*store)->Load().status().code(), Code::kUnavailable);
  ASSERT_TRUE(cluster->StartServer(&why)) << why;

  Status up = (*store)->Commit({&second, 1});
  ASSERT_TRUE(up.ok()) << up.ToString();
  auto image = (*store)->Load();
  ASSERT_TRUE(image.ok()) << image.status().ToString();
  EXPECT_EQ(image->last_audit->seq, 2);
}

// The lease's fencing epoch is checked by PostgreSQL inside the commit's own
// transaction: once another process took the lease, this one's writes are
// refused and none of them lands.
TEST_F(PgStoreTest, AFencedCommitIsRefusedByTheDatabase) {
  auto store = PgStore::Open(uri());
  ASSERT_TRUE(store.ok()) << store.status().ToString();
  ASSERT_TRUE(backend_.RawExec("UPDATE lease SET epoch = 3, holder = '127.0.0.1:1111', "
                               "expires_at = now() + interval '1 hour'").ok());
  (*store)->SetFence(3);
  Change mine;
  mine.audit.push_back(Row(1, "enter"));
  ASSERT_TRUE((*store)->Commit({&mine, 1}).ok());

  // A standby took over: epoch 4.
  ASSERT_TRUE(backend_.RawExec("UPDATE lease SET epoch = 4, holder = '127.0.0.1:2222', "
                               "expires_at = now() + interval '1 hour'").ok());
  Change late;
  late.insert_holds.push_back(HoldRecord{5, "car-1", HoldKind::kOccupied, std::nullopt, 2});
  late.audit.push_back(Row(2, "grant"));
  Status refused = (*store)->Commit({&late, 1});
  EXPECT_EQ(refused.code(), Code::kAborted) << refused.ToString();
  EXPECT_NE(refused.message().find("fenced"), std::string::npos) << refused.message();
  EXPECT_NE(refused.message().find("127.0.0.1:2222"), std::string::npos) << refused.message();
  EXPECT_EQ(Count("SELECT count(*) FROM audit"), 1);
  EXPECT_EQ(Count("SELECT count(*) FROM holds"), 0);

  // The same epoch with a lapsed lease is refused too: nobody renewed it.
  ASSERT_TRUE(backend_.RawExec("UPDATE lease SET epoch = 4, expires_at = now() - interval '1 s'").ok());
  (*store)->SetFence(4);
  Status lapsed = (*store)->Commit({&late, 1});
  EXPECT_EQ(lapsed.code(), Code::kAborted) << lapsed.ToString();
  EXPECT_NE(lapsed.message().find("lapsed"), std::string::npos) << lapsed.message();
  EXPECT_EQ(Count("SELECT count(*) FROM audit"), 1);
}

}  // namespace
}  // namespace valet
