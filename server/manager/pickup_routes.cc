#include "server/manager/pickup_routes.h"

#include "server/planner/distances.h"

namespace valet {

PickupRoutes::PickupRoutes(const Lot& lot, const std::set<VertexId>& held)
    : lot_(lot), held_(held.begin(), held.end()) {}

const PickupRoutes::Table& PickupRoutes::TableFor(VertexId to) {
  auto it = tables_.find(to);
  if (it == tables_.end()) {
    it = tables_.emplace(to, Table{DistancesTo(lot_, to, held_), DistancesTo(lot_, to)}).first;
  }
  return it->second;
}

double PickupRoutes::Cost(VertexId from, VertexId to) {
  const std::size_t index = lot_.IndexOf(from);
  if (index == Lot::kNoIndex || lot_.IndexOf(to) == Lot::kNoIndex) return kNoRoute;
  const Table& table = TableFor(to);
  if (table.around[index] != kNoRoute) return table.around[index];
  return 2 * table.through[index];
}

}  // namespace valet
