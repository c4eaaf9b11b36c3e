// A ledger on a lot from lots/, over a SQLite database in a temp dir (or
// the store a --db spec names, e.g. a PostgreSQL URI from
// tests/support/store_backends.h), with the waiting requests it grants
// collected for the test to wait on.
#ifndef VALET_TESTS_SERVER_LEDGER_LEDGER_FIXTURE_H_
#define VALET_TESTS_SERVER_LEDGER_LEDGER_FIXTURE_H_

#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "server/ledger/audit_replay.h"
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

// Grants of waiting requests, announced by the ledger's writer thread.
class GrantBoard {
 public:
  void Post(RequestId id, const Grant& g) {
    std::lock_guard lock(mu_);
    grants_[id] = g;
    cv_.notify_all();
  }
  std::optional<Grant> WaitFor(RequestId id, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mu_);
    if (!cv_.wait_for(lock, timeout, [&] { return grants_.count(id) > 0; })) return std::nullopt;
    return grants_[id];
  }
  std::vector<std::vector<std::string>> deadlocks() {
    std::lock_guard lock(mu_);
    return deadlocks_;
  }
  void Deadlock(const std::vector<std::string>& cycle) {
    std::lock_guard lock(mu_);
    deadlocks_.push_back(cycle);
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  std::map<RequestId, Grant> grants_;
  std::vector<std::vector<std::string>> deadlocks_;
};

class LedgerFixture {
 public:
  // `db_spec`: the store to run on; empty: a SQLite file in a temp dir.
  explicit LedgerFixture(const std::string& lot_name = "seed-16", std::size_t max_group = 64,
                         std::string db_spec = "")
      : lot_(LoadBundledLot(lot_name)), max_group_(max_group),
        spec_(db_spec.empty() ? db_path() : std::move(db_spec)) {
    Reopen();
  }

  // Closes the ledger and opens it again on the same database.
  void Reopen() {
    ledger_.reset();
    auto store = OpenStore(spec_);
    ASSERT_TRUE(store.ok()) << store.status().ToString();
    LedgerOptions options;
    options.max_group = max_group_;
    options.listener.on_granted = [this](RequestId id, const Grant& g) { board_.Post(id, g); };
    options.listener.on_deadlock = [this](const auto& cycle) { board_.Deadlock(cycle); };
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
  Ledger& ledger() { return *ledger_; }
  const Lot& lot() const { return lot_; }
  GrantBoard& board() { return board_; }

 private:
  TempDir dir_;
  Lot lot_;
  std::size_t max_group_;
  std::string spec_;
  GrantBoard board_;
  std::unique_ptr<Ledger> ledger_;
};

}  // namespace valet::testing

#endif  // VALET_TESTS_SERVER_LEDGER_LEDGER_FIXTURE_H_
