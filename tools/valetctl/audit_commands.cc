// audit: the audit log, filtered, from the live server (QueryAudit) or from a
// copy of its database (--db). audit verify: the hash chain and the replay of
// the log against the holds table (server/audit/audit_replay.h), naming the
// first bad row: on the live server (Admin.VerifyAudit) or offline (--db).
#include <algorithm>
#include <memory>
#include <optional>

#include "server/audit/audit_chain.h"
#include "server/audit/audit_replay.h"
#include "server/store/open_store.h"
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
  if (!a.kind.empty()) {
    q.kind = ParseAuditKind(a.kind);
    if (!q.kind) {
      return Status::InvalidArgument("--kind '" + a.kind + "' is none of the audit kinds (" +
                                     std::string(AuditKindNames()) + ")");
    }
  }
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
  if (q.kind) request.set_kind(std::string(AuditKindName(*q.kind)));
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

// What audit verify found, however it was checked.
struct VerifyFindings {
  std::string checked;  // the database file, or "valet-server at ADDR"
  std::int64_t rows = 0;
  std::optional<std::string> chain_break;
  std::vector<std::string> violations;  // "audit row N: what"
  std::vector<std::string> holds_mismatch;
  std::optional<AuditSeq> first_bad;
  bool ok = false;
};

Outcome Report(Ctl& ctl, const VerifyFindings& f) {
  PrintObject(ctl.format(), *ctl.out,
              {{"database"}, {"rows"}, {"hash_chain"}, {"replay"}, {"holds_table"},
               {"first_bad_seq"}, {"verdict"}},
              {Cell::Str(f.checked), Cell::Int(f.rows),
               f.chain_break ? Cell::Str("broken: " + *f.chain_break) : Cell::Str("intact"),
               f.violations.empty() ? Cell::Str("ok") : Cell::Strings(f.violations),
               f.holds_mismatch.empty() ? Cell::Str("matches the replay")
                                        : Cell::Strings(f.holds_mismatch),
               f.first_bad ? Cell::Int(*f.first_bad) : Cell::Null(),
               Cell::Str(f.ok ? "ok" : "BAD")});
  if (f.ok) return Outcome::Ok();
  std::string why;
  if (f.first_bad) {
    why = "first bad row is seq " + std::to_string(*f.first_bad) + " (" +
          (f.chain_break ? *f.chain_break : f.violations.front()) + ")";
  } else if (!f.holds_mismatch.empty()) {
    why = "the holds table disagrees with the log: " + f.holds_mismatch.front();
  } else {
    why = "the check failed without naming a row";
  }
  return Outcome::Refused("audit log of " + f.checked + " is BAD: " + why);
}

Outcome VerifyOffline(Ctl& ctl, const std::string& db) {
  auto snap = DbSnapshot::Take(db);
  if (!snap.ok()) return Outcome::Usage(snap.status().message());
  auto source = (*snap)->OpenAudit();
  if (!source.ok()) return Outcome::Usage(source.status().message());
  auto verdict = VerifyAudit(**source);
  if (!verdict.ok()) return Outcome::Refused(DescribeStore(db) + ": " + verdict.status().message());

  VerifyFindings f;
  f.checked = DescribeStore(db);
  f.rows = verdict->rows;
  f.chain_break = verdict->chain_break;
  f.holds_mismatch = verdict->holds_mismatch;
  f.ok = verdict->ok();
  // The first bad row: the chain break (VerifyAudit gives its text; the
  // chain verifier alone gives its seq) or the first replay violation.
  if (verdict->chain_break) {
    auto chain = VerifyAuditChain(**source);
    if (chain.ok() && *chain) f.first_bad = (*chain)->seq;
  }
  if (!verdict->violations.empty()) {
    const AuditSeq v = verdict->violations.front().seq;
    f.first_bad = f.first_bad ? std::min(*f.first_bad, v) : v;
  }
  for (const auto& v : verdict->violations) {
    f.violations.push_back("audit row " + std::to_string(v.seq) + ": " + v.what);
  }
  return Report(ctl, f);
}

Outcome VerifyOnline(Ctl& ctl) {
  AdminClient client = ctl.Client();
  grpc::ClientContext context;
  client.Prepare(context);
  v1::VerifyAuditReply reply;
  const grpc::Status status = client.stub().VerifyAudit(&context, {}, &reply);
  if (!status.ok()) return client.Failed("VerifyAudit", status);
  VerifyFindings f;
  f.checked = "valet-server at " + client.address();
  f.rows = reply.rows();
  if (!reply.chain_ok()) f.chain_break = reply.chain_break();
  for (const auto& v : reply.violations()) {
    f.violations.push_back("audit row " + std::to_string(v.seq()) + ": " + v.what());
  }
  f.holds_mismatch.assign(reply.holds_mismatch().begin(), reply.holds_mismatch().end());
  if (reply.first_bad_seq() != 0) f.first_bad = reply.first_bad_seq();
  f.ok = reply.ok();
  return Report(ctl, f);
}

Outcome Verify(Ctl& ctl, const std::string& db) {
  return db.empty() ? VerifyOnline(ctl) : VerifyOffline(ctl, db);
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
                    "read a copy of this SQLite file (or this postgresql:// database) instead of asking the server");

  auto* verify = audit->add_subcommand(
      "verify",
      "check the hash chain and replay the log against the holds table; live (VerifyAudit) or "
      "offline (--db)");
  verify->add_option("--db", args->db,
                     "check a copy of this SQLite file (or this postgresql:// database) instead of asking the server");
  verify->callback([&ctl, args] { ctl.action = [&ctl, args] { return Verify(ctl, args->db); }; });
  audit->callback([&ctl, args, verify] {
    if (verify->parsed()) return;
    ctl.action = [&ctl, args] { return Audit(ctl, *args); };
  });
}

}  // namespace valet::ctl
