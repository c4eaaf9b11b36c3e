#include "server/lot/policy_rules.h"

#include <cmath>
#include <limits>
#include <sstream>

namespace valet {
namespace {

constexpr double kUnbounded = std::numeric_limits<double>::max();
// The dss infra-red sensors read 0..12; a larger threshold would see an
// obstruction everywhere.
constexpr double kMaxIrReading = 12.0;

constexpr PolicyNumber kRules[] = {
    {"battery_low", &Policy::battery_low, 0.0, 1.0, false},
    {"battery_charged", &Policy::battery_charged, 0.0, 1.0, false},
    {"obstruction_timeout_s", &Policy::obstruction_timeout_s, 0.0, kUnbounded, true},
    {"heartbeat_timeout_s", &Policy::heartbeat_timeout_s, 0.0, kUnbounded, true},
    {"vertex_radius", &Policy::vertex_radius, 0.0, kUnbounded, true},
    {"ir_obstruction_threshold", &Policy::ir_obstruction_threshold, 0.0, kMaxIrReading, true},
    {"max_wheel_speed", &Policy::max_wheel_speed, 0.0, kUnbounded, true},
    // Not set (0) is the vertex radius, filled in by Lot::Build before this
    // check; written down it must be a real width.
    {"max_deviation", &Policy::max_deviation, 0.0, kUnbounded, true},
};

std::string DescribeRange(const PolicyNumber& rule) {
  std::ostringstream s;
  if (rule.max == kUnbounded) {
    s << (rule.min_exclusive ? "greater than " : "at least ") << rule.min;
  } else if (rule.min_exclusive) {
    s << "in (" << rule.min << ", " << rule.max << "]";
  } else {
    s << "in " << rule.min << ".." << rule.max;
  }
  return s.str();
}

}  // namespace

std::span<const PolicyNumber> PolicyNumbers() { return kRules; }

const PolicyNumber* FindPolicyNumber(std::string_view key) {
  for (const PolicyNumber& rule : kRules) {
    if (rule.key == key) return &rule;
  }
  return nullptr;
}

Status CheckPolicyNumber(const PolicyNumber& rule, double value) {
  const bool above_min = rule.min_exclusive ? value > rule.min : value >= rule.min;
  if (std::isfinite(value) && above_min && value <= rule.max) return Status::Ok();
  std::ostringstream s;
  s << rule.key << " must be " << DescribeRange(rule) << ", found " << value;
  return Status::InvalidArgument(s.str());
}

void FillPolicyDefaults(Policy& policy) {
  if (policy.max_deviation == 0) policy.max_deviation = policy.vertex_radius;
}

Status ValidatePolicy(const Policy& given) {
  // Checked as it will be in force: an unset max_deviation is not an error.
  Policy policy = given;
  FillPolicyDefaults(policy);
  for (const PolicyNumber& rule : kRules) {
    VALET_RETURN_IF_ERROR(CheckPolicyNumber(rule, policy.*rule.field));
  }
  if (!(policy.battery_low < policy.battery_charged)) {
    std::ostringstream s;
    s << "battery_low must be below battery_charged, found battery_low " << policy.battery_low
      << " and battery_charged " << policy.battery_charged;
    return Status::InvalidArgument(s.str());
  }
  return Status::Ok();
}

}  // namespace valet
