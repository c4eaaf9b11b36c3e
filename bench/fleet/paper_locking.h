// The paper's ways of locking vertices, as one configurable strategy over a
// table of per-vertex FIFO locks (a mutex per vertex, as in its C# code):
//
//   variant-4    lock every vertex of the path in id order (Coffman), then
//                drive; release them all when the mission ends (section 5.3.4)
//   csharp       lock every vertex in id order, then drive; release each one
//                when the car has left it (section 6.1)
//   semaphore    one car at a time acquires: a global FIFO semaphore around
//                locking the path in path order; release each one when left
//                (section 4.3)
//   next-vertex  hold the vertex you stand on, lock only the next one
//                (the intuition of figure 5/6): deadlock-prone
//
// Waiting cars hold what they have locked so far (hold-and-wait); only the
// order of acquisition or the semaphore keeps the first three out of cycles.
#ifndef VALET_BENCH_FLEET_PAPER_LOCKING_H_
#define VALET_BENCH_FLEET_PAPER_LOCKING_H_

#include <deque>
#include <memory>
#include <optional>
#include <set>
#include <vector>

#include "bench/fleet/strategy.h"

namespace valet::bench {

struct PaperLocking {
  enum class Scope { kWholePath, kNextVertex } scope = Scope::kWholePath;
  enum class Order { kById, kPathOrder } order = Order::kById;
  enum class ReleaseAt { kMissionEnd, kLeaving } release = ReleaseAt::kLeaving;
  bool global_semaphore = false;
  std::string name;

  static PaperLocking Variant4();
  static PaperLocking CSharp();
  static PaperLocking Semaphore();
  static PaperLocking NextVertex();
};

std::unique_ptr<Strategy> MakePaperStrategy(const PaperLocking& locking, const Lot& lot,
                                            int cars, FleetWorld& world);

}  // namespace valet::bench

#endif  // VALET_BENCH_FLEET_PAPER_LOCKING_H_
