// Where a car is in the user story, as the parking manager sees it.
//
//   enters/arrives at drop-off ──► (DropOff decision)
//        battery < low, charger free ──► kToCharging ──arrive──► kCharging
//        else parking free ─────────────► kToParking  ──arrive──► kParked
//        neither free ──────────────────► kAwaitingSpace (retried when a spot frees)
//   kCharging ──battery ≥ charged──► kToPickup (a user waits) | kToParking | kCharged
//   kParked, kCharged (ready) ──pickup──► kToPickup ──arrive──► kHandedOver
//   kHandedOver ──departed pick-up / session closed──► left (forgotten)
//   kIdle: known, but on no mission (entered on a lane, driven by an operator).
#ifndef VALET_SERVER_MANAGER_CAR_PHASE_H_
#define VALET_SERVER_MANAGER_CAR_PHASE_H_

#include <optional>
#include <string_view>

namespace valet {

enum class Phase {
  kIdle,
  kAwaitingSpace,
  kToCharging,
  kCharging,
  kCharged,
  kToParking,
  kParked,
  kToPickup,
  kHandedOver,
};

std::string_view PhaseName(Phase phase);  // "idle", "awaiting_space", "to_charging", ...
std::optional<Phase> ParsePhase(std::string_view name);  // PhaseName's inverse

// Driving to a mission target.
inline bool OnTheWay(Phase p) {
  return p == Phase::kToCharging || p == Phase::kToParking || p == Phase::kToPickup;
}
// Can be sent to pick-up for any user ("ready": parked, or charged and resting).
inline bool Ready(Phase p) { return p == Phase::kParked || p == Phase::kCharged; }

}  // namespace valet

#endif  // VALET_SERVER_MANAGER_CAR_PHASE_H_
