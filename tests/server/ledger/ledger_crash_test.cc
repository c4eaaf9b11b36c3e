// Invariants 2 and 7 under kill -9: a child process hammers the ledger and
// prints each grant once acknowledged; we SIGKILL it at random moments, 50
// times, on the same database. After every kill the database must open,
// pass PRAGMA integrity_check, replay from its audit log to exactly its
// holds table with an intact hash chain, and contain every printed grant.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <random>
#include <set>
#include <thread>

#include "server/audit/audit_replay.h"
#include "server/store/sqlite_store.h"
#include "tests/support/temp_dir.h"

extern char** environ;

namespace valet {
namespace {

constexpr int kKills = 50;

// Runs the child until it has printed `grants` new grant lines, then kills it.
// Returns the grant ids it printed.
std::set<GrantId> RunAndKill(const std::string& db, int seed, int grants, int extra_us) {
  int out[2];
  EXPECT_EQ(pipe(out), 0);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, out[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&actions, out[0]);
  const std::string seed_text = std::to_string(seed);
  char* argv[] = {const_cast<char*>(LEDGER_CRASH_CHILD), const_cast<char*>(db.c_str()),
                  const_cast<char*>(seed_text.c_str()), nullptr};
  pid_t pid = 0;
  EXPECT_EQ(posix_spawn(&pid, LEDGER_CRASH_CHILD, &actions, nullptr, argv, environ), 0);
  posix_spawn_file_actions_destroy(&actions);
  close(out[1]);

  std::set<GrantId> printed;
  std::string buffer;
  char chunk[4096];
  int seen = 0;
  while (seen < grants) {
    const ssize_t n = read(out[0], chunk, sizeof chunk);
    if (n <= 0) break;  // the child died on its own: reported below
    buffer.append(chunk, static_cast<std::size_t>(n));
    std::size_t nl;
    while ((nl = buffer.find('\n')) != std::string::npos) {
      const std::string line = buffer.substr(0, nl);
      buffer.erase(0, nl + 1);
      if (line.rfind("grant ", 0) == 0) {
        printed.insert(std::stoll(line.substr(6)));
        ++seen;
      } else {
        ADD_FAILURE() << "child: " << line;
      }
    }
  }
  // A random extra moment so kills land anywhere in a commit, not only just
  // after an acknowledgement.
  std::this_thread::sleep_for(std::chrono::microseconds(extra_us));
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)
      << "child ended by itself, status " << status;
  // Lines written before the kill are still in the pipe: they were acknowledged too.
  while (true) {
    const ssize_t n = read(out[0], chunk, sizeof chunk);
    if (n <= 0) break;
    buffer.append(chunk, static_cast<std::size_t>(n));
  }
  std::size_t nl;
  while ((nl = buffer.find('\n')) != std::string::npos) {
    const std::string line = buffer.substr(0, nl);
    buffer.erase(0, nl + 1);
    if (line.rfind("grant ", 0) == 0) printed.insert(std::stoll(line.substr(6)));
  }
  close(out[0]);
  return printed;
}

// Shows the end of the log, and the rows before each of `around` (the rows
// a violation was found at), so a model/ledger disagreement can be traced.
void PrintAuditTail(const std::string& db, const std::vector<AuditSeq>& around = {}) {
  auto source = SqliteAuditSource::Open(db);
  std::vector<AuditRecord> rows;
  if (source.ok()) {
    (void)(*source)->ReadAudit(AuditQuery{}, [&](const AuditRecord& r) {
      rows.push_back(r);
      return true;
    });
  }
  auto print = [&](std::size_t from, std::size_t to) {
    for (std::size_t i = from; i < std::min(to, rows.size()); ++i) {
      const AuditRecord& r = rows[i];
      std::cout << r.seq << " " << r.kind << " " << r.car_id.value_or("-") << " v="
                << (r.vertex_id ? std::to_string(*r.vertex_id) : "-") << " g="
                << (r.grant_id ? std::to_string(*r.grant_id) : "-") << " r="
                << (r.request_id ? std::to_string(*r.request_id) : "-") << " " << r.detail
                << "\n";
    }
  };
  for (AuditSeq seq : around) {  // seq n is rows[n - 1]
    const auto at = static_cast<std::size_t>(seq);
    std::cout << "--- before audit row " << seq << ":\n";
    print(at > 80 ? at - 80 : 0, at);
  }
  std::cout << "--- the end of the log:\n";
  print(rows.size() > 60 ? rows.size() - 60 : 0, rows.size());
}

TEST(LedgerCrashTest, KillNineAtRandomMomentsLosesNoAcknowledgedGrant) {
  testing::TempDir dir;
  const std::string db = dir.File("crash.db");
  std::mt19937 rng(2026);
  std::set<GrantId> acknowledged;
  for (int kill_no = 0; kill_no < kKills; ++kill_no) {
    const int grants = std::uniform_int_distribution<int>(1, 25)(rng);
    const int extra_us = std::uniform_int_distribution<int>(0, 5000)(rng);
    auto printed = RunAndKill(db, kill_no, grants, extra_us);
    if (::testing::Test::HasFailure()) {
      PrintAuditTail(db);
      FAIL() << "after kill " << kill_no;
    }
    acknowledged.insert(printed.begin(), printed.end());

    auto store = SqliteStore::Open(db);
    ASSERT_TRUE(store.ok()) << store.status().ToString();
    auto integrity = (*store)->IntegrityCheck();
    ASSERT_TRUE(integrity.ok());
    ASSERT_EQ(*integrity, "ok") << "after kill " << kill_no;
    store->reset();

    auto source = SqliteAuditSource::Open(db);
    ASSERT_TRUE(source.ok());
    auto verdict = VerifyAudit(**source);
    ASSERT_TRUE(verdict.ok()) << verdict.status().ToString();
    ASSERT_FALSE(verdict->chain_break) << *verdict->chain_break;
    std::vector<AuditSeq> violated;
    for (const auto& v : verdict->violations) {
      ADD_FAILURE() << v.what;
      violated.push_back(v.seq);
    }
    for (const auto& d : verdict->holds_mismatch) ADD_FAILURE() << d;

    std::set<GrantId> committed;
    ASSERT_TRUE((*source)
                    ->ReadAudit(AuditQuery{.car_id = std::nullopt,
                                           .vertex_id = std::nullopt,
                                           .kind = AuditKind::kGrant,
                                           .since_ms = std::nullopt,
                                           .until_ms = std::nullopt,
                                           .after_seq = 0,
                                           .limit = 0},
                                [&](const AuditRecord& r) {
                                  committed.insert(*r.grant_id);
                                  return true;
                                })
                    .ok());
    for (GrantId g : acknowledged) {
      ASSERT_TRUE(committed.count(g)) << "grant " << g << " was acknowledged but is lost";
    }
    if (::testing::Test::HasFailure()) {
      PrintAuditTail(db, violated);
      FAIL() << "after kill " << kill_no;
    }
  }
  std::cout << "[ crash ] " << kKills << " kills, " << acknowledged.size()
            << " acknowledged grants, all present\n";
}

}  // namespace
}  // namespace valet
