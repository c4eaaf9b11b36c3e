// Admin.VerifyAudit: the hash chain, the replay of the log and the holds
// table checked on the live server's database, from its own read connection
// (never the writer), the log and the holds table read as one committed state.
#include <algorithm>

#include "server/audit/audit_chain.h"
#include "server/audit/audit_replay.h"
#include "server/rpc/admin_handlers.h"
#include "server/rpc/convert.h"

namespace valet::rpc {
namespace {

// Passes the rows VerifyAudit reads through and notes, on the same single
// pass, the first chain break's seq (VerifyAudit gives it in words only) and
// the last seq.
class NotingSource final : public AuditSource {
 public:
  explicit NotingSource(AuditSource& inner) : inner_(inner) {}
  Status ReadAudit(const AuditQuery& query,
                   const std::function<bool(const AuditRecord&)>& sink) override {
    return inner_.ReadAudit(query, [&](const AuditRecord& row) {
      if (!chain_break) chain_break = chain_.Feed(row);
      last_seq = row.seq;
      return sink(row);
    });
  }
  Result<std::vector<HoldRecord>> ReadHolds() override { return inner_.ReadHolds(); }

  std::optional<ChainBreak> chain_break;
  AuditSeq last_seq = 0;

 private:
  AuditSource& inner_;
  ChainVerifier chain_;
};

}  // namespace

grpc::Status HandleVerifyAudit(RpcCore& core, const v1::VerifyAuditRequest& /*request*/,
                               v1::VerifyAuditReply* reply) {
  auto source = core.OpenAudit();
  if (!source.ok()) return ToGrpc(source.status());
  NotingSource noting(**source);
  std::optional<AuditVerdict> verdict;
  Status read = (*source)->ReadConsistently([&]() -> Status {
    VALET_ASSIGN_OR_RETURN(auto checked, VerifyAudit(noting));
    verdict = std::move(checked);
    return Status::Ok();
  });
  if (!read.ok()) return ToGrpc(read.WithContext("VerifyAudit"));
  const std::optional<ChainBreak>& chain_break = noting.chain_break;

  reply->set_rows(verdict->rows);
  reply->set_last_seq(noting.last_seq);
  reply->set_chain_ok(!verdict->chain_break);
  if (verdict->chain_break) {
    reply->set_chain_break(*verdict->chain_break);
    if (chain_break) reply->set_chain_break_seq(chain_break->seq);
  }
  AuditSeq first_bad = chain_break ? chain_break->seq : 0;
  for (const ReplayViolation& v : verdict->violations) {
    v1::AuditViolation* out = reply->add_violations();
    out->set_seq(v.seq);
    out->set_what(v.what);
  }
  if (!verdict->violations.empty()) {
    const AuditSeq v = verdict->violations.front().seq;
    first_bad = first_bad == 0 ? v : std::min(first_bad, v);
  }
  reply->set_first_bad_seq(first_bad);
  for (const std::string& m : verdict->holds_mismatch) reply->add_holds_mismatch(m);
  reply->set_ok(verdict->ok());
  return grpc::Status::OK;
}

}  // namespace valet::rpc
