// A ledger on a lot from lots/, over a SQLite database in a temp dir (or
// the store a --db spec names, e.g. a PostgreSQL URI from
// tests/support/store_backends.h), with the waiting requests it grants
// collected for the test to wait on.
#ifndef VALET_TESTS_SERVER_LEDGER_LEDGER_FIXTURE_H_
#define VALET_TESTS_SERVER_LEDGER_LEDGER_FIXTURE_H_

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>

#include "server/audit/audit_replay.h"
#include "server/ledger/ledger.h"
#include "server/lot/lot_file.h"
#include "server/store/open_store.h"
#include "server/store/sqlite_store.h"
#include "tests/support/temp_dir.h"

namespace valet::testing {

inline Lot LoadBundledLot(const std::string& name) {
  auto lot = LoadLotFile(std::string(VALET_SOURCE_DIR) + "/lots/" + name + ".toml");
  EXPECT_TRUE(lot.ok()) << lot.status().ToString();
  return std::move(lot).value();
}

// The same lot with policy.pipelining set (rules.h F1-F5; lots default to on).
inline Lot WithPipelining(const Lot& lot, bool pipelining) {
  Policy policy = lot.policy();
  policy.pipelining = pipelining;
  auto built = Lot::Build(lot.name(), lot.vertices(), policy);
  EXPECT_TRUE(built.ok()) << built.status().ToString();
  return std::move(built).value();
}

// What the ledger's listener announced on its writer thread: grants of
// waiting requests, hand-overs, cuts and deadlocks, all kept, for a test to
// wait on and read back. Not a GrantBoard (server/ledger/grant_board.h),
// whose waiters take each grant once: a test reads a grant as often as it
// likes and asks for the later one of a re-queued request.
class Announcements {
 public:
  void Post(RequestId id, const Grant& g) {
    std::lock_guard lock(mu_);
    grants_[id] = g;
    cv_.notify_all();
  }
  // The grant of request `id` later than grant `after` (a cut follower's
  // request is granted again under its old id, rules.h F4).
  std::optional<Grant> WaitFor(RequestId id, std::chrono::milliseconds timeout,
                               GrantId after = 0) {
    std::unique_lock lock(mu_);
    if (!cv_.wait_for(lock, timeout, [&] {
          auto it = grants_.find(id);
          return it != grants_.end() && it->second.grant_id > after;
        })) {
      return std::nullopt;
    }
    return grants_[id];
  }
  void HandedOver(const HandOff& h) {
    std::lock_guard lock(mu_);
    handed_[h.grant_id].insert(h.vertex);
    handoffs_.push_back(h);
    cv_.notify_all();
  }
  void WasCut(const Cut& c) {
    std::lock_guard lock(mu_);
    cuts_[c.grant_id] = c;
    cut_list_.push_back(c);
    cv_.notify_all();
  }
  // True once `vertex` was handed to grant `grant`.
  bool Handed(GrantId grant, VertexId vertex) {
    std::lock_guard lock(mu_);
    auto it = handed_.find(grant);
    return it != handed_.end() && it->second.count(vertex) > 0;
  }
  bool WaitHanded(GrantId grant, VertexId vertex, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mu_);
    return cv_.wait_for(lock, timeout, [&] {
      auto it = handed_.find(grant);
      return it != handed_.end() && it->second.count(vertex) > 0;
    });
  }
  // Cuts and hand-overs are announced just after the call that caused them
  // returns: wait for them rather than read once.
  std::optional<Cut> CutOf(GrantId grant,
                           std::chrono::milliseconds timeout = std::chrono::seconds(5)) {
    std::unique_lock lock(mu_);
    if (!cv_.wait_for(lock, timeout, [&] { return cuts_.count(grant) > 0; })) return std::nullopt;
    return cuts_.at(grant);
  }
  std::vector<HandOff> handoffs() {
    std::lock_guard lock(mu_);
    return handoffs_;
  }
  std::vector<Cut> cuts() {
    std::lock_guard lock(mu_);
    return cut_list_;
  }
  std::vector<std::vector<std::string>> deadlocks() {
    std::lock_guard lock(mu_);
    return deadlocks_;
  }
  void Deadlock(const std::vector<std::string>& cycle) {
    std::lock_guard lock(mu_);
    deadlocks_.push_back(cycle);
    cv_.notify_all();
  }
  // The writer reports a new cycle after it answered the call that closed
  // it, and reads no longer wait behind the writer: wait for the report.
  bool WaitDeadlocks(std::size_t n, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mu_);
    return cv_.wait_for(lock, timeout, [&] { return deadlocks_.size() >= n; });
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  std::map<RequestId, Grant> grants_;
  std::vector<std::vector<std::string>> deadlocks_;
  std::map<GrantId, std::set<VertexId>> handed_;
  std::vector<HandOff> handoffs_;
  std::map<GrantId, Cut> cuts_;
  std::vector<Cut> cut_list_;
};

