// The fleet in simulated time: a discrete-event model that moves N cars
// through the same seeded mission script under one Strategy.
//
// The model, the same for every strategy:
//   - Cars start on distinct spots (role vertices). Before each mission a car
//     stays parked for a scripted dwell, then the manager gives it a free
//     spot: a role vertex no car stands on, is bound for, or has on its path
//     (drawn from the free ones with the script's number). A car's start and
//     target stay claimed until its mission ends, and paths are planned
//     (shortest, PlanPath) around other cars' claims, so no strategy ever
//     faces the paper's figure-9 case of a target held by a parked car.
//   - Driving from u to v: the car may leave u once the strategy lets it;
//     it clears u's radius after a scripted time (then Left(u)), and reaches
//     v after a further edge length / speed (then Arrived(v)).
//   - Before a step, the car may meet an obstruction (scripted chance and
//     duration, below the lot's timeout): it stands still, keeping its holds.
//   - Deadlock rescue (only the lock strategies can deadlock): a wait-for
//     cycle is counted; its highest-numbered car is towed off the lot (it
//     drops every lock), returned to its mission's start after tow_s, and
//     retries the mission with a fresh attempt of the script.
//
// Measures: a mission's wait is the time its car stood still waiting for a
// strategy (grant, locks, semaphore), plus tow_s for each rescue; the lower bound of a run is the
// slowest car's scripted time alone on the lot (dwells, clearing, edges and
// obstructions of the missions it did, along the shortest paths, no waits).
#ifndef VALET_BENCH_FLEET_FLEET_SIM_H_
#define VALET_BENCH_FLEET_FLEET_SIM_H_

#include <functional>
#include <memory>
#include <string>

#include "bench/fleet/mission_script.h"
#include "bench/fleet/strategy.h"
#include "server/lot/lot.h"

namespace valet::bench {

struct FleetRun {
  std::string strategy;
  int cars = 0;
  int missions = 0;
  int deadlocks = 0;           // cycles the model rescued
  int ledger_deadlocks = 0;    // cycles the strategy itself reported (Valet's audit)
  int aborted = 0;             // mission attempts towed away
  bool stalled = false;        // nothing left to happen, missions left undone
  double makespan_s = 0;       // simulated
  double lower_bound_s = 0;
  double wait_mean_s = 0;      // per mission
  double wait_max_s = 0;
  double wall_s = 0;           // how long the model took to run

  double missions_per_hour() const { return makespan_s > 0 ? missions / (makespan_s / 3600) : 0; }
  double makespan_ratio() const { return lower_bound_s > 0 ? makespan_s / lower_bound_s : 0; }
};

using StrategyFactory = std::function<std::unique_ptr<Strategy>(FleetWorld&)>;

// Throws std::runtime_error when the model breaks its own rules (a bug).
FleetRun SimulateFleet(const Lot& lot, int cars, const ScriptParams& script,
                       const StrategyFactory& make_strategy);

// Spots cars can park on: at most half the role vertices, so that every car
// can have a start and a target claimed at once.
int FleetCapacity(const Lot& lot);

}  // namespace valet::bench

#endif  // VALET_BENCH_FLEET_FLEET_SIM_H_
