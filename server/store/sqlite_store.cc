#include "server/store/sqlite_store.h"

#include <algorithm>
#include <string>
#include <utility>

namespace valet {
namespace {

std::optional<std::int64_t> OptionalInt(const std::optional<std::int32_t>& v) {
  if (!v) return std::nullopt;
  return *v;
}

Status BadColumn(std::string_view table, std::string_view column, std::string_view value) {
  return Status::DataLoss("table " + std::string(table) + " has an unreadable " +
                          std::string(column) + " '" + std::string(value) + "'");
}

Result<HoldRecord> ReadHoldRow(const sqlite::Statement& s) {
  HoldRecord h;
  h.vertex_id = static_cast<VertexId>(s.ColumnInt(0));
  h.holder = s.ColumnText(1);
  const std::string kind = s.ColumnText(2);
  auto parsed = ParseHoldKind(kind);
  if (!parsed) return BadColumn("holds", "kind", kind);
  h.kind = *parsed;
  h.grant_id = s.ColumnOptionalInt(3);
  h.since_seq = s.ColumnInt(4);
  return h;
}

// Columns: kAuditColumns.
Result<AuditRecord> ReadAuditRow(const sqlite::Statement& s) {
  AuditRecord a;
  a.seq = s.ColumnInt(0);
  a.at_ms = s.ColumnInt(1);
  const std::string kind = s.ColumnText(2);
  auto parsed = ParseAuditKind(kind);
  const std::string row = "audit row " + std::to_string(a.seq);
  if (!parsed) return BadColumn("audit", "kind", kind).WithContext(row);
  a.kind = *parsed;
  if (!s.ColumnIsNull(3)) a.car_id = s.ColumnText(3);
  if (auto v = s.ColumnOptionalInt(4)) a.vertex_id = static_cast<VertexId>(*v);
  a.grant_id = s.ColumnOptionalInt(5);
  a.request_id = s.ColumnOptionalInt(6);
  a.detail = s.ColumnText(7);
  a.prev_hash = s.ColumnText(8);
  a.hash = s.ColumnText(9);
  if (!s.ColumnIsNull(10)) {
    const std::string path = s.ColumnText(10);
    auto vertices = ParsePath(path);
    if (!vertices || vertices->empty()) return BadColumn("audit", "path", path).WithContext(row);
    a.path = std::move(*vertices);
  }
  return a;
}

constexpr std::string_view kAuditColumns =
    "SELECT seq, at_ms, kind, car_id, vertex_id, grant_id, request_id, detail, prev_hash, hash, "
    "path FROM audit ";

// The row's bucket in audit_by_car_bucket and audit_by_vertex_bucket, as
// migrations/0007_audit_bucket_indexes.sql defines them: seq >> 8.
constexpr int kBucketShift = 8;

constexpr std::string_view kSelectHolds =
    "SELECT vertex_id, holder, kind, grant_id, since_seq FROM holds ORDER BY vertex_id";

}  // namespace

struct SqliteStore::Statements {
  sqlite::Statement begin, commit, rollback;
  sqlite::Statement put_car, put_grant, put_request;
  sqlite::Statement insert_hold, update_hold, erase_hold;
  sqlite::Statement insert_audit;
  sqlite::Statement put_mission, erase_mission, put_pickup, erase_pickup, set_last_pickup;
};

Result<std::unique_ptr<SqliteStore>> SqliteStore::Open(const std::string& path,
                                                        const SqliteOptions& options,
                                                        std::span<const Migration> migrations) {
  VALET_ASSIGN_OR_RETURN(
      auto db, sqlite::Db::Open(path, options.busy_timeout_ms, /*read_only=*/false, options.vfs));
  // journal_mode=WAL persists in the file; the others are per connection.
  VALET_ASSIGN_OR_RETURN(auto mode, db.Prepare("PRAGMA journal_mode=WAL"));
  auto mode_row = mode.Step();
  if (!mode_row.ok()) return mode_row.status().WithContext(path);
  if (!*mode_row || mode.ColumnText(0) != "wal") {
    return Status::Unavailable(path + ": cannot switch the database to WAL mode");
  }
  mode = sqlite::Statement();  // finalize before the migrations run
  VALET_RETURN_IF_ERROR(db.Exec(options.synchronous == SqliteOptions::Sync::kFull
                                    ? "PRAGMA synchronous=FULL"
                                    : "PRAGMA synchronous=NORMAL"));
  VALET_RETURN_IF_ERROR(db.Exec("PRAGMA foreign_keys=ON"));
  VALET_RETURN_IF_ERROR(Migrate(db, migrations));

  auto stmts = std::make_unique<Statements>();
  struct Spec {
    sqlite::Statement* target;
    std::string_view sql;
  };
  // Upserts, not INSERT OR REPLACE: a replace deletes the old row first,
  // and with foreign keys on, deleting a parent row (a car, a grant) makes
  // SQLite scan every child table without an index on the key for rows
  // that pointed at it, so each put cost a pass over all grants ever made.
  // An update in place of non-key columns checks nothing.
  const Spec specs[] = {
      {&stmts->begin, "BEGIN IMMEDIATE"},
      {&stmts->commit, "COMMIT"},
      {&stmts->rollback, "ROLLBACK"},
      {&stmts->put_car,
       "INSERT INTO cars(car_id, epoch, lost, active, robot_id, in_doubt) "
       "VALUES (?1, ?2, ?3, ?4, ?5, ?6) ON CONFLICT (car_id) DO UPDATE SET "
       "epoch = excluded.epoch, lost = excluded.lost, active = excluded.active, "
       "robot_id = excluded.robot_id, in_doubt = excluded.in_doubt"},
      {&stmts->put_grant,
       "INSERT INTO grants(grant_id, car_id, epoch, path, state, granted_seq, request_id) "
       "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7) ON CONFLICT (grant_id) DO UPDATE SET "
       "car_id = excluded.car_id, epoch = excluded.epoch, path = excluded.path, "
       "state = excluded.state, granted_seq = excluded.granted_seq, "
       "request_id = excluded.request_id"},
      {&stmts->put_request,
       "INSERT INTO requests(request_id, car_id, path, state, grant_id, requested_seq) "
       "VALUES (?1, ?2, ?3, ?4, ?5, ?6) ON CONFLICT (request_id) DO UPDATE SET "
       "car_id = excluded.car_id, path = excluded.path, state = excluded.state, "
       "grant_id = excluded.grant_id, requested_seq = excluded.requested_seq"},
      {&stmts->insert_hold,
       "INSERT INTO holds(vertex_id, holder, kind, grant_id, since_seq) VALUES (?1, ?2, ?3, ?4, "
       "?5)"},
      {&stmts->update_hold,
       "UPDATE holds SET kind = ?3, grant_id = ?4, since_seq = ?5 WHERE vertex_id = ?1 AND holder "
       "= ?2"},
      {&stmts->erase_hold, "DELETE FROM holds WHERE vertex_id = ?1 AND holder = ?2"},
      {&stmts->insert_audit,
       "INSERT INTO audit(seq, at_ms, kind, car_id, vertex_id, grant_id, request_id, detail, "
       "prev_hash, hash, path) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)"},
      {&stmts->put_mission,
       "INSERT INTO missions(car_id, phase, target, pickup_id, pickup_car, since_seq) "
       "VALUES (?1, ?2, ?3, ?4, ?5, ?6) ON CONFLICT (car_id) DO UPDATE SET "
       "phase = excluded.phase, target = excluded.target, pickup_id = excluded.pickup_id, "
       "pickup_car = excluded.pickup_car, since_seq = excluded.since_seq"},
      {&stmts->erase_mission, "DELETE FROM missions WHERE car_id = ?1"},
      {&stmts->put_pickup,
       "INSERT INTO pickup_queue(pickup_id, car_id) VALUES (?1, ?2) "
       "ON CONFLICT (pickup_id) DO UPDATE SET car_id = excluded.car_id"},
      {&stmts->erase_pickup, "DELETE FROM pickup_queue WHERE pickup_id = ?1"},
      {&stmts->set_last_pickup, "UPDATE manager_counters SET last_pickup_id = ?1 WHERE id = 1"},
  };
  for (const Spec& spec : specs) {
    auto stmt = db.Prepare(spec.sql);
    if (!stmt.ok()) return stmt.status().WithContext(path);
    *spec.target = std::move(stmt).value();
  }
  std::unique_ptr<WalCheckpointer> checkpointer;
  if (options.checkpoint == SqliteOptions::Checkpoint::kBackground) {
    auto started = WalCheckpointer::Start(db, path, options.vfs);
    if (!started.ok()) return started.status().WithContext(path);
    checkpointer = std::move(started).value();
  }
  return std::unique_ptr<SqliteStore>(
      new SqliteStore(std::move(db), std::move(stmts), std::move(checkpointer)));
}

SqliteStore::SqliteStore(sqlite::Db db, std::unique_ptr<Statements> statements,
                         std::unique_ptr<WalCheckpointer> checkpointer)
    : db_(std::move(db)), stmts_(std::move(statements)), checkpointer_(std::move(checkpointer)) {}

// Statements must be finalized, and the checkpointer's connection closed,
// before the writer's connection closes (the last one to close checkpoints
// the whole WAL and removes it).
SqliteStore::~SqliteStore() {
  checkpointer_.reset();
  stmts_.reset();
}

Result<LedgerImage> SqliteStore::Load() {
  LedgerImage image;
  {
    VALET_ASSIGN_OR_RETURN(
        auto s,
        db_.Prepare(
            "SELECT car_id, epoch, lost, active, robot_id, in_doubt FROM cars ORDER BY car_id"));
    while (true) {
      VALET_ASSIGN_OR_RETURN(auto row, s.Step());
      if (!row) break;
      CarRecord car{.car_id = s.ColumnText(0), .epoch = s.ColumnInt(1),
                    .lost = s.ColumnInt(2) != 0, .active = s.ColumnInt(3) != 0,
                    .robot_id = std::nullopt, .in_doubt = s.ColumnInt(5) != 0};
      if (!s.ColumnIsNull(4)) car.robot_id = static_cast<RobotId>(s.ColumnInt(4));
      image.cars.push_back(std::move(car));
    }
  }
  {
    VALET_ASSIGN_OR_RETURN(
        auto s,
        db_.Prepare(
            "SELECT grant_id, car_id, epoch, path, state, granted_seq, request_id FROM grants "
            "WHERE state = 'active' ORDER BY grant_id"));
    while (true) {
      VALET_ASSIGN_OR_RETURN(auto row, s.Step());
      if (!row) break;
      GrantRecord g{.grant_id = s.ColumnInt(0), .car_id = s.ColumnText(1),
                    .epoch = s.ColumnInt(2), .path = {}, .state = GrantState::kActive,
                    .granted_seq = s.ColumnInt(5), .request_id = std::nullopt};
      if (!s.ColumnIsNull(6)) g.request_id = s.ColumnInt(6);
      const std::string path = s.ColumnText(3);
      auto parsed = ParsePath(path);
      if (!parsed) return BadColumn("grants", "path", path);
      g.path = std::move(*parsed);
      image.active_grants.push_back(std::move(g));
    }
  }
  {
    VALET_ASSIGN_OR_RETURN(auto s, db_.Prepare(kSelectHolds));
    while (true) {
      VALET_ASSIGN_OR_RETURN(auto row, s.Step());
      if (!row) break;
      VALET_ASSIGN_OR_RETURN(auto hold, ReadHoldRow(s));
      image.holds.push_back(std::move(hold));
    }
  }
  {
    VALET_ASSIGN_OR_RETURN(
        auto s,
        db_.Prepare("SELECT request_id, car_id, path, grant_id, requested_seq FROM requests "
                    "WHERE state = 'waiting' ORDER BY request_id"));
    while (true) {
      VALET_ASSIGN_OR_RETURN(auto row, s.Step());
      if (!row) break;
      RequestRecord r{.request_id = s.ColumnInt(0), .car_id = s.ColumnText(1), .path = {},
                      .state = RequestState::kWaiting, .grant_id = s.ColumnOptionalInt(3),
                      .requested_seq = s.ColumnInt(4)};
      const std::string path = s.ColumnText(2);
      auto parsed = ParsePath(path);
      if (!parsed) return BadColumn("requests", "path", path);
      r.path = std::move(*parsed);
      image.waiting_requests.push_back(std::move(r));
    }
  }
  {
    VALET_ASSIGN_OR_RETURN(
        auto s, db_.Prepare("SELECT (SELECT IFNULL(MAX(grant_id), 0) FROM grants), "
                            // Requests granted or denied at once live only in the audit log, so
                            // the next request id must come from there too, or ids would repeat.
                            "(SELECT MAX(IFNULL((SELECT MAX(request_id) FROM requests), 0), "
                            "            IFNULL((SELECT MAX(request_id) FROM audit), 0)))"));
    VALET_RETURN_IF_ERROR(s.Step().status());
    image.max_grant_id = s.ColumnInt(0);
    image.max_request_id = s.ColumnInt(1);
  }
  VALET_RETURN_IF_ERROR(LoadManager(image.manager));
  {
    VALET_ASSIGN_OR_RETURN(auto s,
                           db_.Prepare(std::string(kAuditColumns) + "ORDER BY seq DESC LIMIT 1"));
    VALET_ASSIGN_OR_RETURN(auto row, s.Step());
    if (row) {
      VALET_ASSIGN_OR_RETURN(image.last_audit, ReadAuditRow(s));
    }
  }
  return image;
}

Status SqliteStore::LoadManager(ManagerImage& image) {
  {
    VALET_ASSIGN_OR_RETURN(
        auto s,
        db_.Prepare("SELECT car_id, phase, target, pickup_id, pickup_car, since_seq FROM missions "
                    "ORDER BY since_seq, car_id"));
    while (true) {
      VALET_ASSIGN_OR_RETURN(auto row, s.Step());
      if (!row) break;
      MissionRecord m{.car_id = s.ColumnText(0), .phase = s.ColumnText(1), .target = {},
                      .pickup_id = s.ColumnOptionalInt(3), .pickup_car = {},
                      .since_seq = s.ColumnInt(5)};
      if (auto t = s.ColumnOptionalInt(2)) m.target = static_cast<VertexId>(*t);
      if (!s.ColumnIsNull(4)) m.pickup_car = s.ColumnText(4);
      image.missions.push_back(std::move(m));
    }
  }
  {
    VALET_ASSIGN_OR_RETURN(
        auto s, db_.Prepare("SELECT pickup_id, car_id FROM pickup_queue ORDER BY pickup_id"));
    while (true) {
      VALET_ASSIGN_OR_RETURN(auto row, s.Step());
      if (!row) break;
      PickupRecord p{.pickup_id = s.ColumnInt(0), .car_id = {}};
      if (!s.ColumnIsNull(1)) p.car_id = s.ColumnText(1);
      image.pickups.push_back(std::move(p));
    }
  }
  VALET_ASSIGN_OR_RETURN(auto s,
                         db_.Prepare("SELECT last_pickup_id FROM manager_counters WHERE id = 1"));
  VALET_ASSIGN_OR_RETURN(auto row, s.Step());
  if (row) image.last_pickup_id = s.ColumnInt(0);
  return Status::Ok();
}

Status SqliteStore::ApplyManager(const ManagerChange& change) {
  Statements& s = *stmts_;
  for (const std::string& car : change.erase_missions) {
    VALET_RETURN_IF_ERROR(s.erase_mission.Bind(1, car).Run());
  }
  for (const MissionRecord& m : change.put_missions) {
    s.put_mission.Bind(1, m.car_id).Bind(2, m.phase).Bind(3, OptionalInt(m.target))
        .Bind(4, m.pickup_id).Bind(6, m.since_seq);
    if (m.pickup_car) s.put_mission.Bind(5, std::string_view(*m.pickup_car)); else s.put_mission.BindNull(5);
    VALET_RETURN_IF_ERROR(s.put_mission.Run().WithContext("mission of " + m.car_id));
  }
  for (const std::int64_t id : change.erase_pickups) {
    VALET_RETURN_IF_ERROR(s.erase_pickup.Bind(1, id).Run());
  }
  for (const PickupRecord& p : change.put_pickups) {
    s.put_pickup.Bind(1, p.pickup_id);
    if (p.car_id) s.put_pickup.Bind(2, std::string_view(*p.car_id)); else s.put_pickup.BindNull(2);
    VALET_RETURN_IF_ERROR(s.put_pickup.Run());
  }
  if (change.last_pickup_id) {
    VALET_RETURN_IF_ERROR(s.set_last_pickup.Bind(1, *change.last_pickup_id).Run());
  }
  return Status::Ok();
}

Status SqliteStore::ApplyOne(const Change& change) {
  Statements& s = *stmts_;
  for (const CarRecord& c : change.put_cars) {
    const std::optional<std::int64_t> robot =
        c.robot_id ? std::optional<std::int64_t>(*c.robot_id) : std::nullopt;
    VALET_RETURN_IF_ERROR(s.put_car.Bind(1, c.car_id).Bind(2, c.epoch)
                              .Bind(3, std::int64_t{c.lost}).Bind(4, std::int64_t{c.active})
                              .Bind(5, robot).Bind(6, std::int64_t{c.in_doubt}).Run());
  }
  for (const GrantRecord& g : change.put_grants) {
    VALET_RETURN_IF_ERROR(s.put_grant.Bind(1, g.grant_id).Bind(2, g.car_id).Bind(3, g.epoch)
                              .Bind(4, FormatPath(g.path)).Bind(5, GrantStateName(g.state))
                              .Bind(6, g.granted_seq).Bind(7, g.request_id).Run());
  }
  for (const RequestRecord& r : change.put_requests) {
    VALET_RETURN_IF_ERROR(s.put_request.Bind(1, r.request_id).Bind(2, r.car_id)
                              .Bind(3, FormatPath(r.path)).Bind(4, RequestStateName(r.state))
                              .Bind(5, r.grant_id).Bind(6, r.requested_seq).Run());
  }
  // Erase before insert: a hold handed from one car to another in the same
  // change (force-release then grant) must not collide with itself.
  for (const HoldRecord& h : change.erase_holds) {
    VALET_RETURN_IF_ERROR(s.erase_hold.Bind(1, std::int64_t{h.vertex_id}).Bind(2, h.holder).Run());
    if (s.erase_hold.Changes() != 1) {
      return Status::Internal("release of vertex " + std::to_string(h.vertex_id) +
                              " expected it held by " + h.holder + ", and it was not");
    }
  }
  for (const HoldRecord& h : change.update_holds) {
    VALET_RETURN_IF_ERROR(s.update_hold.Bind(1, std::int64_t{h.vertex_id}).Bind(2, h.holder)
                              .Bind(3, HoldKindName(h.kind)).Bind(4, h.grant_id)
                              .Bind(5, h.since_seq).Run());
    if (s.update_hold.Changes() != 1) {
      return Status::Internal("update of vertex " + std::to_string(h.vertex_id) +
                              " expected it held by " + h.holder + ", and it was not");
    }
  }
  for (const HoldRecord& h : change.insert_holds) {
    Status inserted = s.insert_hold.Bind(1, std::int64_t{h.vertex_id}).Bind(2, h.holder)
                          .Bind(3, HoldKindName(h.kind)).Bind(4, h.grant_id)
                          .Bind(5, h.since_seq).Run();
    if (!inserted.ok()) {
      return inserted.WithContext("hold of vertex " + std::to_string(h.vertex_id) + " for " +
                                  h.holder);
    }
  }
  for (const AuditRecord& a : change.audit) {
    s.insert_audit.Bind(1, a.seq)
        .Bind(2, a.at_ms)
        .Bind(3, AuditKindName(a.kind))
        .Bind(5, OptionalInt(a.vertex_id))
        .Bind(6, a.grant_id)
        .Bind(7, a.request_id)
        .Bind(8, a.detail)
        .Bind(9, a.prev_hash)
        .Bind(10, a.hash);
    if (a.car_id) s.insert_audit.Bind(4, std::string_view(*a.car_id)); else s.insert_audit.BindNull(4);
    if (!a.path.empty())
      s.insert_audit.Bind(11, FormatPath(a.path));
    else
      s.insert_audit.BindNull(11);
    VALET_RETURN_IF_ERROR(s.insert_audit.Run());
  }
  return ApplyManager(change.manager);
}

Status SqliteStore::Commit(std::span<const Change> changes) {
  VALET_RETURN_IF_ERROR(stmts_->begin.Run());
  Status applied = Status::Ok();
  for (const Change& change : changes) {
    applied = ApplyOne(change);
    if (!applied.ok()) break;
  }
  if (applied.ok()) applied = stmts_->commit.Run();
  if (!applied.ok()) {
    (void)stmts_->rollback.Run();
    return applied;
  }
  return Status::Ok();
}

int SqliteStore::FullScanSteps() const {
  const Statements& s = *stmts_;
  int steps = 0;
  for (const sqlite::Statement* stmt :
       {&s.put_car, &s.put_grant, &s.put_request, &s.insert_hold, &s.update_hold, &s.erase_hold,
        &s.insert_audit, &s.put_mission, &s.erase_mission, &s.put_pickup, &s.erase_pickup,
        &s.set_last_pickup}) {
    steps += stmt->FullScanSteps();
  }
  return steps;
}

Result<std::string> SqliteStore::IntegrityCheck() {
  VALET_ASSIGN_OR_RETURN(auto s, db_.Prepare("PRAGMA integrity_check"));
  VALET_ASSIGN_OR_RETURN(auto row, s.Step());
  return row ? s.ColumnText(0) : std::string("no answer");
}

Result<std::unique_ptr<SqliteAuditSource>> SqliteAuditSource::Open(const std::string& path,
                                                                    int busy_timeout_ms) {
  VALET_ASSIGN_OR_RETURN(auto db, sqlite::Db::Open(path, busy_timeout_ms, /*read_only=*/true));
  auto version = db.PragmaInt("user_version");
  if (!version.ok()) return version.status().WithContext(path);
  if (*version < 1) {
    return Status::FailedPrecondition(path + " is not a Valet database (schema version 0)");
  }
  return std::unique_ptr<SqliteAuditSource>(new SqliteAuditSource(std::move(db)));
}

Status SqliteAuditSource::ReadAudit(const AuditQuery& q,
                                    const std::function<bool(const AuditRecord&)>& sink) {
  // The one filter an index answers comes first; the others are written as
  // "?N IS NULL OR column = ?N" so one statement serves every combination.
  // SQLite plans a statement once, before any value is bound, so a term of
  // that form can never use an index: written so alone, every query was a
  // scan of the log from after_seq on.
  const bool by_bucket = q.car_id.has_value() || q.vertex_id.has_value();
  // The expression the two indexes are on, written exactly so: SQLite uses
  // an index on an expression only for the same expression.
  const std::string bucket_of = "seq >> " + std::to_string(kBucketShift);
  std::string sql = std::string(kAuditColumns) + "WHERE ";
  if (q.car_id) {
    sql += bucket_of + " = ?7 AND car_id = ?2 AND ";  // audit_by_car_bucket
  } else if (q.vertex_id) {
    sql += bucket_of + " = ?7 AND vertex_id = ?3 AND ";  // audit_by_vertex_bucket
  } else if (q.kind) {
    sql += "kind = ?4 AND ";  // audit_by_kind
  }
  sql +=
      "seq > ?1 AND (?2 IS NULL OR car_id = ?2) AND (?3 IS NULL OR vertex_id = ?3) "
      "AND (?4 IS NULL OR kind = ?4) AND (?5 IS NULL OR at_ms >= ?5) "
      "AND (?6 IS NULL OR at_ms < ?6) ORDER BY seq";
  if (!by_bucket) sql += " LIMIT ?7";
  VALET_ASSIGN_OR_RETURN(auto s, db_.Prepare(sql));
  auto bind_filters = [&] {
    s.Bind(1, q.after_seq);
    if (q.car_id)
      s.Bind(2, std::string_view(*q.car_id));
    else
      s.BindNull(2);
    if (q.vertex_id)
      s.Bind(3, std::int64_t{*q.vertex_id});
    else
      s.BindNull(3);
    if (q.kind)
      s.Bind(4, AuditKindName(*q.kind));
    else
      s.BindNull(4);
    s.Bind(5, q.since_ms).Bind(6, q.until_ms);
  };
  // Calls the sink for each row `s` steps to; false once the sink or the
  // limit says stop.
  std::size_t sent = 0;
  auto drain = [&]() -> Result<bool> {
    while (true) {
      VALET_ASSIGN_OR_RETURN(auto row, s.Step());
      if (!row) return true;
      VALET_ASSIGN_OR_RETURN(AuditRecord read, ReadAuditRow(s));
      ++sent;
      if (!sink(read) || (q.limit != 0 && sent >= q.limit)) return false;
    }
  };
  struct CountSteps {
    const sqlite::Statement& s;
    std::int64_t& total;
    ~CountSteps() { total += s.VmSteps(); }
  } count{s, steps_};
  if (!by_bucket) {
    bind_filters();
    s.Bind(7, q.limit == 0 ? std::int64_t{-1} : static_cast<std::int64_t>(q.limit));
    return drain().status();
  }
  // One run of the statement per bucket of 256 seqs, in order, from the
  // bucket after after_seq to the newest row's (migration 0007 says why).
  VALET_ASSIGN_OR_RETURN(auto newest, db_.Prepare("SELECT MAX(seq) FROM audit"));
  VALET_ASSIGN_OR_RETURN(auto has_row, newest.Step());
  if (!has_row || newest.ColumnIsNull(0)) return Status::Ok();
  const std::int64_t last_bucket = newest.ColumnInt(0) >> kBucketShift;
  steps_ += newest.VmSteps();
  // Seqs start at 1: a negative after_seq must not mean buckets below 0 to seek.
  const AuditSeq after = std::max<AuditSeq>(q.after_seq, 0);
  for (std::int64_t bucket = (after + 1) >> kBucketShift; bucket <= last_bucket; ++bucket) {
    s.Reset();
    bind_filters();
    s.Bind(7, bucket);
    VALET_ASSIGN_OR_RETURN(bool more, drain());
    if (!more) break;
  }
  return Status::Ok();
}

Result<std::vector<HoldRecord>> SqliteAuditSource::ReadHolds() {
  VALET_ASSIGN_OR_RETURN(auto s, db_.Prepare(kSelectHolds));
  std::vector<HoldRecord> holds;
  while (true) {
    VALET_ASSIGN_OR_RETURN(auto row, s.Step());
    if (!row) return holds;
    VALET_ASSIGN_OR_RETURN(auto hold, ReadHoldRow(s));
    holds.push_back(std::move(hold));
  }
}

Status SqliteAuditSource::ReadConsistently(const std::function<Status()>& reads) {
  VALET_RETURN_IF_ERROR(db_.Exec("BEGIN DEFERRED"));
  Status read = reads();
  // A read transaction has nothing to keep: ROLLBACK ends it either way.
  Status end = db_.Exec("ROLLBACK");
  if (!read.ok()) return read;
  return end;
}

}  // namespace valet