// SQLite under the ledger, counting the whole-table scan steps its writes
// made (SqliteStore::FullScanSteps), read on the writer thread after each
// commit so the test thread reads an atomic.
class ScanCountingStore final : public Store {
 public:
  ScanCountingStore(std::unique_ptr<SqliteStore> inner, std::atomic<int>& steps)
      : inner_(std::move(inner)), steps_(steps), before_(steps.load()) {}
  Result<LedgerImage> Load() override { return inner_->Load(); }
  Status Commit(std::span<const Change> changes) override {
    Status s = inner_->Commit(changes);
    steps_ = before_ + inner_->FullScanSteps();
    return s;
  }

 private:
  std::unique_ptr<SqliteStore> inner_;
  std::atomic<int>& steps_;
  const int before_;  // earlier stores' steps, before a Reopen
};

class LedgerFixture {
 public:
  // `db_spec`: the store to run on; empty: a SQLite file in a temp dir.
  // `pipelining`: the lot's policy.pipelining (rules.h F1-F5).
  explicit LedgerFixture(const std::string& lot_name = "seed-16", std::size_t max_group = 64,
                         std::string db_spec = "", bool pipelining = true)
      : lot_(WithPipelining(LoadBundledLot(lot_name), pipelining)), max_group_(max_group),
        spec_(db_spec.empty() ? db_path() : std::move(db_spec)) {
    Reopen();
  }

  // Closes the ledger and opens it again on the same database.
  void Reopen() {
    ledger_.reset();
    auto store = OpenStore(spec_);
    ASSERT_TRUE(store.ok()) << store.status().ToString();
    if (auto* sqlite = dynamic_cast<SqliteStore*>(store->get())) {
      (void)store->release();
      store = std::unique_ptr<Store>(std::make_unique<ScanCountingStore>(
          std::unique_ptr<SqliteStore>(sqlite), full_scan_steps_));
    }
    LedgerOptions options;
    options.max_group = max_group_;
    options.listener.on_granted = [this](RequestId id, const Grant& g) { heard_.Post(id, g); };
    options.listener.on_deadlock = [this](const auto& cycle) { heard_.Deadlock(cycle); };
    options.listener.on_handoff = [this](const HandOff& h) { heard_.HandedOver(h); };
    options.listener.on_cut = [this](const Cut& c) { heard_.WasCut(c); };
    auto opened = Ledger::Open(lot_, std::move(store).value(), std::move(options));
    ASSERT_TRUE(opened.ok()) << opened.status().ToString();
    ledger_ = std::move(opened).value();
  }

  void Close() { ledger_.reset(); }

  // Hash chain, replay from empty and the holds table must all agree.
  void ExpectAuditConsistent() {
    auto source = OpenAuditSource(spec_);
    ASSERT_TRUE(source.ok()) << source.status().ToString();
    auto verdict = VerifyAudit(**source);
    ASSERT_TRUE(verdict.ok()) << verdict.status().ToString();
    EXPECT_FALSE(verdict->chain_break) << *verdict->chain_break;
    for (const auto& v : verdict->violations) ADD_FAILURE() << v.what;
    for (const auto& d : verdict->holds_mismatch) ADD_FAILURE() << d;
  }

  std::string db_path() const { return dir_.File("ledger.db"); }
  // Whole-table scan steps of the SQLite store's writes so far (0 on PostgreSQL).
  int full_scan_steps() const { return full_scan_steps_.load(); }
  Ledger& ledger() { return *ledger_; }
  const Lot& lot() const { return lot_; }
  Announcements& heard() { return heard_; }

 private:
  TempDir dir_;
  Lot lot_;
  std::size_t max_group_;
  std::string spec_;
  Announcements heard_;
  std::atomic<int> full_scan_steps_{0};
  std::unique_ptr<Ledger> ledger_;
};

}  // namespace valet::testing

#endif  // VALET_TESTS_SERVER_LEDGER_LEDGER_FIXTURE_H_
