#include "server/lot/policy_rules.h"

#include <gtest/gtest.h>

#include <limits>

namespace valet {
namespace {

std::string PolicyError(Policy policy) {
  Status status = ValidatePolicy(policy);
  EXPECT_EQ(status.code(), Code::kInvalidArgument);
  return status.message();
}

TEST(ValidatePolicy, AcceptsDefaults) { EXPECT_TRUE(ValidatePolicy(Policy{}).ok()); }

TEST(ValidatePolicy, CoversEveryNumericField) {
  // A field missing from the rules would be loaded by nobody and checked by nobody.
  EXPECT_EQ(PolicyNumbers().size(), 8u);
  for (const PolicyNumber& rule : PolicyNumbers()) EXPECT_EQ(FindPolicyNumber(rule.key), &rule);
  EXPECT_EQ(FindPolicyNumber("one_way_lanes"), nullptr);
}

TEST(ValidatePolicy, RejectsBatteryThresholdOutsideZeroToOne) {
  Policy policy;
  policy.battery_charged = 1.5;
  EXPECT_EQ(PolicyError(policy), "battery_charged must be in 0..1, found 1.5");
  policy = {};
  policy.battery_low = -0.1;
  EXPECT_EQ(PolicyError(policy), "battery_low must be in 0..1, found -0.1");
}

TEST(ValidatePolicy, RejectsBatteryLowNotBelowCharged) {
  Policy policy;
  policy.battery_low = 0.9;
  policy.battery_charged = 0.9;
  EXPECT_EQ(PolicyError(policy),
            "battery_low must be below battery_charged, found battery_low 0.9 and battery_charged 0.9");
}

TEST(ValidatePolicy, RejectsNonPositiveDurationsAndSpeeds) {
  Policy policy;
  policy.obstruction_timeout_s = 0;
  EXPECT_EQ(PolicyError(policy), "obstruction_timeout_s must be greater than 0, found 0");
  policy = {};
  policy.max_wheel_speed = -20;
  EXPECT_EQ(PolicyError(policy), "max_wheel_speed must be greater than 0, found -20");
}

TEST(ValidatePolicy, MaxDeviationDefaultsToTheVertexRadius) {
  Policy policy;
  policy.vertex_radius = 6;
  FillPolicyDefaults(policy);
  EXPECT_EQ(policy.max_deviation, 6.0);
  policy.max_deviation = 2.5;  // set: kept
  FillPolicyDefaults(policy);
  EXPECT_EQ(policy.max_deviation, 2.5);
  EXPECT_TRUE(ValidatePolicy(policy).ok());
}

TEST(ValidatePolicy, RejectsNegativeMaxDeviation) {
  Policy policy;
  policy.max_deviation = -1;
  EXPECT_EQ(PolicyError(policy), "max_deviation must be greater than 0, found -1");
  policy.max_deviation = std::numeric_limits<double>::infinity();
  EXPECT_EQ(PolicyError(policy), "max_deviation must be greater than 0, found inf");
}

TEST(ValidatePolicy, RejectsIrThresholdBeyondSensorRange) {
  Policy policy;
  policy.ir_obstruction_threshold = 13;
  EXPECT_EQ(PolicyError(policy), "ir_obstruction_threshold must be in (0, 12], found 13");
}

TEST(ValidatePolicy, RejectsNotANumber) {
  Policy policy;
  policy.heartbeat_timeout_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(PolicyError(policy), "heartbeat_timeout_s must be greater than 0, found nan");
}

}  // namespace
}  // namespace valet
