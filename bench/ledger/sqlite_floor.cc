#include "bench/ledger/sqlite_floor.h"

#include <sqlite3.h>

#include <stdexcept>

namespace valet::bench {
namespace {

void Check(sqlite3* db, int rc, const char* what) {
  if (rc != SQLITE_OK && rc != SQLITE_DONE && rc != SQLITE_ROW) {
    throw std::runtime_error(std::string("sqlite floor: ") + what + ": " + sqlite3_errmsg(db));
  }
}

void Exec(sqlite3* db, const char* sql) { Check(db, sqlite3_exec(db, sql, nullptr, nullptr, nullptr), sql); }

struct Stmt {
  Stmt(sqlite3* connection, const char* sql) : db_(connection) {
    Check(db_, sqlite3_prepare_v2(db_, sql, -1, &s_, nullptr), sql);
  }
  ~Stmt() { sqlite3_finalize(s_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  void Run() {
    Check(db_, sqlite3_step(s_), "step");
    sqlite3_reset(s_);
  }

 private:
  sqlite3* db_;
  sqlite3_stmt* s_ = nullptr;
};

}  // namespace

FloorResult MeasureSqliteFloor(const std::string& db_path, std::chrono::duration<double> run_for,
                               bool full_sync) {
  sqlite3* db = nullptr;
  if (sqlite3_open(db_path.c_str(), &db) != SQLITE_OK) {
    const std::string why = db ? sqlite3_errmsg(db) : "out of memory";
    sqlite3_close(db);
    throw std::runtime_error("sqlite floor: open " + db_path + ": " + why);
  }
  FloorResult out;
  try {
    Exec(db, "PRAGMA journal_mode=WAL");
    Exec(db, full_sync ? "PRAGMA synchronous=FULL" : "PRAGMA synchronous=NORMAL");
    // A row about the size of an audit row, so the page writes are comparable.
    Exec(db, "CREATE TABLE IF NOT EXISTS floor(id INTEGER PRIMARY KEY, at INTEGER, detail TEXT)");
    Stmt begin(db, "BEGIN IMMEDIATE");
    Stmt insert(db, "INSERT INTO floor(at, detail) VALUES (strftime('%s','now'), "
                    "'path=1,2,3,4,5,6,7,8,9,10 car=car-1 kind=grant hash=0123456789abcdef')");
    Stmt commit(db, "COMMIT");
    LatencySamples samples;
    const auto start = Clock::now();
    const auto until = start + std::chrono::duration_cast<Clock::duration>(run_for);
    std::size_t n = 0;
    Clock::time_point now = start;
    while (now < until) {
      begin.Run();
      insert.Run();
      commit.Run();
      const auto after = Clock::now();
      samples.Add(after - now);
      now = after;
      ++n;
    }
    out.commits_per_s = static_cast<double>(n) / Seconds(now - start);
    out.commit = samples.Summarize();
  } catch (...) {
    sqlite3_close(db);
    throw;
  }
  sqlite3_close(db);
  return out;
}

}  // namespace valet::bench
