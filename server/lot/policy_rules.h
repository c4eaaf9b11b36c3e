// The allowed range of each number in a lot's [policy] table. One table serves
// both Lot::Build and the lot-file loader, so a key's rule lives in one place
// and the loader can name the key and line of a bad value.
#ifndef VALET_SERVER_LOT_POLICY_RULES_H_
#define VALET_SERVER_LOT_POLICY_RULES_H_

#include <span>
#include <string_view>

#include "common/status.h"
#include "server/lot/lot.h"

namespace valet {

struct PolicyNumber {
  std::string_view key;  // the TOML key, same as the Policy field name
  double Policy::*field;
  double min;
  double max;
  bool min_exclusive;  // (min, max] rather than [min, max]
};

// Every numeric Policy field, in declaration order.
std::span<const PolicyNumber> PolicyNumbers();
const PolicyNumber* FindPolicyNumber(std::string_view key);  // nullptr when not numeric

// INVALID_ARGUMENT "battery_low must be in 0..1, found 1.5" when out of range or not finite.
Status CheckPolicyNumber(const PolicyNumber& rule, double value);

// Numbers whose default follows another: max_deviation not set (0) becomes
// the vertex radius — a car may stray from its lane as far as it may from
// a vertex it stands on. Lot::Build and the lot-file loader call it;
// ValidatePolicy checks a policy as it will be after it.
void FillPolicyDefaults(Policy& policy);

// Every number in range, and battery_low < battery_charged.
Status ValidatePolicy(const Policy& policy);

}  // namespace valet

#endif  // VALET_SERVER_LOT_POLICY_RULES_H_
