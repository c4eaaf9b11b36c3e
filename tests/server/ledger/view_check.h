// The published view against the store's truth. The writer brings views up
// to date by replaying the records of the commits they missed (ledger.cc,
// Publish), so a replay that went wrong shows as a view whose records
// differ from what was committed, or whose indexes differ from its records.
#ifndef VALET_TESTS_SERVER_LEDGER_VIEW_CHECK_H_
#define VALET_TESTS_SERVER_LEDGER_VIEW_CHECK_H_

#include <string>

#include "server/ledger/ledger.h"
#include "server/store/open_store.h"

namespace valet::testing {

// Empty when `view` holds exactly the records committed to the store
// `spec`; else what differs. Call it while no commit is in flight.
inline std::string ViewDiffersFromStore(const LedgerState& view, const std::string& spec) {
  auto store = OpenStore(spec);
  if (!store.ok()) return "open " + spec + ": " + store.status().ToString();
  auto image = (*store)->Load();
  if (!image.ok()) return "load " + spec + ": " + image.status().ToString();
  const LedgerState truth = LedgerState::FromImage(*image);
  std::string out;
  auto differs = [&](bool same, const std::string& what) {
    if (!same) out += (out.empty() ? "" : "; ") + what + " differ from the store's";
  };
  differs(view.holds == truth.holds, "the holds");
  differs(view.cars == truth.cars, "the cars");
  differs(view.active_grants == truth.active_grants, "the active grants");
  differs(view.waiting == truth.waiting, "the waiting requests");
  differs(view.last_seq == truth.last_seq && view.last_hash == truth.last_hash,
          "the audit chain's head");
  if (std::string drift = view.CheckIndexes(); !drift.empty()) {
    out += (out.empty() ? "" : "; ") + drift;
  }
  return out;
}

}  // namespace valet::testing

#endif  // VALET_TESTS_SERVER_LEDGER_VIEW_CHECK_H_
