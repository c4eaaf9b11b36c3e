// The simulated arena: differential-drive e-puck-like robots, a hidden
// obstruction robot, walls, contacts and IR sensors. Pure and single-threaded:
// time only moves when Step(dt) is called, so the same commands give the same
// trajectory whatever the wall-clock tick rate.
//
// Kinematics: v = (left + right) / 2, ω = (right − left) / wheel_base, wheel
// speeds in arena units per second clipped to ±max_speed, integrated exactly
// along the arc in substeps of at most kSubstepS. After every substep
// overlaps are pushed apart (robot–robot symmetrically, robot–obstruction and
// robot–wall entirely on the robot), so no robot passes through another or a
// wall. A contact is counted once when it begins (a pair or a robot and the
// walls were apart the tick before), not once per tick it lasts.
//
// IR: four rays from the rim at +45°, +18°, −18°, −45° off the heading read
// the distance to the nearest other robot, the obstruction or a wall, capped
// at ir_range (= nothing seen).
#ifndef VALET_SIM_ADAPTER_SIM_WORLD_H_
#define VALET_SIM_ADAPTER_SIM_WORLD_H_

#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "common/status.h"
#include "sim_adapter/protocol.h"
#include "sim_adapter/sim/geometry.h"

namespace valet::sim {

struct WorldConfig {
  double arena_size = 100;    // square, walls on all four sides
  double robot_radius = 3.7;  // e-puck
  double wheel_base = 5.3;
  double max_speed = 20;      // wheel commands are clipped to ±max_speed
  double ir_range = dss::kIrRange;
  double watchdog_s = 0;      // > 0: a robot with no command for this long stops
};

struct RobotState {
  Pose2 pose;
  double left = 0;  // wheel speeds in effect (already clipped)
  double right = 0;
  dss::Leds leds;
  double since_command_s = 0;  // simulated time since its last command
};

struct WorldStats {
  // Smallest distance between two robot centres after any tick so far.
  double min_distance = std::numeric_limits<double>::infinity();
  int64_t contacts = 0;
  int64_t ticks = 0;
};

class World {
 public:
  static constexpr double kSubstepS = 0.01;
  // Overlap left after contact resolution stays below this.
  static constexpr double kOverlapTolerance = 1e-6;

  // One robot per spawn pose, ids 0..n-1. INVALID_ARGUMENT when the config is
  // not physical or a spawn pose does not fit in the arena.
  static Result<World> Create(WorldConfig config, const std::vector<Pose2>& spawn);

  // The wheel speeds and LEDs of command.id until the next command. Speeds
  // are clipped. NOT_FOUND for an unknown robot.
  Status Command(const dss::WheelCommand& command);
  // Teleports a robot; its wheel command is kept. INVALID_ARGUMENT outside the arena.
  Status Place(int id, Pose2 pose);
  // Puts the obstruction robot at `centre`, or removes it with nullopt.
  Status SetObstruction(std::optional<Vec2> centre);

  // Advances simulated time by dt_s (> 0) and counts one tick.
  void Step(double dt_s);

  // What `poses` reports: every robot except the obstruction, with IR.
  dss::Poses Poses() const;
  dss::IrReadings Ir(int id) const;

  int robot_count() const { return static_cast<int>(robots_.size()); }
  // REQUIRES: 0 <= id < robot_count()
  const RobotState& robot(int id) const { return robots_[static_cast<size_t>(id)]; }
  std::optional<Vec2> obstruction() const { return obstruction_; }
  const WorldStats& stats() const { return stats_; }
  const WorldConfig& config() const { return config_; }

 private:
  World(WorldConfig config, std::vector<RobotState> robots);
  bool Fits(Vec2 centre) const;
  void Integrate(double dt_s);
  // Pushes overlapping bodies apart; records which pairs touched.
  void ResolveContacts();
  void CountContactOnsets();
  void UpdateMinDistance();
  size_t PairIndex(size_t i, size_t j) const { return i * robots_.size() + j; }

  WorldConfig config_;
  std::vector<RobotState> robots_;
  std::optional<Vec2> obstruction_;
  WorldStats stats_;
  // Contact flags, this tick and the one before: robot pairs (i < j, by
  // PairIndex), robot–wall and robot–obstruction.
  std::vector<bool> pair_touch_, pair_touch_before_;
  std::vector<bool> wall_touch_, wall_touch_before_;
  std::vector<bool> obstruction_touch_, obstruction_touch_before_;
};

}  // namespace valet::sim

#endif  // VALET_SIM_ADAPTER_SIM_WORLD_H_
