// How a fleet strategy decides who may drive where. The simulator (fleet_sim)
// moves the cars and asks the strategy at three points; the strategy answers
// now (true) or later, by calling FleetWorld::Resume for the car.
//
// A car always holds the vertex it stands on, in every strategy: a vertex is
// physical (the paper's figure 8), so no strategy may let a second car onto it.
#ifndef VALET_BENCH_FLEET_STRATEGY_H_
#define VALET_BENCH_FLEET_STRATEGY_H_

#include <string>
#include <vector>

#include "server/lot/lot.h"

namespace valet::bench {

class FleetWorld {
 public:
  virtual ~FleetWorld() = default;
  // A car the strategy kept waiting may go on (scheduled, not run inline).
  virtual void Resume(int car) = 0;
  // A wait-for cycle among cars; the simulator rescues one of them.
  virtual void Deadlock(const std::vector<int>& cycle) = 0;
};

class Strategy {
 public:
  virtual ~Strategy() = default;
  virtual std::string name() const = 0;

  // The car enters the lot standing on `vertex` (before any mission).
  virtual void Join(int car, VertexId vertex) = 0;
  // The car wants to drive `path` (path[0] where it stands). True: go now.
  virtual bool Start(int car, const std::vector<VertexId>& path) = 0;
  // Before driving from the vertex it stands on to `next`. True: go now.
  virtual bool Enter(int car, VertexId next) = 0;
  // The car has left `vertex`'s radius.
  virtual void Left(int car, VertexId vertex) = 0;
  // The car is within `vertex`'s radius. `target`: the mission is done.
  virtual void Arrived(int car, VertexId vertex, bool target) = 0;
  // Rescue: the car is towed off the lot (it holds nothing and waits for
  // nothing afterwards) and later put back on `vertex` (Rejoin).
  virtual void Abort(int car) = 0;
  virtual void Rejoin(int car, VertexId vertex) = 0;
  // Wait-for cycles the strategy itself reported (the Valet ledger's
  // invariant 8); the lock strategies report through FleetWorld::Deadlock.
  virtual int reported_deadlocks() const { return 0; }
};

}  // namespace valet::bench

#endif  // VALET_BENCH_FLEET_STRATEGY_H_
