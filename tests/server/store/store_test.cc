// The Store guarantees, one test body per guarantee, run on both backends
// (SQLite and PostgreSQL): the same records in, the same answers out.
#include <gtest/gtest.h>

#include <random>

#include "tests/server/store/audit_seqs.h"
#include "tests/support/store_backends.h"

namespace valet {
namespace {

// Stops the binary's PostgreSQL cluster after the last test.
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

template <typename Backend>
class StoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string why;
    ASSERT_TRUE(backend_.ready(&why)) << why;
    auto opened = backend_.OpenStore();
    ASSERT_TRUE(opened.ok()) << opened.status().ToString();
    store_ = std::move(opened).value();
    Change c;
    c.put_cars.push_back(CarRecord{"car-1", 1, false, true, std::nullopt, false});
    c.put_cars.push_back(CarRecord{"car-2", 1, false, true, std::nullopt, false});
    c.insert_holds.push_back(HoldRecord{5, "car-1", HoldKind::kOccupied, std::nullopt, 1});
    c.audit.push_back(Row(1, "enter"));
    ASSERT_TRUE(this->store_->Commit({&c, 1}).ok());
  }

  Result<std::unique_ptr<AuditSource>> OpenSource() { return OpenAuditSource(backend_.spec()); }

  Backend backend_;
  std::unique_ptr<Store> store_;
};

TYPED_TEST_SUITE(StoreTest, testing::StoreBackends, testing::BackendName);

TYPED_TEST(StoreTest, SchemaRefusesASecondHolderOfAVertex) {
  Change c;
  c.insert_holds.push_back(HoldRecord{5, "car-2", HoldKind::kReserved, std::nullopt, 2});
  c.audit.push_back(Row(2, "grant"));
  Status s = this->store_->Commit({&c, 1});
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("hold of vertex 5 for car-2"), std::string::npos) << s.message();
  auto image = this->store_->Load();
  ASSERT_EQ(image->holds.size(), 1u);
  EXPECT_EQ(image->holds[0].holder, "car-1");
  EXPECT_EQ(image->last_audit->seq, 1);  // the audit row went with it: all or nothing
}

TYPED_TEST(StoreTest, CarsKeepTheirRobotAndDoubtAcrossALoad) {
  Change c;
  c.put_cars.push_back(CarRecord{"car-2", 2, false, true, RobotId{4}, true});
  c.audit.push_back(Row(2, "resync"));
  ASSERT_TRUE(this->store_->Commit({&c, 1}).ok());
  auto image = this->store_->Load();
  ASSERT_TRUE(image.ok());
  ASSERT_EQ(image->cars.size(), 2u);
  EXPECT_EQ(image->cars[0].robot_id, std::nullopt);  // car-1: never said
  EXPECT_FALSE(image->cars[0].in_doubt);
  EXPECT_EQ(image->cars[1], (CarRecord{"car-2", 2, false, true, RobotId{4}, true}));
}

// Migration 0005 (pipelined grants): a grant keeps the request it answers.
TYPED_TEST(StoreTest, GrantsKeepTheRequestTheyAnswerAcrossALoad) {
  Change c;
  c.put_grants.push_back(GrantRecord{7, "car-1", 1, {5, 6}, GrantState::kActive, 2, RequestId{41}});
  c.put_grants.push_back(GrantRecord{8, "car-2", 1, {6, 10}, GrantState::kActive, 2, std::nullopt});
  c.audit.push_back(Row(2, "grant"));
  ASSERT_TRUE(this->store_->Commit({&c, 1}).ok());
  auto image = this->store_->Load();
  ASSERT_TRUE(image.ok()) << image.status().ToString();
  ASSERT_EQ(image->active_grants.size(), 2u);
  EXPECT_EQ(image->active_grants[0].request_id, RequestId{41});
  EXPECT_EQ(image->active_grants[0].path, (std::vector<VertexId>{5, 6}));
  EXPECT_EQ(image->active_grants[1].request_id, std::nullopt);
}

TYPED_TEST(StoreTest, AFailingChangeInAGroupRollsBackTheWholeGroup) {
  Change good;
  good.insert_holds.push_back(HoldRecord{6, "car-2", HoldKind::kOccupied, std::nullopt, 2});
  good.audit.push_back(Row(2, "enter"));
  Change bad;
  bad.erase_holds.push_back(HoldRecord{5, "car-2", HoldKind::kOccupied, std::nullopt, 0});
  bad.audit.push_back(Row(3, "release"));
  const Change group[] = {good, bad};
  Status s = this->store_->Commit(group);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("expected it held by car-2"), std::string::npos) << s.message();
  auto image = this->store_->Load();
  EXPECT_EQ(image->holds.size(), 1u);
  EXPECT_EQ(image->last_audit->seq, 1);
}

