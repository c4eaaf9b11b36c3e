// I/O faults under the ledger: a VFS fails the Nth write or sync (once, or
// from then on), for N stepping forward until the script runs clean. Every
// failure must reach the caller as a clean error, no half-made grant may
// exist, and the database must reopen consistent, holding every grant the
// ledger acknowledged.
#include <gtest/gtest.h>

#include "tests/server/ledger/ledger_fixture.h"
#include "tests/server/store/fault_vfs.h"

namespace valet {
namespace {

using testing::FaultMode;
using testing::FaultOp;

struct FaultCase {
  FaultOp op;
  FaultMode mode;
};

void PrintTo(const FaultCase& c, std::ostream* os) {
  *os << (c.op == FaultOp::kWrite ? "write" : "sync") << "/"
      << (c.mode == FaultMode::kOnce ? "once" : "always");
}

bool IsStorageError(Code code) {
  return code == Code::kUnavailable || code == Code::kInternal || code == Code::kDataLoss ||
         code == Code::kResourceExhausted;
}

class LedgerFaultTest : public ::testing::TestWithParam<FaultCase> {};

TEST_P(LedgerFaultTest, EveryFailureIsCleanAndNothingAcknowledgedIsLost) {
  testing::RegisterFaultVfs();
  const Lot lot = testing::LoadBundledLot("seed-16");
  int runs_with_a_fault = 0;
  for (std::int64_t nth = 1; nth <= 400; ++nth) {
    SCOPED_TRACE("fault at call " + std::to_string(nth));
    testing::TempDir dir;
    const std::string db = dir.File("fault.db");
    std::set<GrantId> acknowledged;
    {
      SqliteOptions options;
      options.vfs = testing::kFaultVfs;
      options.checkpoint = SqliteOptions::Checkpoint::kInline;  // the faults count commits' I/O
      auto store = SqliteStore::Open(db, options);
      ASSERT_TRUE(store.ok()) << store.status().ToString();
      auto ledger = Ledger::Open(lot, std::move(store).value());
      ASSERT_TRUE(ledger.ok());
      Ledger& l = **ledger;
      auto a = l.Attach("car-a", 1);
      auto b = l.Attach("car-b", 2);
      ASSERT_TRUE(a.ok() && b.ok());

      testing::ArmFault(GetParam().op, nth, GetParam().mode);
      std::vector<Status> results;
      auto reserve = [&](const std::string& car, Epoch e, std::vector<VertexId> path) {
        auto r = l.Reserve({car, e, std::move(path), false});
        if (r.ok() && r->kind == ReserveOutcome::Kind::kGranted) {
          acknowledged.insert(r->grant.grant_id);
        }
        results.push_back(r.status());
      };
      reserve("car-a", a->epoch, {1, 6, 10, 14});
      results.push_back(l.Arrive("car-a", a->epoch, 6));
      results.push_back(l.Release("car-a", a->epoch, 1));
      results.push_back(l.Arrive("car-a", a->epoch, 10));
      results.push_back(l.Release("car-a", a->epoch, 6));
      reserve("car-b", b->epoch, {2, 6, 5});
      results.push_back(l.Arrive("car-a", a->epoch, 14));
      results.push_back(l.Release("car-a", a->epoch, 10));
      results.push_back(l.Block(9, "fault test"));
      results.push_back(
          l.Record(AuditKind::kShutdown, std::nullopt, std::nullopt, "reason=fault test"));
      const std::int64_t injected = testing::FaultsInjected();
      testing::DisarmFault();
      for (const Status& s : results) {
        // A failure is either the storage error itself or a clean refusal
        // of a later step whose precondition the failed step did not create.
        if (!s.ok()) {
          EXPECT_TRUE(IsStorageError(s.code()) || s.code() == Code::kFailedPrecondition)
              << s.ToString();
          EXPECT_FALSE(s.message().empty());
        }
      }
      if (injected == 0) {
        for (const Status& s : results) EXPECT_TRUE(s.ok()) << s.ToString();
      } else {
        ++runs_with_a_fault;
        const bool any_storage_error = std::any_of(
            results.begin(), results.end(), [](const Status& s) { return IsStorageError(s.code()); });
        EXPECT_TRUE(any_storage_error) << "a fault was injected but every call said OK";
        if (GetParam().mode == FaultMode::kOnce) {
          // The ledger recovers once the disk does.
          EXPECT_TRUE(
              l.Record(AuditKind::kShutdown, std::nullopt, std::nullopt, "reason=recovered").ok());
        }
      }
      if (injected == 0) break;  // N is past the script's last write: done
    }
    auto store = SqliteStore::Open(db);
    ASSERT_TRUE(store.ok()) << store.status().ToString();
    auto integrity = (*store)->IntegrityCheck();
    ASSERT_TRUE(integrity.ok());
    EXPECT_EQ(*integrity, "ok");
    store->reset();
    auto source = SqliteAuditSource::Open(db);
    ASSERT_TRUE(source.ok());
    auto verdict = VerifyAudit(**source);
    ASSERT_TRUE(verdict.ok());
    EXPECT_FALSE(verdict->chain_break) << *verdict->chain_break;
    for (const auto& v : verdict->violations) ADD_FAILURE() << v.what;
    for (const auto& d : verdict->holds_mismatch) ADD_FAILURE() << d;
    std::set<GrantId> committed;
    ASSERT_TRUE((*source)
                    ->ReadAudit({},
                                [&](const AuditRecord& r) {
                                  if (r.kind == AuditKind::kGrant) committed.insert(*r.grant_id);
                                  return true;
                                })
                    .ok());
    for (GrantId g : acknowledged) EXPECT_TRUE(committed.count(g)) << "lost grant " << g;
    if (::testing::Test::HasFailure()) break;
  }
  EXPECT_GT(runs_with_a_fault, 3) << "the script should reach several writes or syncs";
  std::cout << "[ faults ] " << runs_with_a_fault << " runs with an injected fault\n";
}

INSTANTIATE_TEST_SUITE_P(Faults, LedgerFaultTest,
                         ::testing::Values(FaultCase{FaultOp::kWrite, FaultMode::kOnce},
                                           FaultCase{FaultOp::kWrite, FaultMode::kAlways},
                                           FaultCase{FaultOp::kSync, FaultMode::kOnce},
                                           FaultCase{FaultOp::kSync, FaultMode::kAlways}));

}  // namespace
}  // namespace valet
