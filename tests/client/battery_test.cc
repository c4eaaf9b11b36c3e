#include <gtest/gtest.h>

#include "client/battery.h"

namespace valet::car {
namespace {

TEST(Battery, DrainsWithDistanceAndReportsEachStep) {
  auto b = Battery::Create({.level = 0.5, .drain_per_unit = 0.001, .report_step = 0.01});
  ASSERT_TRUE(b.ok());
  EXPECT_FALSE(b->Step(5, 1).report) << "0.005 is less than a step";
  const BatteryTick t = b->Step(5, 1);
  ASSERT_TRUE(t.report);
  EXPECT_NEAR(*t.report, 0.49, 1e-12);
  EXPECT_FALSE(b->Step(0, 100).report) << "standing still costs nothing";
  EXPECT_NEAR(b->level(), 0.49, 1e-12);
}

TEST(Battery, ChargesOnlyWhenToldAndStopsAtTheThreshold) {
  auto b = Battery::Create({.level = 0.8, .drain_per_unit = 0, .charge_per_s = 0.05,
                            .report_step = 0.01, .charged_threshold = 0.9});
  ASSERT_TRUE(b.ok());
  b->Step(0, 10);
  EXPECT_NEAR(b->level(), 0.8, 1e-12);
  b->StartCharging();
  const BatteryTick half = b->Step(0, 1);
  EXPECT_NEAR(b->level(), 0.85, 1e-12);
  EXPECT_TRUE(half.report);
  EXPECT_FALSE(half.charged);
  const BatteryTick full = b->Step(0, 5);
  EXPECT_TRUE(full.charged);
  EXPECT_NEAR(b->level(), 0.9, 1e-12);
  EXPECT_FALSE(b->charging());
  EXPECT_FALSE(b->Step(0, 5).charged) << "reported once";
}

TEST(Battery, ReportsEmptyOnce) {
  auto b = Battery::Create({.level = 0.01, .drain_per_unit = 0.001});
  ASSERT_TRUE(b.ok());
  const BatteryTick t = b->Step(20, 1);
  EXPECT_TRUE(t.emptied);
  EXPECT_EQ(b->level(), 0);
  EXPECT_FALSE(b->Step(20, 1).emptied);
}

TEST(Battery, SettingsAreChecked) {
  EXPECT_FALSE(Battery::Create({.level = 1.5}).ok());
  EXPECT_FALSE(Battery::Create({.level = 1, .drain_per_unit = -1}).ok());
  EXPECT_FALSE(Battery::Create({.level = 1, .drain_per_unit = 0, .charge_per_s = 0}).ok());
}

}  // namespace
}  // namespace valet::car
