#include "server/store/migrations.h"

#include <gtest/gtest.h>

#include "server/store/sqlite_store.h"
#include "tests/server/store/audit_seqs.h"
#include "tests/support/temp_dir.h"

namespace valet {
namespace {

int64_t UserVersion(const std::string& path) {
  auto db = sqlite::Db::Open(path, 1000);
  EXPECT_TRUE(db.ok());
  return *db->PragmaInt("user_version");
}

bool HasIndex(const std::string& path, const std::string& name) {
  auto db = sqlite::Db::Open(path, 1000);
  auto s = db->Prepare("SELECT 1 FROM sqlite_master WHERE type = 'index' AND name = ?1");
  s->Bind(1, std::string_view(name));
  return *s->Step();
}

TEST(Migrations, BundledAreNumberedFromOne) {
  auto all = BundledMigrations();
  ASSERT_GE(all.size(), 2u);
  for (std::size_t i = 0; i < all.size(); ++i) EXPECT_EQ(all[i].version, static_cast<int>(i) + 1);
  EXPECT_EQ(all[0].name, "0001_init");
}

TEST(Migrations, FreshDatabaseGetsEveryMigration) {
  testing::TempDir dir;
  const std::string path = dir.File("fresh.db");
  ASSERT_TRUE(SqliteStore::Open(path).ok());
  EXPECT_EQ(UserVersion(path), static_cast<int64_t>(BundledMigrations().size()));
  EXPECT_TRUE(HasIndex(path, "audit_by_car_bucket"));
  EXPECT_TRUE(HasIndex(path, "audit_by_vertex_bucket"));
  // Version 7 replaced these (migrations/0007_audit_bucket_indexes.sql).
  EXPECT_FALSE(HasIndex(path, "audit_by_car"));
  EXPECT_FALSE(HasIndex(path, "audit_by_vertex"));
}

TEST(Migrations, UpgradesAVersionOneDatabaseAndKeepsItsRows) {
  testing::TempDir dir;
  const std::string path = dir.File("old.db");
  {
    // A database as version 1 of the code left it (today's store would
    // write columns version 1 lacks, so the row goes in as SQL).
    auto v1 = sqlite::Db::Open(path, 1000);
    ASSERT_TRUE(v1.ok()) << v1.status().ToString();
    ASSERT_TRUE(Migrate(*v1, BundledMigrations().subspan(0, 1)).ok());
    ASSERT_TRUE(v1->Exec("INSERT INTO cars(car_id, epoch, lost, active) "
                         "VALUES ('car-7', 3, 0, 1)").ok());
    // Rows in two buckets of 256 seqs, for the by-car index version 7 builds.
    ASSERT_TRUE(v1->Exec("INSERT INTO audit(seq, at_ms, kind, car_id, vertex_id, prev_hash, hash) "
                         "VALUES (1, 5, 'enter', 'car-7', 4, 'p', 'h'), "
                         "(2, 6, 'enter', 'car-8', 5, 'p', 'h'), "
                         "(300, 7, 'release', 'car-7', 4, 'p', 'h')")
                    .ok());
  }
  ASSERT_EQ(UserVersion(path), 1);
  EXPECT_FALSE(HasIndex(path, "audit_by_car_bucket"));
  auto upgraded = SqliteStore::Open(path);
  ASSERT_TRUE(upgraded.ok()) << upgraded.status().ToString();
  EXPECT_EQ(UserVersion(path), static_cast<int64_t>(BundledMigrations().size()));
  EXPECT_TRUE(HasIndex(path, "audit_by_car_bucket"));
  EXPECT_FALSE(HasIndex(path, "audit_by_car"));
  auto image = (*upgraded)->Load();
  ASSERT_TRUE(image.ok());
  ASSERT_EQ(image->cars.size(), 1u);
  EXPECT_EQ(image->cars[0].car_id, "car-7");
  EXPECT_EQ(image->cars[0].epoch, 3);
  // Version 3: a car from before it has no robot on record and is not in doubt.
  EXPECT_EQ(image->cars[0].robot_id, std::nullopt);
  EXPECT_FALSE(image->cars[0].in_doubt);
  // Version 7's indexes cover the rows written before it.
  auto source = SqliteAuditSource::Open(path);
  ASSERT_TRUE(source.ok()) << source.status().ToString();
  AuditQuery by_car, by_vertex;
  by_car.car_id = "car-7";
  by_vertex.vertex_id = 5;
  EXPECT_EQ(testing::AuditSeqs(**source, by_car), (std::vector<AuditSeq>{1, 300}));
  EXPECT_EQ(testing::AuditSeqs(**source, by_vertex), (std::vector<AuditSeq>{2}));
}

TEST(Migrations, RefusesADatabaseNewerThanTheCode) {
  testing::TempDir dir;
  const std::string path = dir.File("future.db");
  ASSERT_TRUE(SqliteStore::Open(path).ok());
  {
    auto db = sqlite::Db::Open(path, 1000);
    ASSERT_TRUE(db->Exec("PRAGMA user_version = 99").ok());
  }
  auto refused = SqliteStore::Open(path);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), Code::kFailedPrecondition);
  EXPECT_NE(refused.status().message().find("schema is version 99"), std::string::npos)
      << refused.status().message();
  EXPECT_NE(refused.status().message().find("knows versions up to " +
                                            std::to_string(BundledMigrations().size())),
            std::string::npos)
      << refused.status().message();
  EXPECT_EQ(UserVersion(path), 99);  // untouched
}

TEST(Migrations, AFailingMigrationLeavesThePreviousVersion) {
  testing::TempDir dir;
  const std::string path = dir.File("broken.db");
  const Migration broken[] = {BundledMigrations()[0],
                              {2, "0002_broken", "CREATE TABLE extra(x); SELECT * FROM nowhere;"}};
  auto opened = SqliteStore::Open(path, {}, broken);
  ASSERT_FALSE(opened.ok());
  EXPECT_NE(opened.status().message().find("0002_broken"), std::string::npos)
      << opened.status().message();
  EXPECT_EQ(UserVersion(path), 1);
  auto db = sqlite::Db::Open(path, 1000);
  auto s = db->Prepare("SELECT count(*) FROM sqlite_master WHERE name = 'extra'");
  ASSERT_TRUE(*s->Step());
  EXPECT_EQ(s->ColumnInt(0), 0);  // the half-applied migration was rolled back
}

}  // namespace
}  // namespace valet
