// What the ledger's writer thread records about its commits, through
// pointers into a Registry that outlives the ledger. All null: nothing is
// recorded (the ledger's tests, tools that open a ledger).
#ifndef VALET_SERVER_METRICS_LEDGER_METRICS_H_
#define VALET_SERVER_METRICS_LEDGER_METRICS_H_

#include "server/metrics/registry.h"

namespace valet::metrics {

struct LedgerMetrics {
  Counter* commits = nullptr;         // successful SQLite commits
  Counter* failed_commits = nullptr;  // commits that failed (the state was reloaded)
  Histogram* commit_seconds = nullptr;
  Histogram* tasks_per_commit = nullptr;
};

}  // namespace valet::metrics

#endif  // VALET_SERVER_METRICS_LEDGER_METRICS_H_
