// The server's metrics by name: what the ledger's writer thread, the RPC
// handlers and the audit listener increment, and what a scrape computes.
// docs/operating.md ("Metrics") lists every one with its meaning.
//
// Labels are closed sets fixed here (outcomes, gRPC codes, exception
// levels, mission kinds): never a car or vertex id.
#ifndef VALET_SERVER_METRICS_SERVER_METRICS_H_
#define VALET_SERVER_METRICS_SERVER_METRICS_H_

#include <array>
#include <map>
#include <string>

#include "server/domain/records.h"
#include "server/metrics/ledger_metrics.h"
#include "server/metrics/registry.h"

namespace valet::metrics {

class ServerMetrics {
 public:
  ServerMetrics();

  Registry& registry() { return registry_; }
  LedgerMetrics ledger() const { return ledger_; }

  // Every committed audit row, from the ledger's listener (writer thread):
  // grants, reservation outcomes, deadlocks, lost cars, exceptions and
  // missions are counted from the rows that record them, so a metric
  // cannot disagree with the audit log.
  void CountAuditRow(const AuditRecord& row);

  // A Fleet.ReservePath call ended: granted after `seconds` (at once or
  // after waiting), or refused with gRPC code `code` (1-16).
  void ObserveGrant(double seconds) { grant_seconds_->Observe(seconds); }
  void CountReserveRefused(int code);

 private:
  Registry registry_;
  LedgerMetrics ledger_;
  Counter* audit_rows_;
  Counter* grants_;
  Counter* requests_;
  std::map<AuditKind, Counter*> outcomes_;       // audit kind → reservation outcome counter
  std::array<Counter*, 17> refused_{};           // by gRPC code
  Histogram* grant_seconds_;
  Counter* deadlocks_;
  Counter* lost_cars_;
  Counter* exceptions_;
  std::map<std::string, Counter*> obstructions_;  // level → counter
  std::map<std::string, Counter*> missions_;      // "outcome/mission" → counter
};

}  // namespace valet::metrics

#endif  // VALET_SERVER_METRICS_SERVER_METRICS_H_
