// `valet-bench lotday`: a parking day in simulated time over the real ledger
// and the real parking manager (day_sim.h), measuring what customers wait —
// at the entrance, and from asking for their car to its hand-over — with
// the manager's pick-up policies side by side on the same seeded script.
#ifndef VALET_BENCH_LOTDAY_LOTDAY_BENCH_H_
#define VALET_BENCH_LOTDAY_LOTDAY_BENCH_H_

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

namespace valet::bench {

struct LotdayOptions {
  std::vector<std::string> lots = {"gen-200-3bays"};
  std::vector<int> cars = {100};                     // day: expected users; rush: cars parked
  std::vector<std::string> scenarios = {"day", "rush"};
  std::vector<std::string> policies = {"baseline", "nearest"};
  double hours = 14.0;           // the day's length from 06:00
  std::uint64_t seed = 1;
  double speed = 2.0;            // sim units/s; 0: the lot's max_wheel_speed
  double charge_per_hour = 0.5;  // battery fraction per hour on a charger
  double any_share = 0.2;        // pick-up requests for "any" car
  double rush_per_hour = 360;    // rush: pick-up requests per hour
  std::string svg;               // where the plot goes
  std::string dir;               // scratch databases
};

// Returns 0; 1 when a cell failed, its model saw an error, or pick-ups were
// still unserved when it gave up draining.
int RunLotdayBench(const LotdayOptions& options, std::ostream& out);

}  // namespace valet::bench

#endif  // VALET_BENCH_LOTDAY_LOTDAY_BENCH_H_
