#include "server/store/pg_store.h"

#include <algorithm>
#include <utility>

namespace valet {
namespace {

using pg::P;

Status BadColumn(std::string_view table, std::string_view column, std::string_view value) {
  return Status::DataLoss("table " + std::string(table) + " has an unreadable " +
                          std::string(column) + " '" + std::string(value) + "'");
}

std::optional<std::int64_t> Widen(const std::optional<std::int32_t>& v) {
  if (!v) return std::nullopt;
  return *v;
}

constexpr std::string_view kSelectHolds =
    "SELECT vertex_id, holder, kind, grant_id, since_seq FROM holds ORDER BY vertex_id";
constexpr std::string_view kAuditColumns =
    "SELECT seq, at_ms, kind, car_id, vertex_id, grant_id, request_id, detail, prev_hash, hash, "
    "path FROM audit ";

Result<HoldRecord> ReadHold(const pg::Rows& r, int i) {
  HoldRecord h;
  h.vertex_id = static_cast<VertexId>(r.Int(i, 0));
  h.holder = r.Text(i, 1);
  const std::string kind = r.Text(i, 2);
  auto parsed = ParseHoldKind(kind);
  if (!parsed) return BadColumn("holds", "kind", kind);
  h.kind = *parsed;
  h.grant_id = r.OptionalInt(i, 3);
  h.since_seq = r.Int(i, 4);
  return h;
}

Result<std::vector<HoldRecord>> ReadHolds(pg::Connection& db) {
  VALET_ASSIGN_OR_RETURN(auto rows, db.Query(kSelectHolds));
  std::vector<HoldRecord> holds;
  for (int i = 0; i < rows.size(); ++i) {
    VALET_ASSIGN_OR_RETURN(auto h, ReadHold(rows, i));
    holds.push_back(std::move(h));
  }
  return holds;
}

Result<AuditRecord> ReadAuditRow(const pg::Rows& r, int i) {
  AuditRecord a;
  a.seq = r.Int(i, 0);
  a.at_ms = r.Int(i, 1);
  const std::string kind = r.Text(i, 2);
  auto parsed = ParseAuditKind(kind);
  const std::string row = "audit row " + std::to_string(a.seq);
  if (!parsed) return BadColumn("audit", "kind", kind).WithContext(row);
  a.kind = *parsed;
  a.car_id = r.OptionalText(i, 3);
  if (auto v = r.OptionalInt(i, 4)) a.vertex_id = static_cast<VertexId>(*v);
  a.grant_id = r.OptionalInt(i, 5);
  a.request_id = r.OptionalInt(i, 6);
  a.detail = r.Text(i, 7);
  a.prev_hash = r.Text(i, 8);
  a.hash = r.Text(i, 9);
  if (auto path = r.OptionalText(i, 10)) {
    auto vertices = ParsePath(*path);
    if (!vertices || vertices->empty()) return BadColumn("audit", "path", *path).WithContext(row);
    a.path = std::move(*vertices);
  }
  return a;
}

struct Prepared {
  const char* name;
  std::string_view sql;
};

// The write statements, prepared once per session. Upserts are
// INSERT ... ON CONFLICT DO UPDATE (SQLite's INSERT OR REPLACE); holds are
// inserted plainly so the primary key refuses a second holder.
constexpr Prepared kStatements[] = {
    {"fence", "SELECT valet_check_fence($1)"},
    {"put_car",
     "INSERT INTO cars(car_id, epoch, lost, active, robot_id, in_doubt) "
     "VALUES ($1, $2, $3, $4, $5, $6) ON CONFLICT (car_id) DO UPDATE SET "
     "epoch = EXCLUDED.epoch, lost = EXCLUDED.lost, active = EXCLUDED.active, "
     "robot_id = EXCLUDED.robot_id, in_doubt = EXCLUDED.in_doubt"},
    {"put_grant",
     "INSERT INTO grants(grant_id, car_id, epoch, path, state, granted_seq, request_id) "
     "VALUES ($1, $2, $3, $4, $5, $6, $7) ON CONFLICT (grant_id) DO UPDATE SET "
     "car_id = EXCLUDED.car_id, epoch = EXCLUDED.epoch, path = EXCLUDED.path, "
     "state = EXCLUDED.state, granted_seq = EXCLUDED.granted_seq, "
     "request_id = EXCLUDED.request_id"},
    {"put_request",
     "INSERT INTO requests(request_id, car_id, path, state, grant_id, requested_seq) "
     "VALUES ($1, $2, $3, $4, $5, $6) ON CONFLICT (request_id) DO UPDATE SET "
     "car_id = EXCLUDED.car_id, path = EXCLUDED.path, state = EXCLUDED.state, "
     "grant_id = EXCLUDED.grant_id, requested_seq = EXCLUDED.requested_seq"},
    {"insert_hold",
     "INSERT INTO holds(vertex_id, holder, kind, grant_id, since_seq) VALUES ($1, $2, $3, $4, $5)"},
    {"update_hold",
     "UPDATE holds SET kind = $3, grant_id = $4, since_seq = $5 WHERE vertex_id = $1 AND holder = "
     "$2"},
    {"erase_hold", "DELETE FROM holds WHERE vertex_id = $1 AND holder = $2"},
    {"insert_audit",
     "INSERT INTO audit(seq, at_ms, kind, car_id, vertex_id, grant_id, request_id, detail, "
     "prev_hash, hash, path) VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11)"},
    {"put_mission",
     "INSERT INTO missions(car_id, phase, target, pickup_id, pickup_car, since_seq) "
     "VALUES ($1, $2, $3, $4, $5, $6) ON CONFLICT (car_id) DO UPDATE SET "
     "phase = EXCLUDED.phase, target = EXCLUDED.target, pickup_id = EXCLUDED.pickup_id, "
     "pickup_car = EXCLUDED.pickup_car, since_seq = EXCLUDED.since_seq"},
    {"erase_mission", "DELETE FROM missions WHERE car_id = $1"},
    {"put_pickup",
     "INSERT INTO pickup_queue(pickup_id, car_id) VALUES ($1, $2) "
     "ON CONFLICT (pickup_id) DO UPDATE SET car_id = EXCLUDED.car_id"},
    {"erase_pickup", "DELETE FROM pickup_queue WHERE pickup_id = $1"},
    {"set_last_pickup", "UPDATE manager_counters SET last_pickup_id = $1 WHERE id = 1"},
};

// Runs `reads` in one REPEATABLE READ, READ ONLY transaction.
Status InSnapshot(pg::Connection& db, const std::function<Status()>& reads) {
  VALET_RETURN_IF_ERROR(db.Exec("BEGIN ISOLATION LEVEL REPEATABLE READ READ ONLY"));
  Status read = reads();
  // A read transaction has nothing to keep: ROLLBACK ends it either way.
  Status end = db.Exec("ROLLBACK");
  if (!read.ok()) return read;
  return end;
}

}  // namespace

Result<std::unique_ptr<PgStore>> PgStore::Open(const std::string& uri, const PgOptions& options,
                                                std::span<const Migration> migrations) {
  VALET_ASSIGN_OR_RETURN(auto db, pg::Connection::Open(uri));
  VALET_RETURN_IF_ERROR(db.Configure(options.synchronous_commit ? "SET synchronous_commit = on"
                                                                : "SET synchronous_commit = off"));
  // An integer we own, not a value from outside: SET takes no parameters.
  VALET_RETURN_IF_ERROR(
      db.Configure("SET lock_timeout = " + std::to_string(std::max(1, options.lock_timeout_ms))));
  VALET_RETURN_IF_ERROR(MigratePg(db, migrations));
  for (const Prepared& p : kStatements) {
    // The fence function comes with migration 0006_lease; a test's shorter
    // migration list has no such function and never sets a fence.
    if (std::string_view(p.name) == "fence" &&
        std::none_of(migrations.begin(), migrations.end(),
                     [](const Migration& m) { return m.name.ends_with("_lease"); })) {
      continue;
    }
    VALET_RETURN_IF_ERROR(db.Prepare(p.name, p.sql));
  }
  return std::unique_ptr<PgStore>(new PgStore(std::move(db)));
}

Status PgStore::EnsureConnected() {
  if (db_.Alive()) return Status::Ok();
  return db_.Reconnect();
}

Status PgStore::Run(const std::string& name, std::initializer_list<pg::Param> params,
                    std::int64_t* affected) {
  VALET_ASSIGN_OR_RETURN(auto rows,
                         db_.Run(name, std::span<const pg::Param>(params.begin(), params.size())));
  if (affected != nullptr) *affected = rows.Affected();
  return Status::Ok();
}

Result<LedgerImage> PgStore::Load() {
  VALET_RETURN_IF_ERROR(EnsureConnected());
  LedgerImage image;
  VALET_RETURN_IF_ERROR(InSnapshot(db_, [&] { return LoadImage(image); }));
  return image;
}

Status PgStore::LoadImage(LedgerImage& image) {
  {
    VALET_ASSIGN_OR_RETURN(
        auto r,
        db_.Query(
            "SELECT car_id, epoch, lost, active, robot_id, in_doubt FROM cars ORDER BY car_id"));
    for (int i = 0; i < r.size(); ++i) {
      CarRecord car{.car_id = r.Text(i, 0), .epoch = r.Int(i, 1), .lost = r.Bool(i, 2),
                    .active = r.Bool(i, 3), .robot_id = std::nullopt, .in_doubt = r.Bool(i, 5)};
      if (auto robot = r.OptionalInt(i, 4)) car.robot_id = static_cast<RobotId>(*robot);
      image.cars.push_back(std::move(car));
    }
  }
  {
    VALET_ASSIGN_OR_RETURN(
        auto r,
        db_.Query("SELECT grant_id, car_id, epoch, path, granted_seq, request_id FROM grants "
                  "WHERE state = 'active' ORDER BY grant_id"));
    for (int i = 0; i < r.size(); ++i) {
      const std::string path = r.Text(i, 3);
      auto parsed = ParsePath(path);
      if (!parsed) return BadColumn("grants", "path", path);
      image.active_grants.push_back(GrantRecord{.grant_id = r.Int(i, 0), .car_id = r.Text(i, 1),
                                                .epoch = r.Int(i, 2), .path = std::move(*parsed),
                                                .state = GrantState::kActive,
                                                .granted_seq = r.Int(i, 4),
                                                .request_id = r.OptionalInt(i, 5)});
    }
  }
  {
    VALET_ASSIGN_OR_RETURN(auto holds, ReadHolds(db_));
    image.holds = std::move(holds);
  }
  {
    VALET_ASSIGN_OR_RETURN(
        auto r, db_.Query("SELECT request_id, car_id, path, grant_id, requested_seq FROM requests "
                          "WHERE state = 'waiting' ORDER BY request_id"));
    for (int i = 0; i < r.size(); ++i) {
      const std::string path = r.Text(i, 2);
      auto parsed = ParsePath(path);
      if (!parsed) return BadColumn("requests", "path", path);
      image.waiting_requests.push_back(
          RequestRecord{.request_id = r.Int(i, 0), .car_id = r.Text(i, 1),
                        .path = std::move(*parsed), .state = RequestState::kWaiting,
                        .grant_id = r.OptionalInt(i, 3), .requested_seq = r.Int(i, 4)});
    }
  }
  {
    // Requests granted or denied at once live only in the audit log, so the
    // next request id must come from there too, or ids would repeat.
    VALET_ASSIGN_OR_RETURN(
        auto r, db_.Query("SELECT (SELECT COALESCE(MAX(grant_id), 0) FROM grants), "
                          "GREATEST((SELECT COALESCE(MAX(request_id), 0) FROM requests), "
                          "         (SELECT COALESCE(MAX(request_id), 0) FROM audit))"));
    image.max_grant_id = r.Int(0, 0);
    image.max_request_id = r.Int(0, 1);
  }
  {
    VALET_ASSIGN_OR_RETURN(
        auto r,
        db_.Query("SELECT car_id, phase, target, pickup_id, pickup_car, since_seq FROM missions "
                  "ORDER BY since_seq, car_id"));
    for (int i = 0; i < r.size(); ++i) {
      MissionRecord m{.car_id = r.Text(i, 0), .phase = r.Text(i, 1), .target = {},
                      .pickup_id = r.OptionalInt(i, 3), .pickup_car = r.OptionalText(i, 4),
                      .since_seq = r.Int(i, 5)};
      if (auto t = r.OptionalInt(i, 2)) m.target = static_cast<VertexId>(*t);
      image.manager.missions.push_back(std::move(m));
    }
  }
  {
    VALET_ASSIGN_OR_RETURN(
        auto r, db_.Query("SELECT pickup_id, car_id FROM pickup_queue ORDER BY pickup_id"));
    for (int i = 0; i < r.size(); ++i) {
      image.manager.pickups.push_back(
          PickupRecord{.pickup_id = r.Int(i, 0), .car_id = r.OptionalText(i, 1)});
    }
  }
  {
    VALET_ASSIGN_OR_RETURN(auto r,
                           db_.Query("SELECT last_pickup_id FROM manager_counters WHERE id = 1"));
    if (r.size() > 0) image.manager.last_pickup_id = r.Int(0, 0);
  }
  VALET_ASSIGN_OR_RETURN(auto r,
                         db_.Query(std::string(kAuditColumns) + "ORDER BY seq DESC LIMIT 1"));
  if (r.size() > 0) {
    VALET_ASSIGN_OR_RETURN(image.last_audit, ReadAuditRow(r, 0));
  }
  return Status::Ok();
}

Status PgStore::ApplyManager(const ManagerChange& change) {
  for (const std::string& car : change.erase_missions) {
    VALET_RETURN_IF_ERROR(Run("erase_mission", {P(car)}));
  }
  for (const MissionRecord& m : change.put_missions) {
    VALET_RETURN_IF_ERROR(Run("put_mission", {P(m.car_id), P(m.phase), P(Widen(m.target)),
                                              P(m.pickup_id), P(m.pickup_car), P(m.since_seq)})
                              .WithContext("mission of " + m.car_id));
  }
  for (const std::int64_t id : change.erase_pickups) {
    VALET_RETURN_IF_ERROR(Run("erase_pickup", {P(id)}));
  }
  for (const PickupRecord& p : change.put_pickups) {
    VALET_RETURN_IF_ERROR(Run("put_pickup", {P(p.pickup_id), P(p.car_id)}));
  }
  if (change.last_pickup_id) {
    VALET_RETURN_IF_ERROR(Run("set_last_pickup", {P(*change.last_pickup_id)}));
  }
  return Status::Ok();
}

Status PgStore::ApplyOne(const Change& change) {
  for (const CarRecord& c : change.put_cars) {
    VALET_RETURN_IF_ERROR(Run("put_car", {P(c.car_id), P(c.epoch), P(c.lost), P(c.active),
                                          P(Widen(c.robot_id)), P(c.in_doubt)}));
  }
  for (const GrantRecord& g : change.put_grants) {
    VALET_RETURN_IF_ERROR(Run("put_grant", {P(g.grant_id), P(g.car_id), P(g.epoch),
                                            P(FormatPath(g.path)), P(GrantStateName(g.state)),
                                            P(g.granted_seq), P(g.request_id)}));
  }
  for (const RequestRecord& r : change.put_requests) {
    VALET_RETURN_IF_ERROR(Run("put_request", {P(r.request_id), P(r.car_id), P(FormatPath(r.path)),
                                              P(RequestStateName(r.state)), P(r.grant_id),
                                              P(r.requested_seq)}));
  }
  // Erase before insert: a hold handed from one car to another in the same
  // change (force-release then grant) must not collide with itself.
  for (const HoldRecord& h : change.erase_holds) {
    std::int64_t n = 0;
    VALET_RETURN_IF_ERROR(Run("erase_hold", {P(std::int64_t{h.vertex_id}), P(h.holder)}, &n));
    if (n != 1) {
      return Status::Internal("release of vertex " + std::to_string(h.vertex_id) +
                              " expected it held by " + h.holder + ", and it was not");
    }
  }
  for (const HoldRecord& h : change.update_holds) {
    std::int64_t n = 0;
    VALET_RETURN_IF_ERROR(Run("update_hold", {P(std::int64_t{h.vertex_id}), P(h.holder),
                                              P(HoldKindName(h.kind)), P(h.grant_id),
                                              P(h.since_seq)},
                              &n));
    if (n != 1) {
      return Status::Internal("update of vertex " + std::to_string(h.vertex_id) +
                              " expected it held by " + h.holder + ", and it was not");
    }
  }
  for (const HoldRecord& h : change.insert_holds) {
    Status inserted = Run("insert_hold", {P(std::int64_t{h.vertex_id}), P(h.holder),
                                          P(HoldKindName(h.kind)), P(h.grant_id), P(h.since_seq)});
    if (!inserted.ok()) {
      return inserted.WithContext("hold of vertex " + std::to_string(h.vertex_id) + " for " +
                                  h.holder);
    }
  }
  for (const AuditRecord& a : change.audit) {
    VALET_RETURN_IF_ERROR(
        Run("insert_audit",
            {P(a.seq), P(a.at_ms), P(AuditKindName(a.kind)), P(a.car_id), P(Widen(a.vertex_id)),
             P(a.grant_id), P(a.request_id), P(a.detail), P(a.prev_hash), P(a.hash),
             a.path.empty() ? pg::Param() : P(FormatPath(a.path))}));
  }
  return ApplyManager(change.manager);
}

Status PgStore::Commit(std::span<const Change> changes) {
  VALET_RETURN_IF_ERROR(EnsureConnected());
  VALET_RETURN_IF_ERROR(db_.Exec("BEGIN"));
  Status applied = Status::Ok();
  if (const Epoch fence = fence_.load(); fence != 0) applied = Run("fence", {P(fence)});
  for (const Change& change : changes) {
    if (!applied.ok()) break;
    applied = ApplyOne(change);
  }
  if (applied.ok()) applied = db_.Exec("COMMIT");
  if (!applied.ok()) {
    if (db_.Alive()) (void)db_.Exec("ROLLBACK");
    return applied;
  }
  return Status::Ok();
}

Result<std::unique_ptr<PgAuditSource>> PgAuditSource::Open(const std::string& uri) {
  VALET_ASSIGN_OR_RETURN(auto db, pg::Connection::Open(uri));
  auto version = PgSchemaVersion(db);
  if (!version.ok()) return version.status().WithContext(db.where());
  if (*version < 1) {
    return Status::FailedPrecondition(db.where() +
                                      " is not a Valet database (schema version 0)");
  }
  return std::unique_ptr<PgAuditSource>(new PgAuditSource(std::move(db)));
}

Status PgAuditSource::ReadAudit(const AuditQuery& q,
                                const std::function<bool(const AuditRecord&)>& sink) {
  if (!db_.Alive()) VALET_RETURN_IF_ERROR(db_.Reconnect());
  // Pages of rows by seq, so a long log is never held in memory at once.
  // Optional filters are "$N IS NULL OR column = $N": one statement serves
  // every combination.
  constexpr std::size_t kPage = 1000;
  const std::string sql = std::string(kAuditColumns) +
                          "WHERE seq > $1 "
                          "AND ($2::text IS NULL OR car_id = $2) "
                          "AND ($3::integer IS NULL OR vertex_id = $3) "
                          "AND ($4::text IS NULL OR kind = $4) "
                          "AND ($5::bigint IS NULL OR at_ms >= $5) "
                          "AND ($6::bigint IS NULL OR at_ms < $6) ORDER BY seq LIMIT $7";
  AuditSeq after = q.after_seq;
  std::size_t left = q.limit;  // 0: no limit
  while (true) {
    const std::size_t page = left == 0 ? kPage : std::min(left, kPage);
    const pg::Param params[] = {P(after),
                                P(q.car_id),
                                q.vertex_id ? P(std::int64_t{*q.vertex_id}) : std::nullopt,
                                q.kind ? P(AuditKindName(*q.kind)) : std::nullopt,
                                P(q.since_ms),
                                P(q.until_ms),
                                P(static_cast<std::int64_t>(page))};
    VALET_ASSIGN_OR_RETURN(auto rows, db_.Query(sql, params));
    for (int i = 0; i < rows.size(); ++i) {
      VALET_ASSIGN_OR_RETURN(const AuditRecord row, ReadAuditRow(rows, i));
      after = row.seq;
      if (!sink(row)) return Status::Ok();
    }
    if (static_cast<std::size_t>(rows.size()) < page) return Status::Ok();
    if (left != 0) {
      left -= page;
      if (left == 0) return Status::Ok();
    }
  }
}

Result<std::vector<HoldRecord>> PgAuditSource::ReadHolds() {
  if (!db_.Alive()) VALET_RETURN_IF_ERROR(db_.Reconnect());
  return valet::ReadHolds(db_);
}

Status PgAuditSource::ReadConsistently(const std::function<Status()>& reads) {
  if (!db_.Alive()) VALET_RETURN_IF_ERROR(db_.Reconnect());
  return InSnapshot(db_, reads);
}

}  // namespace valet