// The parking manager's rows (migration 0004) go with the audit row of their
// change, all or nothing, and load back in the queue's and the waiters' order.
TYPED_TEST(StoreTest, ManagerRowsCommitWithTheirAuditRowAndLoadInOrder) {
  Change queued;
  queued.audit.push_back(Row(2, "pickup_request"));
  queued.manager.put_pickups = {PickupRecord{2, std::string("car-2")}, PickupRecord{1, std::nullopt}};
  queued.manager.last_pickup_id = 2;
  queued.manager.put_missions.push_back(
      MissionRecord{"car-2", "awaiting_space", std::nullopt, std::nullopt, std::nullopt, 2});
  queued.manager.put_missions.push_back(
      MissionRecord{"car-1", "to_pickup", 4, 7, std::string("car-1"), 1});
  ASSERT_TRUE(this->store_->Commit({&queued, 1}).ok());
  auto image = this->store_->Load();
  ASSERT_TRUE(image.ok()) << image.status().ToString();
  ASSERT_EQ(image->manager.pickups.size(), 2u);
  EXPECT_EQ(image->manager.pickups[0], (PickupRecord{1, std::nullopt}));
  EXPECT_EQ(image->manager.pickups[1], (PickupRecord{2, std::string("car-2")}));
  EXPECT_EQ(image->manager.last_pickup_id, 2);
  ASSERT_EQ(image->manager.missions.size(), 2u);
  EXPECT_EQ(image->manager.missions[0].car_id, "car-1");  // by since_seq: oldest first
  EXPECT_EQ(image->manager.missions[0].target, 4);
  EXPECT_EQ(image->manager.missions[0].pickup_id, 7);
  EXPECT_EQ(image->manager.missions[0].pickup_car, std::string("car-1"));

  // A change whose audit row cannot be written leaves the manager's rows as they were.
  Change broken;
  broken.audit.push_back(Row(2, "dispatch"));  // seq 2 exists: refused
  broken.manager.erase_pickups = {1};
  broken.manager.erase_missions = {"car-1"};
  ASSERT_FALSE(this->store_->Commit({&broken, 1}).ok());
  image = this->store_->Load();
  EXPECT_EQ(image->manager.pickups.size(), 2u);
  EXPECT_EQ(image->manager.missions.size(), 2u);

  // A phase the manager does not save (parked) is refused by the schema.
  Change parked;
  parked.manager.put_missions.push_back(
      MissionRecord{"car-1", "parked", std::nullopt, std::nullopt, std::nullopt, 3});
  EXPECT_FALSE(this->store_->Commit({&parked, 1}).ok());
}

TYPED_TEST(StoreTest, AuditRowsCannotBeUpdatedOrDeleted) {
  Status update = this->backend_.RawExec("UPDATE audit SET kind = 'forged' WHERE seq = 1");
  ASSERT_FALSE(update.ok());
  EXPECT_NE(update.message().find("append-only"), std::string::npos) << update.message();
  Status erase = this->backend_.RawExec("DELETE FROM audit");
  ASSERT_FALSE(erase.ok());
  EXPECT_NE(erase.message().find("append-only"), std::string::npos) << erase.message();
  auto source = this->OpenSource();
  ASSERT_TRUE(source.ok()) << source.status().ToString();
  int rows = 0;
  ASSERT_TRUE((*source)
                  ->ReadAudit({},
                              [&](const AuditRecord& r) {
                                EXPECT_EQ(r.kind, AuditKind::kEnter);
                                return ++rows, true;
                              })
                  .ok());
  EXPECT_EQ(rows, 1);
}

