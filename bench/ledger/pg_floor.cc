#include "bench/ledger/pg_floor.h"

#include <unistd.h>

#include <stdexcept>

#include "bench/support/latency.h"
#include "server/store/pg_conn.h"

namespace valet::bench {
namespace {

pg::Connection Connect(const std::string& uri) {
  auto db = pg::Connection::Open(uri);
  if (!db.ok()) throw std::runtime_error("postgresql floor: " + db.status().ToString());
  return std::move(db).value();
}

void Check(const Status& s, const char* what) {
  if (!s.ok()) throw std::runtime_error(std::string("postgresql floor: ") + what + ": " + s.ToString());
}

// `uri` with its database replaced (libpq: a later dbname wins).
std::string WithDatabase(const std::string& uri, const std::string& name) {
  return uri + (uri.find('?') == std::string::npos ? "?" : "&") + "dbname=" + name;
}

}  // namespace

FloorResult MeasurePgFloor(const std::string& uri, std::chrono::duration<double> run_for) {
  pg::Connection db = Connect(uri);
  Check(db.Exec("SET synchronous_commit = on"), "SET");
  // A row about the size of an audit row, as in the SQLite floor.
  Check(db.Exec("CREATE TABLE IF NOT EXISTS floor(id BIGSERIAL PRIMARY KEY, at BIGINT, detail TEXT)"),
        "CREATE TABLE");
  Check(db.Prepare("insert",
                   "INSERT INTO floor(at, detail) VALUES (extract(epoch from now())::bigint, "
                   "'path=1,2,3,4,5,6,7,8,9,10 car=car-1 kind=grant hash=0123456789abcdef')"),
        "PREPARE");
  LatencySamples samples;
  const auto start = Clock::now();
  const auto until = start + std::chrono::duration_cast<Clock::duration>(run_for);
  std::size_t n = 0;
  Clock::time_point now = start;
  while (now < until) {
    Check(db.Exec("BEGIN"), "BEGIN");
    auto inserted = db.Run("insert", {});
    Check(inserted.ok() ? Status::Ok() : inserted.status(), "INSERT");
    Check(db.Exec("COMMIT"), "COMMIT");
    const auto after = Clock::now();
    samples.Add(after - now);
    now = after;
    ++n;
  }
  FloorResult out;
  out.commits_per_s =
      static_cast<double>(n) / std::chrono::duration<double>(now - start).count();
  out.commit = samples.Summarize();
  return out;
}

std::string PgScratch::Fresh() {
  pg::Connection admin = Connect(uri_);
  // An identifier of ours, not a value: CREATE DATABASE takes no parameters.
  const std::string name = "valet_bench_" + std::to_string(getpid()) + "_" +
                           std::to_string(made_.size() + 1);
  Check(admin.Exec("CREATE DATABASE " + name), "CREATE DATABASE");
  made_.push_back(name);
  return WithDatabase(uri_, name);
}

PgScratch::~PgScratch() {
  if (made_.empty()) return;
  auto admin = pg::Connection::Open(uri_);
  if (!admin.ok()) return;
  for (const std::string& name : made_) (void)admin->Exec("DROP DATABASE IF EXISTS " + name + " WITH (FORCE)");
}

}  // namespace valet::bench
