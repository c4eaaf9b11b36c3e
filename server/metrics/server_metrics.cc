#include "server/metrics/server_metrics.h"

#include <string_view>

namespace valet::metrics {
namespace {

// "level=URGENT" → "URGENT" from an audit row's key=value detail; empty if absent.
std::string Field(const std::string& detail, std::string_view key) {
  std::size_t at = 0;
  while ((at = detail.find(key, at)) != std::string::npos) {
    if ((at == 0 || detail[at - 1] == ' ') && at + key.size() < detail.size() &&
        detail[at + key.size()] == '=') {
      const std::size_t begin = at + key.size() + 1;
      return detail.substr(begin, detail.find(' ', begin) - begin);
    }
    at += key.size();
  }
  return "";
}

// gRPC's code names, indexed by code.
constexpr std::array<const char*, 17> kCodeNames = {
    "OK", "CANCELLED", "UNKNOWN", "INVALID_ARGUMENT", "DEADLINE_EXCEEDED", "NOT_FOUND",
    "ALREADY_EXISTS", "PERMISSION_DENIED", "RESOURCE_EXHAUSTED", "FAILED_PRECONDITION", "ABORTED",
    "OUT_OF_RANGE", "UNIMPLEMENTED", "INTERNAL", "UNAVAILABLE", "DATA_LOSS", "UNAUTHENTICATED"};

// The manager's audit kinds that start or end a mission, and the outcome each is.
const std::map<AuditKind, std::string>& MissionOutcomes() {
  static const std::map<AuditKind, std::string> kOutcomes = {
      {AuditKind::kDispatch, "started"},
      {AuditKind::kMissionDone, "done"},
      {AuditKind::kDispatchFailed, "failed"},
      {AuditKind::kMissionCancelled, "cancelled"}};
  return kOutcomes;
}

}  // namespace

ServerMetrics::ServerMetrics() {
  Registry& r = registry_;
  ledger_.commits = &r.AddCounter("valet_ledger_commits_total",
                                  "SQLite transactions the ledger committed (one per group)");
  ledger_.failed_commits = &r.AddCounter(
      "valet_ledger_failed_commits_total",
      "ledger commits that failed; the state was reloaded and each task retried alone");
  ledger_.commit_seconds = &r.AddHistogram("valet_ledger_commit_duration_seconds",
                                           "time of one ledger commit, failed ones included",
                                           SecondsBuckets());
  ledger_.tasks_per_commit = &r.AddHistogram(
      "valet_ledger_tasks_per_commit", "operations committed together in one transaction",
      {1, 2, 4, 8, 16, 32, 64});
  audit_rows_ = &r.AddCounter("valet_audit_rows_total", "audit rows committed");
  requests_ = &r.AddCounter("valet_reservation_requests_total",
                            "reservation requests the ledger decided (audit kind request)");
  grants_ = &r.AddCounter("valet_grants_total",
                          "paths granted whole, at once or to a waiting request (kind grant)");
  const std::pair<AuditKind, const char*> outcomes[] = {{AuditKind::kGrant, "granted"},
                                                        {AuditKind::kWait, "waited"},
                                                        {AuditKind::kDeny, "denied"},
                                                        {AuditKind::kWithdraw, "withdrawn"}};
  for (const auto& [kind, outcome] : outcomes) {
    outcomes_[kind] = &r.AddCounter(
        "valet_reservation_outcomes_total",
        "what became of reservation requests: granted, waited (queued), denied (fail fast), "
        "withdrawn (a wait that ended without a grant)",
        {{"outcome", outcome}});
  }
  for (std::size_t code = 1; code < kCodeNames.size(); ++code) {
    refused_[code] = &r.AddCounter("valet_reserve_refused_total",
                                   "Fleet.ReservePath calls that returned an error, by gRPC code",
                                   {{"code", kCodeNames[code]}});
  }
  grant_seconds_ = &r.AddHistogram(
      "valet_grant_latency_seconds",
      "Fleet.ReservePath calls that ended in a grant: from the call to the grant, waiting included",
      SecondsBuckets());
  deadlocks_ = &r.AddCounter("valet_deadlocks_total", "new wait-for cycles detected (kind deadlock)");
  lost_cars_ = &r.AddCounter("valet_lost_cars_total",
                             "cars marked lost: stream cut or heartbeat missed (kind quarantine)");
  exceptions_ = &r.AddCounter("valet_exceptions_total",
                              "exceptions cars reported starting, every kind and level");
  for (const char* level : {"WARNING", "URGENT", "CRITICAL", "FATAL"}) {
    obstructions_[level] = &r.AddCounter("valet_obstructions_total",
                                         "obstructions cars reported starting, by level",
                                         {{"level", level}});
  }
  for (const auto& [kind, outcome] : MissionOutcomes()) {
    for (const char* mission : {"to_charging", "to_parking", "to_pickup", "other"}) {
      missions_[outcome + "/" + mission] = &r.AddCounter(
          "valet_missions_total",
          "the parking manager's missions by kind and outcome: started, done, failed (could not "
          "start), cancelled (an operator's SendCar)",
          {{"mission", mission}, {"outcome", outcome}});
    }
  }
}

void ServerMetrics::CountAuditRow(const AuditRecord& row) {
  audit_rows_->Add();
  const AuditKind kind = row.kind;
  if (kind == AuditKind::kRequest) {
    requests_->Add();
    return;
  }
  if (auto it = outcomes_.find(kind); it != outcomes_.end()) {
    it->second->Add();
    if (kind == AuditKind::kGrant) grants_->Add();
    return;
  }
  if (kind == AuditKind::kDeadlock) {
    deadlocks_->Add();
  } else if (kind == AuditKind::kQuarantine) {
    lost_cars_->Add();
  } else if (kind == AuditKind::kException) {
    if (Field(row.detail, "state") != "start") return;
    exceptions_->Add();
    if (Field(row.detail, "kind") != "OBSTRUCTION") return;
    if (auto it = obstructions_.find(Field(row.detail, "level")); it != obstructions_.end()) {
      it->second->Add();
    }
  } else if (auto o = MissionOutcomes().find(kind); o != MissionOutcomes().end()) {
    auto it = missions_.find(o->second + "/" + Field(row.detail, "mission"));
    if (it == missions_.end()) it = missions_.find(o->second + "/other");
    it->second->Add();
  }
}

void ServerMetrics::CountReserveRefused(int code) {
  if (code >= 1 && code < static_cast<int>(refused_.size())) refused_[code]->Add();
}

}  // namespace valet::metrics