TYPED_TEST(StoreTest, AuditRowsKeepTheirPathAndAnUnreadableRowIsNamed) {
  Change c;
  AuditRecord request = Row(2, "request");
  request.path = {5, 6, 10};
  request.detail = "wait=1";
  c.audit.push_back(request);
  c.audit.push_back(Row(3, "release"));  // no path: NULL
  ASSERT_TRUE(this->store_->Commit({&c, 1}).ok());
  auto source = this->OpenSource();
  ASSERT_TRUE(source.ok()) << source.status().ToString();
  std::vector<AuditRecord> rows;
  ASSERT_TRUE((*source)
                  ->ReadAudit({},
                              [&](const AuditRecord& r) {
                                rows.push_back(r);
                                return true;
                              })
                  .ok());
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[1], request);
  EXPECT_TRUE(rows[2].path.empty());
  auto image = this->store_->Load();
  ASSERT_TRUE(image.ok()) << image.status().ToString();
  EXPECT_EQ(image->last_audit, rows[2]);

  // A kind this valet does not know (a newer server's, or an edit) and a
  // path that is no list of vertices are refused by name, not guessed at.
  ASSERT_TRUE(this->backend_
                  .RawExec("INSERT INTO audit(seq, at_ms, kind, prev_hash, hash) "
                           "VALUES (4, 1, 'forged', 'p', 'h')")
                  .ok());
  Status read = (*source)->ReadAudit({}, [](const AuditRecord&) { return true; });
  EXPECT_EQ(read.code(), Code::kDataLoss) << read.ToString();
  EXPECT_EQ(read.message(), "audit row 4: table audit has an unreadable kind 'forged'");
  auto loaded = this->store_->Load();
  EXPECT_EQ(loaded.status().code(), Code::kDataLoss) << loaded.status().ToString();
}

TYPED_TEST(StoreTest, AnAuditPathThatIsNoListOfVerticesIsNamed) {
  ASSERT_TRUE(this->backend_
                  .RawExec("INSERT INTO audit(seq, at_ms, kind, prev_hash, hash, path) "
                           "VALUES (2, 1, 'grant', 'p', 'h', '5,x')")
                  .ok());
  auto source = this->OpenSource();
  ASSERT_TRUE(source.ok()) << source.status().ToString();
  Status read = (*source)->ReadAudit({}, [](const AuditRecord&) { return true; });
  EXPECT_EQ(read.code(), Code::kDataLoss) << read.ToString();
  EXPECT_EQ(read.message(), "audit row 2: table audit has an unreadable path '5,x'");
}

TYPED_TEST(StoreTest, AnotherProcessHoldingTheWriteLockGivesUnavailable) {
  this->store_.reset();
  auto opened = this->backend_.OpenStore(/*lock_timeout_ms=*/50);
  ASSERT_TRUE(opened.ok()) << opened.status().ToString();
  ASSERT_TRUE(this->backend_.HoldWriteLock().ok());
  Change c;
  c.audit.push_back(Row(2, "shutdown"));
  Status s = (*opened)->Commit({&c, 1});
  EXPECT_EQ(s.code(), Code::kUnavailable) << s.ToString();
  ASSERT_TRUE(this->backend_.ReleaseWriteLock().ok());
  EXPECT_TRUE((*opened)->Commit({&c, 1}).ok());
}

TYPED_TEST(StoreTest, AuditSourceFiltersByCarKindAndSeq) {
  Change c;
  for (AuditSeq seq = 2; seq <= 6; ++seq) {
    AuditRecord r = Row(seq, seq % 2 == 0 ? "grant" : "release");
    r.car_id = seq <= 4 ? "car-1" : "car-2";
    c.audit.push_back(r);
  }
  ASSERT_TRUE(this->store_->Commit({&c, 1}).ok());
  auto source = this->OpenSource();
  ASSERT_TRUE(source.ok()) << source.status().ToString();
  std::vector<AuditSeq> seen;
  AuditQuery q;
  q.car_id = "car-1";
  q.kind = AuditKind::kGrant;
  ASSERT_TRUE((*source)->ReadAudit(q, [&](const AuditRecord& r) {
    seen.push_back(r.seq);
    return true;
  }).ok());
  EXPECT_EQ(seen, (std::vector<AuditSeq>{2, 4}));
  seen.clear();
  AuditQuery after;
  after.after_seq = 4;
  after.limit = 1;
  ASSERT_TRUE((*source)->ReadAudit(after, [&](const AuditRecord& r) {
    seen.push_back(r.seq);
    return true;
  }).ok());
  EXPECT_EQ(seen, (std::vector<AuditSeq>{5}));
}

