// Car: one valet-car's logic, wiring the session (server), the navigator,
// the obstruction watch, the battery and the control law. Each pose update
// of the own robot is one Tick: commands that arrived since the last tick
// are applied first, so pause, stop and shutdown act on the next tick, and
// the obstruction check runs before the wheels are set, on the same tick.
//
// Before the navigator sees a pose, the corridor watch checks it against
// what the car believes (client/corridor.h). A pose off the corridor, or
// one that jumped, stops the wheels on that tick and raises a CRITICAL
// OFF_PATH; from then on the navigator is frozen (it neither arrives nor
// releases on a pose it cannot trust) and the car drives nowhere until the
// server resyncs it onto a vertex its robot stands on.
//
// Not thread-safe: the control loop owns it; the session hands it events
// through its own queue.
#ifndef VALET_CLIENT_CAR_H_
#define VALET_CLIENT_CAR_H_

#include <memory>
#include <optional>
#include <string>

#include "client/battery.h"
#include "client/control_law.h"
#include "client/corridor.h"
#include "client/lot_map.h"
#include "client/navigator.h"
#include "client/obstruction_watch.h"
#include "client/session.h"
#include "sim_adapter/protocol.h"

namespace valet::car {

struct CarOptions {
  std::string car_id;
  std::string law = "heading";
  double cruise_speed_per_s = 10;
  double battery = 1;
  double charge_per_s = 0.02;
  // While driving (or off the path): 5 a second, the rate an operator's
  // live map (valetctl dashboard) redraws at.
  std::chrono::milliseconds pose_report_every{200};
  // Simulated time between two poses messages (dss and valet-sim: 100 ms,
  // whatever the wall-clock rate): the pose-jump bound scales with it.
  double sim_tick_s = 0.1;
};

class Car {
 public:
  // `first_pose` decides the vertex the car stands on. FAILED_PRECONDITION
  // when the robot is within no vertex's radius; INVALID_ARGUMENT for bad
  // options. REQUIRES: `session` outlives the car.
  // `sequence` numbers the poses message `first_pose` came in (DssLink's
  // snapshot sequence: consecutive messages are one simulator tick apart).
  static Result<std::unique_ptr<Car>> Create(CarOptions options, LotMap lot, Session* session,
                                             const dss::RobotPose& first_pose, SteadyTime now,
                                             std::uint64_t sequence = 0);

  // One control step for a new pose of the own robot, from the poses
  // message numbered `sequence`: the wheel speeds to send.
  WheelSpeeds Tick(const dss::RobotPose& pose, SteadyTime now, std::uint64_t sequence);
  // No pose arrived for a while: apply commands, and report the simulator
  // link lost (once) when `sim_stale`. The wheels cannot be commanded anyway.
  void Idle(SteadyTime now, bool sim_stale);

  // True after shutdown or hand-over: the car stands still for good and the
  // process may exit.
  bool finished() const { return finished_; }
  const Navigator& navigator() const { return navigator_; }
  // Set while the car is off its path (stopped, waiting for a resync).
  const std::optional<OffPath>& off_path() const { return off_path_; }
  double battery() const { return battery_.level(); }

 private:
  Car(CarOptions options, LotMap lot, Session* session, std::unique_ptr<ControlLaw> law,
      ObstructionWatch watch, CorridorWatch corridor, Battery battery);
  void ApplySessionEvents(SteadyTime now);
  void OnCommand(const v1::ServerCommand& command, SteadyTime now);
  void OnWelcome(const v1::Welcome& welcome, SteadyTime now);
  void Drive(const v1::Grant& grant, const std::string& why);
  void HandleNavEvents(const NavTick& nav);
  // The corridor check of this tick; true when the car is (now or still) off its path.
  bool WatchCorridor(const Eigen::Vector2d& position, std::uint64_t sequence);
  void GoOffPath(OffPath off, const std::string& why);
  void ReportOffPath(const std::string& detail);
  void OnResync(const v1::Resync& resync);
  void UpdateHello();
  void WatchObstruction(const dss::RobotPose& pose, bool driving, SteadyTime now, bool* obstructed);
  void StartCharging();
  void WatchHandOver(const Eigen::Vector2d& position);
  void StepBattery(const Eigen::Vector2d& position, SteadyTime now);
  void ReportException(bool cleared, v1::ExceptionLevel level, v1::ExceptionKind kind,
                       const std::string& detail);
  void ReportBattery();
  VertexId WhereAbouts() const;  // for exception reports
  void LogState(const char* state);

  const CarOptions options_;
  LotMap lot_;
  Session* const session_;
  std::unique_ptr<ControlLaw> law_;
  Navigator navigator_;
  ObstructionWatch watch_;
  CorridorWatch corridor_;
  Battery battery_;
  std::optional<OffPath> off_path_;

  std::optional<VertexId> mission_target_;  // a grant's target not yet reached
  // Told hand_over here: the user has the car; it stays connected (holding
  // the pick-up vertex) until the robot has left that vertex's radius, so
  // the next car is not sent onto a vertex this robot still stands on.
  std::optional<VertexId> handed_over_at_;
  // Told to charge on entering a charging target's radius, before coming to
  // rest there (the server acts on the arrival): charging starts at rest.
  bool charge_pending_ = false;
  bool welcomed_ = false;
  bool sim_lost_ = false;
  bool battery_empty_reported_ = false;
  bool finished_ = false;
  std::optional<Eigen::Vector2d> last_position_;
  Eigen::Vector2d position_ = Eigen::Vector2d::Zero();  // the latest pose's
  std::optional<SteadyTime> last_tick_;
  SteadyTime last_pose_report_{};
  bool reported_moving_ = false;  // the last pose sent was of a moving car
  std::string logged_state_;
};

}  // namespace valet::car

#endif  // VALET_CLIENT_CAR_H_
