// Control laws: pure step functions from the robot's pose and a target point
// to wheel speeds (client/README.md, "Control laws,
// measured"). Conventions are Enki's: sim
// units (cm), y up, heading counter-clockwise from +x. A differential drive
// turns at ω = (right − left) / wheel_base and moves at v = (left + right) / 2.
//
// PaperLaw (section 5.5), with the sign fixed for a counter-clockwise angle:
//   β = atan2(y_t − y_c, x_t − x_c),  δ = wrap(β − α)      (paper: α − β)
//   left = s·cos δ − s·sin δ,  right = s·cos δ + s·sin δ
// As printed (δ = α − β) the law turns a CCW robot away from its target;
// AngleSign::kAsPrinted keeps that form so a test can show it.
//
// HeadingLaw (the default): turn toward the target at ω = k·δ; drive at
//   v = cruise · max(0, (cos δ − cos θ) / (1 − cos θ)) · slow(d)
// so the speed falls with cos δ and is zero (turn in place) for |δ| ≥ θ;
// slow(d) = clamp(d / slow_radius, min_fraction, 1) near a target the robot
// stops at, 1 at targets it drives through.
//
// Both clip the wheels to ±max_wheel_speed keeping their ratio, so the
// curvature asked for is the curvature driven.
#ifndef VALET_CLIENT_CONTROL_LAW_H_
#define VALET_CLIENT_CONTROL_LAW_H_

#include <Eigen/Core>
#include <memory>
#include <string>
#include <string_view>

#include "common/status.h"

namespace valet::car {

struct WheelSpeeds {
  double left_per_s = 0;   // sim units per second
  double right_per_s = 0;
};

// Where to go, and whether to come to rest there (the end of a grant) or
// drive through (an intermediate vertex).
struct Steer {
  Eigen::Vector2d target = Eigen::Vector2d::Zero();
  bool stop_at_target = true;
};

// Maps any finite angle into (−π, π].
double WrapAngle(double angle_rad);

class ControlLaw {
 public:
  virtual ~ControlLaw() = default;
  virtual std::string_view name() const = 0;
  // REQUIRES: finite position and heading.
  virtual WheelSpeeds Step(const Eigen::Vector2d& position, double heading_rad,
                           const Steer& steer) const = 0;
};

enum class AngleSign { kFixedForCcw, kAsPrinted };

struct PaperGains {
  double speed_per_s = 10;        // s: the speed the law is written for
  double max_wheel_speed_per_s = 20;
  AngleSign sign = AngleSign::kFixedForCcw;
};

class PaperLaw final : public ControlLaw {
 public:
  // INVALID_ARGUMENT naming the gain when one is not positive and finite.
  static Result<PaperLaw> Create(PaperGains gains);
  std::string_view name() const override { return "paper"; }
  WheelSpeeds Step(const Eigen::Vector2d& position, double heading_rad,
                   const Steer& steer) const override;

 private:
  explicit PaperLaw(PaperGains gains) : gains_(gains) {}
  PaperGains gains_;
};

struct HeadingGains {
  double cruise_speed_per_s = 10;
  double heading_gain_per_s = 5;          // k: ω = k·δ, rad/s per rad
  double turn_in_place_above_rad = 1.0;   // θ: no forward speed at |δ| ≥ θ; in (0, π)
  double slow_radius = 3;                 // sim units: slow down inside this when stopping
  double min_speed_fraction = 0.5;        // of cruise, so the last units do not take forever; [0, 1]
  double wheel_base = 5.3;                // sim units (valet-sim; Enki's e-puck: 5.1)
  double max_wheel_speed_per_s = 20;
};

class HeadingLaw final : public ControlLaw {
 public:
  // INVALID_ARGUMENT naming the gain and its allowed range.
  static Result<HeadingLaw> Create(HeadingGains gains);
  std::string_view name() const override { return "heading"; }
  WheelSpeeds Step(const Eigen::Vector2d& position, double heading_rad,
                   const Steer& steer) const override;

 private:
  explicit HeadingLaw(HeadingGains gains) : gains_(gains) {}
  HeadingGains gains_;
};

// "paper" or "heading" with the given cruise speed and wheel limit;
// INVALID_ARGUMENT names the known laws.
Result<std::unique_ptr<ControlLaw>> MakeControlLaw(std::string_view name, double cruise_speed_per_s,
                                                   double max_wheel_speed_per_s);

}  // namespace valet::car

#endif  // VALET_CLIENT_CONTROL_LAW_H_