// The SQLite store answers a query by car or by vertex one bucket of 256
// seqs at a time (migrations/0007_audit_bucket_indexes.sql). Every filter,
// alone and together, with starts and limits that fall inside a bucket and
// on its edges, must give the rows a plain filter over the log gives.
TYPED_TEST(StoreTest, AuditQueriesAnswerAsAFilterOverTheWholeLogAcrossBuckets) {
  const std::vector<std::string> kinds = {"grant", "release", "arrive", "block"};
  std::vector<AuditRecord> log;
  Change c;
  std::mt19937 rng(15);
  for (AuditSeq seq = 2; seq <= 1300; ++seq) {
    AuditRecord r = Row(seq, kinds[rng() % kinds.size()]);
    if (rng() % 5 != 0) r.car_id = "car-" + std::to_string(1 + rng() % 3);
    if (rng() % 3 != 0) r.vertex_id = static_cast<VertexId>(1 + rng() % 4);
    c.audit.push_back(r);
  }
  ASSERT_TRUE(this->store_->Commit({&c, 1}).ok());
  auto source = this->OpenSource();
  ASSERT_TRUE(source.ok()) << source.status().ToString();
  log.push_back(Row(1, "enter"));  // SetUp's
  log.insert(log.end(), c.audit.begin(), c.audit.end());
  const std::vector<AuditSeq> starts = {0, 1, 100, 254, 255, 256, 257, 511, 767, 1023, 1299, 1300};
  for (int trial = 0; trial < 300; ++trial) {
    AuditQuery q;
    if (rng() % 2) q.car_id = "car-" + std::to_string(1 + rng() % 4);  // car-4 has no rows
    if (rng() % 2) q.vertex_id = static_cast<VertexId>(1 + rng() % 5);
    if (rng() % 3 == 0) q.kind = ParseAuditKind(kinds[rng() % kinds.size()]).value();
    if (rng() % 4 == 0) q.since_ms = 1000 + static_cast<std::int64_t>(rng() % 1300);
    if (rng() % 4 == 0) q.until_ms = 1000 + static_cast<std::int64_t>(rng() % 1300);
    q.after_seq = starts[rng() % starts.size()];
    if (rng() % 2) q.limit = 1 + rng() % 40;
    std::vector<AuditSeq> want, got;
    for (const AuditRecord& r : log) {
      if (q.limit != 0 && want.size() == q.limit) break;
      if (r.seq <= q.after_seq) continue;
      if (q.car_id && r.car_id != q.car_id) continue;
      if (q.vertex_id && r.vertex_id != q.vertex_id) continue;
      if (q.kind && r.kind != *q.kind) continue;
      if (q.since_ms && r.at_ms < *q.since_ms) continue;
      if (q.until_ms && r.at_ms >= *q.until_ms) continue;
      want.push_back(r.seq);
    }
    got = testing::AuditSeqs(**source, q);
    ASSERT_EQ(got, want) << "trial " << trial << ": car " << q.car_id.value_or("-") << " vertex "
                         << (q.vertex_id ? std::to_string(*q.vertex_id) : "-") << " after "
                         << q.after_seq << " limit " << q.limit;
  }
  // A sink that says stop is not called again, across a bucket's edge too.
  AuditQuery by_car;
  by_car.car_id = "car-1";
  int calls = 0;
  ASSERT_TRUE((*source)->ReadAudit(by_car, [&](const AuditRecord&) { return ++calls < 3; }).ok());
  EXPECT_EQ(calls, 3);
}

TYPED_TEST(StoreTest, ReadConsistently_SeesOneCommittedStateWhileTheWriterCommits) {
  auto source = this->OpenSource();
  ASSERT_TRUE(source.ok()) << source.status().ToString();
  auto count_rows = [&] {
    int rows = 0;
    EXPECT_TRUE((*source)->ReadAudit({}, [&](const AuditRecord&) { return ++rows, true; }).ok());
    return rows;
  };
  auto count_holds = [&] {
    auto holds = (*source)->ReadHolds();
    EXPECT_TRUE(holds.ok()) << holds.status().ToString();
    return holds.ok() ? holds->size() : 0u;
  };
  Status read = (*source)->ReadConsistently([&] {
    EXPECT_EQ(count_rows(), 1);
    Change c;  // the writer commits between the two reads
    c.insert_holds.push_back(HoldRecord{6, "car-2", HoldKind::kOccupied, std::nullopt, 2});
    c.audit.push_back(Row(2, "enter"));
    EXPECT_TRUE(this->store_->Commit({&c, 1}).ok());
    EXPECT_EQ(count_holds(), 1u) << "the holds table as of the first read";
    EXPECT_EQ(count_rows(), 1);
    return Status::Ok();
  });
  ASSERT_TRUE(read.ok()) << read.ToString();
  EXPECT_EQ(count_rows(), 2) << "after it, the new commit is seen";
  EXPECT_EQ(count_holds(), 2u);
  // A failing body's status comes back and the transaction is still ended.
  EXPECT_EQ((*source)->ReadConsistently([] { return Status::Unavailable("x"); }).code(),
            Status::Unavailable("x").code());
  EXPECT_TRUE((*source)->ReadConsistently([] { return Status::Ok(); }).ok());
}

}  // namespace
}  // namespace valet
