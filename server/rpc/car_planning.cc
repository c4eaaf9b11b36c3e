#include "server/rpc/car_planning.h"

#include "server/planner/planner.h"

namespace valet::rpc {

bool StandsOnRather(const HoldRecord& h, const HoldRecord* latest, VertexId hint) {
  if (h.kind != HoldKind::kOccupied) return false;
  return latest == nullptr || h.since_seq > latest->since_seq ||
         (h.since_seq == latest->since_seq && h.vertex_id == hint);
}

Result<VertexId> StandingVertex(const LedgerSnapshot& snapshot, const std::string& car,
                                VertexId hint) {
  const HoldRecord* latest = nullptr;
  for (const HoldRecord& h : snapshot.holds) {
    if (h.holder == car && StandsOnRather(h, latest, hint)) latest = &h;
  }
  if (latest == nullptr) {
    return Status::FailedPrecondition(car + " occupies no vertex; it must reopen Fleet.Drive "
                                            "from the vertex it stands on");
  }
  return latest->vertex_id;
}

Result<std::vector<VertexId>> PlanForCar(const Lot& lot, const LedgerSnapshot& snapshot,
                                         const std::string& car, VertexId from, VertexId target) {
  if (!lot.Contains(target)) {
    return Status::InvalidArgument("unknown target vertex " + std::to_string(target) +
                                   " in lot '" + lot.name() + "'");
  }
  PlanOptions options;
  for (const HoldRecord& h : snapshot.holds) {
    // The car's own vertices in doubt are avoided like anyone's: a robot may
    // stand there, and the ledger refuses a path through them (rules.h, P3).
    const bool own_doubt = h.holder == car && h.kind == HoldKind::kQuarantined;
    if ((h.holder == car && !own_doubt) || h.vertex_id == target ||
        h.kind == HoldKind::kReserved) {
      continue;
    }
    options.avoid.insert(h.vertex_id);
  }
  auto path = PlanPath(lot, from, target, options);
  if (!path.ok() && path.status().code() == Code::kFailedPrecondition && !options.avoid.empty()) {
    path = PlanPath(lot, from, target);
  }
  if (!path.ok()) return path.status();
  if (path->size() < 2) {
    // The request is well formed; where the car stands now makes it moot.
    return Status::FailedPrecondition(car + " already stands on target " +
                                      std::to_string(target) + "; choose another target");
  }
  return path;
}

}  // namespace valet::rpc
