#include "server/manager/car_phase.h"

namespace valet {

std::string_view PhaseName(Phase phase) {
  switch (phase) {
    case Phase::kIdle: return "idle";
    case Phase::kAwaitingSpace: return "awaiting_space";
    case Phase::kToCharging: return "to_charging";
    case Phase::kCharging: return "charging";
    case Phase::kCharged: return "charged";
    case Phase::kToParking: return "to_parking";
    case Phase::kParked: return "parked";
    case Phase::kToPickup: return "to_pickup";
    case Phase::kHandedOver: return "handed_over";
  }
  return "unknown";
}

std::optional<Phase> ParsePhase(std::string_view name) {
  for (Phase p : {Phase::kIdle, Phase::kAwaitingSpace, Phase::kToCharging, Phase::kCharging,
                  Phase::kCharged, Phase::kToParking, Phase::kParked, Phase::kToPickup,
                  Phase::kHandedOver}) {
    if (PhaseName(p) == name) return p;
  }
  return std::nullopt;
}

}  // namespace valet
