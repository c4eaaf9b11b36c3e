// What a car's drive to a pick-up vertex costs, to choose among cars
// (PickupPolicy::kNearest). One search per pick-up vertex asked about, on
// the lot as one LotView saw it, so a decision over hundreds of ready cars
// costs a few searches, not one per car.
#ifndef VALET_SERVER_MANAGER_PICKUP_ROUTES_H_
#define VALET_SERVER_MANAGER_PICKUP_ROUTES_H_

#include <map>
#include <set>
#include <unordered_set>
#include <utility>
#include <vector>

#include "server/lot/lot.h"

namespace valet {

class PickupRoutes {
 public:
  // `held`: every vertex someone holds (LotView::held). `lot` must outlive it.
  PickupRoutes(const Lot& lot, const std::set<VertexId>& held);

  // The length of the drive from `from` to `to` around the vertices others
  // hold. Where cars stand in every way, the drive through them, doubled:
  // the car would wait behind them for as long again (a guess, but one that
  // ranks a car that can drive now first). kNoRoute when the lot does not
  // connect them at all.
  double Cost(VertexId from, VertexId to);

 private:
  struct Table {
    std::vector<double> around;   // DistancesTo avoiding `held`
    std::vector<double> through;  // DistancesTo on the empty lot
  };
  const Table& TableFor(VertexId to);

  const Lot& lot_;
  std::unordered_set<VertexId> held_;
  std::map<VertexId, Table> tables_;
};

}  // namespace valet

#endif  // VALET_SERVER_MANAGER_PICKUP_ROUTES_H_
