// The obstruction watch with an injected clock: stop on the same tick,
// hysteresis on clearing, escalation warning → urgent → critical.
#include <gtest/gtest.h>

#include "client/obstruction_watch.h"

namespace valet::car {
namespace {

using std::chrono::milliseconds;

constexpr dss::IrReadings kClear = {12, 12, 12, 12};

dss::IrReadings Front(double reading) { return {12, reading, 12, 12}; }

class WatchTest : public ::testing::Test {
 protected:
  ObstructionWatch Make() {
    ObstructionConfig c;
    c.ir_threshold = 4;
    c.urgent_after = milliseconds(3000);
    c.critical_after = milliseconds(10000);
    c.clear_margin = 1;
    c.clear_hold = milliseconds(300);
    auto w = ObstructionWatch::Create(c);
    EXPECT_TRUE(w.ok());
    return *w;
  }
  SteadyTime At(int ms) const { return t0_ + milliseconds(ms); }
  SteadyTime t0_ = SteadyTime{} + std::chrono::hours(1);
};

TEST_F(WatchTest, AnyFrontReadingBelowThresholdStopsOnTheSameTick) {
  for (int sensor = 0; sensor < 4; ++sensor) {
    ObstructionWatch w = Make();
    EXPECT_FALSE(w.Step(kClear, At(0)).obstructed);
    dss::IrReadings ir = kClear;
    ir[static_cast<std::size_t>(sensor)] = 3.9;
    const ObstructionTick t = w.Step(ir, At(100));
    EXPECT_TRUE(t.obstructed) << "sensor " << sensor;
    ASSERT_TRUE(t.report);
    EXPECT_FALSE(t.report->cleared);
    EXPECT_EQ(t.report->level, Level::kWarning);
  }
  ObstructionWatch w = Make();
  EXPECT_FALSE(w.Step(Front(4.0), At(0)).obstructed) << "at the threshold is not below it";
}

TEST_F(WatchTest, ClearsOnlyAboveTheMarginForTheHoldTimeWithTheDuration) {
  ObstructionWatch w = Make();
  w.Step(Front(2), At(0));
  // Back above the threshold but inside the margin: still obstructed.
  EXPECT_TRUE(w.Step(Front(4.5), At(100)).obstructed);
  EXPECT_TRUE(w.Step(Front(4.9), At(1000)).obstructed);
  // Above the margin, but not yet for the hold time.
  EXPECT_TRUE(w.Step(Front(5.5), At(1100)).obstructed);
  EXPECT_TRUE(w.Step(Front(3.0), At(1300)).obstructed) << "a dip restarts the hold";
  EXPECT_TRUE(w.Step(Front(6), At(1400)).obstructed);
  const ObstructionTick none = w.Step(Front(6), At(1600));
  EXPECT_TRUE(none.obstructed);
  EXPECT_FALSE(none.report);
  const ObstructionTick clear = w.Step(Front(6), At(1700));
  EXPECT_FALSE(clear.obstructed);
  ASSERT_TRUE(clear.report);
  EXPECT_TRUE(clear.report->cleared);
  EXPECT_EQ(clear.report->duration, milliseconds(1700));
  EXPECT_NE(clear.report->Describe().find("1.7 s"), std::string::npos) << clear.report->Describe();
}

TEST_F(WatchTest, EscalatesToUrgentThenCriticalOnceEach) {
  ObstructionWatch w = Make();
  std::vector<Level> reported;
  for (int ms = 0; ms <= 12000; ms += 100) {
    const ObstructionTick t = w.Step(Front(1), At(ms));
    EXPECT_TRUE(t.obstructed);
    if (t.report) {
      reported.push_back(t.report->level);
      if (t.report->level == Level::kUrgent) {
        EXPECT_EQ(ms, 3000);
      }
      if (t.report->level == Level::kCritical) {
        EXPECT_EQ(ms, 10000);
      }
    }
  }
  EXPECT_EQ(reported, (std::vector<Level>{Level::kWarning, Level::kUrgent, Level::kCritical}));
  // The clearance carries the worst level, so the server can lift a fault.
  for (int ms = 12100; ms <= 12500; ms += 100) {
    if (auto t = w.Step(kClear, At(ms)); t.report) {
      EXPECT_TRUE(t.report->cleared);
      EXPECT_EQ(t.report->level, Level::kCritical);
    }
  }
  EXPECT_FALSE(w.obstructed());
}

TEST_F(WatchTest, ResetClearsAnObstructionTheCarNoLongerDrivesInto) {
  ObstructionWatch w = Make();
  EXPECT_FALSE(w.Reset(At(0)));
  w.Step(Front(1), At(0));
  const auto cleared = w.Reset(At(500));
  ASSERT_TRUE(cleared);
  EXPECT_TRUE(cleared->cleared);
  EXPECT_EQ(cleared->duration, milliseconds(500));
  EXPECT_FALSE(w.obstructed());
}

TEST_F(WatchTest, SettingsAreChecked) {
  ObstructionConfig c;
  c.ir_threshold = 0;
  EXPECT_FALSE(ObstructionWatch::Create(c).ok());
  c.ir_threshold = 13;
  EXPECT_FALSE(ObstructionWatch::Create(c).ok());
  c = {};
  c.clear_margin = -1;
  EXPECT_FALSE(ObstructionWatch::Create(c).ok());
}

}  // namespace
}  // namespace valet::car
