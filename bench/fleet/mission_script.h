// The seeded random script every strategy replays: for car c, mission m and
// attempt a, the same stream of draws (dwell before the mission, which free
// spot to take, the time to clear each vertex, obstructions). Streams are
// keyed by (seed, car, mission, attempt), so a strategy that plans a longer
// path or retries a mission does not shift any other car's script.
#ifndef VALET_BENCH_FLEET_MISSION_SCRIPT_H_
#define VALET_BENCH_FLEET_MISSION_SCRIPT_H_

#include <cstdint>

namespace valet::bench {

struct ScriptParams {
  std::uint64_t seed = 1;
  int missions_per_car = 8;
  double speed = 10.0;                          // sim units per second along an edge
  double clear_min_s = 0.5, clear_max_s = 2.0;  // leaving a vertex's radius
  double obstruction_per_step = 0.02;           // chance of stopping before a step
  double obstruction_min_s = 2.0, obstruction_max_s = 8.0;  // below the lot's timeout: the car waits
  double dwell_min_s = 0.0, dwell_max_s = 20.0; // parked before each mission
  double tow_s = 60.0;                          // deadlock rescue: tow the victim back (see fleet_sim.h)
};

// SplitMix64: tiny, and identical on every platform (no std distributions).
class ScriptStream {
 public:
  ScriptStream(std::uint64_t seed, int car, int mission, int attempt);
  std::uint64_t Next();
  double Uniform(double lo, double hi);  // [lo, hi)
  bool Chance(double p);

 private:
  std::uint64_t state_;
};

}  // namespace valet::bench

#endif  // VALET_BENCH_FLEET_MISSION_SCRIPT_H_
