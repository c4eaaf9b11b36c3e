#include "bench/support/table.h"

#include <cmath>
#include <cstdio>

namespace valet::bench {

std::string Fixed(double value, int digits) {
  if (!std::isfinite(value)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, value);
  return buf;
}

std::string Int(double value) {
  if (!std::isfinite(value)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.0f", value);
  return buf;
}

}  // namespace valet::bench
