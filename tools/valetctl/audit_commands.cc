// audit: the audit log, filtered, from the live server (QueryAudit) or from a
// copy of its database (--db). audit verify: the hash chain and the replay of
// the log against the holds table (server/ledger/audit_replay.h), naming the
// first bad row; offline only, the Admin service has no call for it.
#include <algorithm>
#include <memory>
#include <optional>

#include "server/ledger/audit_chain.h"
#include "server/ledger/audit_replay.h"
#include "tools/valetctl/commands.h"
#include "tools/valetctl/db_snapshot.h"
#include "tools/valetctl/proto_rows.h"
#include "tools/valetctl/time_text.h"

namespace valet::ctl {
namespace {

// Without --limit, as many rows as the server sends by default.
constexpr int kDefaultLimit = 1000;

struct AuditArgs {
  std::string car;
  std::optional<int> vertex;
  std::string kind;
  std::string since;
  std::string until;
  std::int64_t after_seq = 0;
  std::optional<int> limit;
  std::string db;
};

// The filters as the store and the server take them, or a usage error.
Result<AuditQuery> QueryOf(const AuditArgs& a) {
  AuditQuery q;
  const std::int64_t now = NowMs();
  if (!a.car.empty()) q.car_id = a.car;
  q.vertex_id = a.vertex;
  if (!a.kind.empty()) q.kind = a.kind;
  if (!a.since.empty()) {
    auto t = ParseTimePoint(a.since, now);
    if (!t.ok()) return t.status().WithContext("--since");
    q.since_ms = *t;
  }
  if (!a.until.empty()) {
    auto t = ParseTimePoint(a.until, now);
    if (!t.ok()) return t.status().WithContext("--until");
    q.until_ms = *t;
  }
  if (q.since_ms && q.until_ms && *q.since_ms >= *q.until_ms) {
    return Status::InvalidArgument("--since " + Rfc3339Utc(*q.since_ms) + " is not before --until " +
                                   Rfc3339Utc(*q.until_ms) + "; the range is [since, until)");
  }
  q.after_seq = a.after_seq;
  q.limit = static_cast<std::size_t>(a.limit.value_or(kDefaultLimit));
  return q;
}

void NoteMore(Ctl& ctl, std::size_t rows, std::int64_t last_seq, const AuditArgs& a) {
  if (!a.limit && rows == static_cast<std::size_t>(kDefaultLimit)) {
    *ctl.err << "valetctl: showing the first " << kDefaultLimit
             << " rows; more may follow: add --after-seq " << last_seq
             << " for the next ones, or --limit N\n";
  }
}

Outcome AuditOffline(Ctl& ctl, const AuditArgs& a, const AuditQuery& q) {
  auto snap = DbSnapshot::Take(a.db);
  if (!snap.ok()) return Outcome::Usage(snap.status().message());
  auto source = (*snap)->OpenAudit();
  if (!source.ok()) return Outcome::Usage(source.status().message());
  Printer printer(ctl.format(), *ctl.out, AuditColumns());
  std::size_t rows = 0;
  std::int64_t last = 0;
  Status read = (*source)->ReadAudit(q, [&](const AuditRecord& row) {
    printer.Row(AuditRecordRow(ToProto(row)));
    ++rows;
    last = row.seq;
    return true;
  });
  printer.Finish();
  if (!read.ok()) return Outcome::Refused(a.db + ": " + read.message());
  NoteMore(ctl, rows, last, a);
  return Outcome::Ok();
}

Outcome AuditOnline(Ctl& ctl, const AuditArgs& a, const AuditQuery& q) {
  v1::QueryAuditRequest request;
  if (q.car_id) request.set_car_id(*q.car_id);
  if (q.vertex_id) request.set_vertex_id(*q.vertex_id);
  if (q.kind) request.set_kind(*q.kind);
  if (q.since_ms) request.set_since_ms(*q.since_ms);
  if (q.until_ms) request.set_until_ms(*q.until_ms);
  request.set_after_seq(q.after_seq);
  request.set_limit(static_cast<std::int32_t>(q.limit));
  AdminClient client = ctl.Client();
  grpc::ClientContext context;
  client.Prepare(context);
  auto reader = client.stub().QueryAudit(&context, request);
  Printer printer(ctl.format(), *ctl.out, AuditColumns());
  v1::AuditEvent row;
  std::size_t rows = 0;
  std::int64_t last = 0;
  while (reader->Read(&row)) {
    printer.Row(AuditRecordRow(row));
    ++rows;
    last = row.seq();
  }
  const grpc::Status status = reader->Finish();
  printer.Finish();
  if (!status.ok()) return client.Failed("QueryAudit", status);
  NoteMore(ctl, rows, last, a);
  return Outcome::Ok();
}

Outcome Audit(Ctl& ctl, const AuditArgs& a) {
  auto q = QueryOf(a);
  if (!q.ok()) return Outcome::Usage(q.status().message());
  return a.db.empty() ? AuditOnline(ctl, a, *q) : AuditOffline(ctl, a, *q);
}

Outcome Verify(Ctl& ctl, const std::string& db) {
  if (db.empty()) {
    return Outcome::Usage(
        "audit verify works offline only: valet.v1.Admin has no call that verifies the log; "
        "run it on the server's database: valetctl audit verify --db FILE (it reads a copy, "
        "the server may keep running)");
  }
  auto snap = DbSnapshot::Take(db);
  if (!snap.ok()) return Outcome::Usage(snap.status().message());
  auto source = (*snap)->OpenAudit();
  if (!source.ok()) return Outcome::Usage(source.status().message());
  auto verdict = VerifyAudit(**source);
  if (!verdict.ok()) return Outcome::Refused(db + ": " + verdict.status().message());

  // The first bad row: the chain break (VerifyAudit gives its text; the
  // chain verifier alone gives its seq) or the first replay violation.
  std::optional<AuditSeq> first_bad;
  if (verdict->chain_break) {
    auto chain = VerifyAuditChain(**source);
    if (chain.ok() && *chain) first_bad = (*chain)->seq;
  }
  if (!verdict->violations.empty()) {
    const AuditSeq v = verdict->violations.front().seq;
    first_bad = first_bad ? std::min(*first_bad, v) : v;
  }
  std::vector<std::string> violations;
  for (const auto& v : verdict->violations) {
    violations.push_back("audit row " + std::to_string(v.seq) + ": " + v.what);
  }
  const bool ok = verdict->ok();
  PrintObject(ctl.format(), *ctl.out,
              {{"database"}, {"rows"}, {"hash_chain"}, {"replay"}, {"holds_table"},
               {"first_bad_seq"}, {"verdict"}},
              {Cell::Str(db), Cell::Int(verdict->rows),
               verdict->chain_break ? Cell::Str("broken: " + *verdict->chain_break)
                                    : Cell::Str("intact"),
               violations.empty() ? Cell::Str("ok") : Cell::Strings(violations),
               verdict->holds_mismatch.empty() ? Cell::Str("matches the replay")
                                               : Cell::Strings(verdict->holds_mismatch),
               first_bad ? Cell::Int(*first_bad) : Cell::Null(),
               Cell::Str(ok ? "ok" : "BAD")});
  if (ok) return Outcome::Ok();
  std::string why;
  if (first_bad) {
    why = "first bad row is seq " + std::to_string(*first_bad) + " (" +
          (verdict->chain_break ? *verdict->chain_break : violations.front()) + ")";
  } else {
    why = "the holds table disagrees with the log: " + verdict->holds_mismatch.front();
  }
  return Outcome::Refused("audit log of " + db + " is BAD: " + why);
}

}  // namespace

void AddAuditCommands(CLI::App& app, Ctl& ctl) {
  auto args = std::make_shared<AuditArgs>();
  auto* audit = app.add_subcommand(
      "audit", "the audit log, oldest first, filtered; live (QueryAudit) or offline (--db)");
  audit->add_option("--car", args->car, "only rows about this car");
  audit->add_option("--vertex", args->vertex, "only rows about this vertex");
  audit->add_option("--kind", args->kind, "only rows of this kind (grant, release, block, ...)");
  audit->add_option("--since", args->since,
                    "rows at or after: RFC 3339 (2025-03-04T12:00:00Z) or ago (15m, 2h)");
  audit->add_option("--until", args->until, "rows before: RFC 3339 or ago");
  audit->add_option("--after-seq", args->after_seq, "rows with seq greater than this")
      ->check(CLI::NonNegativeNumber);
  audit->add_option("--limit", args->limit, "at most this many rows (default 1000)")
      ->check(CLI::Range(1, 100000));
  audit->add_option("--db", args->db,
                    "read a copy of this database instead of asking the server");

  auto* verify = audit->add_subcommand(
      "verify", "check the hash chain and replay the log against the holds table (offline, --db)");
  verify->add_option("--db", args->db, "the server's database (a copy is read)");
  verify->callback([&ctl, args] { ctl.action = [&ctl, args] { return Verify(ctl, args->db); }; });
  audit->callback([&ctl, args, verify] {
    if (verify->parsed()) return;
    ctl.action = [&ctl, args] { return Audit(ctl, *args); };
  });
}

}  // namespace valet::ctl
