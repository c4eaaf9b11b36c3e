#include "client/control_law.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace valet::car {
namespace {

bool PositiveFinite(double v) { return std::isfinite(v) && v > 0; }

Status NotPositive(std::string_view law, std::string_view gain, double value) {
  return Status::InvalidArgument(std::string(law) + " law: " + std::string(gain) +
                                 " must be positive and finite, got " + std::to_string(value));
}

// Scales both wheels down by the same factor when either exceeds the limit.
WheelSpeeds Clip(double left, double right, double limit) {
  const double biggest = std::max(std::abs(left), std::abs(right));
  if (biggest <= limit) return {left, right};
  const double k = limit / biggest;
  return {left * k, right * k};
}

double Bearing(const Eigen::Vector2d& from, const Eigen::Vector2d& to) {
  const Eigen::Vector2d d = to - from;
  return std::atan2(d.y(), d.x());
}

}  // namespace

double WrapAngle(double angle_rad) {
  double a = std::remainder(angle_rad, 2 * std::numbers::pi);  // [−π, π]
  if (a <= -std::numbers::pi) a += 2 * std::numbers::pi;
  return a;
}

Result<PaperLaw> PaperLaw::Create(PaperGains gains) {
  if (!PositiveFinite(gains.speed_per_s)) return NotPositive("paper", "speed_per_s", gains.speed_per_s);
  if (!PositiveFinite(gains.max_wheel_speed_per_s)) {
    return NotPositive("paper", "max_wheel_speed_per_s", gains.max_wheel_speed_per_s);
  }
  return PaperLaw(gains);
}

WheelSpeeds PaperLaw::Step(const Eigen::Vector2d& position, double heading_rad,
                           const Steer& steer) const {
  const double beta = Bearing(position, steer.target);
  const double delta = gains_.sign == AngleSign::kFixedForCcw ? WrapAngle(beta - heading_rad)
                                                              : WrapAngle(heading_rad - beta);
  const double s_x = gains_.speed_per_s * std::cos(delta);
  const double s_y = gains_.speed_per_s * std::sin(delta);
  return Clip(s_x - s_y, s_x + s_y, gains_.max_wheel_speed_per_s);
}

Result<HeadingLaw> HeadingLaw::Create(HeadingGains g) {
  if (!PositiveFinite(g.cruise_speed_per_s)) {
    return NotPositive("heading", "cruise_speed_per_s", g.cruise_speed_per_s);
  }
  if (!PositiveFinite(g.heading_gain_per_s)) {
    return NotPositive("heading", "heading_gain_per_s", g.heading_gain_per_s);
  }
  if (!(g.turn_in_place_above_rad > 0 && g.turn_in_place_above_rad < std::numbers::pi)) {
    return Status::InvalidArgument("heading law: turn_in_place_above_rad must be in (0, pi), got " +
                                   std::to_string(g.turn_in_place_above_rad));
  }
  if (!PositiveFinite(g.slow_radius)) return NotPositive("heading", "slow_radius", g.slow_radius);
  if (!(g.min_speed_fraction >= 0 && g.min_speed_fraction <= 1)) {
    return Status::InvalidArgument("heading law: min_speed_fraction must be in [0, 1], got " +
                                   std::to_string(g.min_speed_fraction));
  }
  if (!PositiveFinite(g.wheel_base)) return NotPositive("heading", "wheel_base", g.wheel_base);
  if (!PositiveFinite(g.max_wheel_speed_per_s)) {
    return NotPositive("heading", "max_wheel_speed_per_s", g.max_wheel_speed_per_s);
  }
  return HeadingLaw(g);
}

WheelSpeeds HeadingLaw::Step(const Eigen::Vector2d& position, double heading_rad,
                             const Steer& steer) const {
  const double delta = WrapAngle(Bearing(position, steer.target) - heading_rad);
  const double cos_theta = std::cos(gains_.turn_in_place_above_rad);
  const double alignment = std::max(0.0, (std::cos(delta) - cos_theta) / (1 - cos_theta));
  double slow = 1;
  if (steer.stop_at_target) {
    const double distance = (steer.target - position).norm();
    slow = std::clamp(distance / gains_.slow_radius, gains_.min_speed_fraction, 1.0);
  }
  const double v = gains_.cruise_speed_per_s * alignment * slow;
  const double omega = gains_.heading_gain_per_s * delta;
  const double half_turn = omega * gains_.wheel_base / 2;
  return Clip(v - half_turn, v + half_turn, gains_.max_wheel_speed_per_s);
}

Result<std::unique_ptr<ControlLaw>> MakeControlLaw(std::string_view name, double cruise_speed_per_s,
                                                   double max_wheel_speed_per_s) {
  if (name == "paper") {
    VALET_ASSIGN_OR_RETURN(auto law,
                           PaperLaw::Create({.speed_per_s = cruise_speed_per_s,
                                             .max_wheel_speed_per_s = max_wheel_speed_per_s}));
    return std::unique_ptr<ControlLaw>(std::make_unique<PaperLaw>(law));
  }
  if (name == "heading") {
    VALET_ASSIGN_OR_RETURN(auto law,
                           HeadingLaw::Create({.cruise_speed_per_s = cruise_speed_per_s,
                                               .max_wheel_speed_per_s = max_wheel_speed_per_s}));
    return std::unique_ptr<ControlLaw>(std::make_unique<HeadingLaw>(law));
  }
  return Status::InvalidArgument("unknown control law '" + std::string(name) +
                                 "'; known: heading (default), paper");
}

}  // namespace valet::car
