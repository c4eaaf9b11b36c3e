// The dss text protocol (sim_adapter/README.md, "Protocol as
// implemented"): message types and
// their parse/format functions. No networking here; see message_assembler.h
// for turning a byte stream into messages.
//
// Wire format. Every message ends with '\n' (a preceding '\r' is tolerated);
// fields are separated by any run of spaces or tabs.
//
//   sim -> client   poses N  id x y angle ir_fl ir_ffl ir_ffr ir_fr  ...(N times)
//   client -> sim   set K    id left right r g b                     ...(K times)
//
// Each may arrive either on one line (the form of the paper's appendix A,
// which valet-sim sends) or as the header line `poses N` / `set K` followed by
// one line per robot. Both are accepted.
//
// Extensions spoken only by valet-sim, for tests (no car may depend on them):
//   client -> sim   place ID X Y ANGLE | obstacle X Y | obstacle off |
//                   pause | resume | stats
//   sim -> client   stats min_distance D contacts C ticks T
#ifndef VALET_SIM_ADAPTER_PROTOCOL_H_
#define VALET_SIM_ADAPTER_PROTOCOL_H_

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "common/status.h"

namespace valet::dss {

// IR readings are distances from the robot's rim, 0..kIrRange; kIrRange means
// "nothing seen".
inline constexpr double kIrRange = 12.0;
// A count above this is treated as garbage rather than allocated for.
inline constexpr int kMaxRobotsPerMessage = 1024;

// Indices into IrReadings, in wire order.
enum IrSensor : int {
  kFrontLeft = 0,        // +45° from the heading
  kFrontFrontLeft = 1,   // +18°
  kFrontFrontRight = 2,  // -18°
  kFrontRight = 3,       // -45°
};
using IrReadings = std::array<double, 4>;

struct RobotPose {
  int id = 0;
  double x = 0;          // Enki cm, origin at a corner of the arena, y up
  double y = 0;
  double angle_rad = 0;  // counter-clockwise from +x, normalised to [0, 2π)
  IrReadings ir = {kIrRange, kIrRange, kIrRange, kIrRange};
  bool operator==(const RobotPose&) const = default;
};

struct Poses {
  std::vector<RobotPose> robots;  // ids unique, in the order received
  // nullptr when `id` is not listed.
  const RobotPose* Find(int id) const;
  bool operator==(const Poses&) const = default;
};

struct Leds {
  bool red = false;
  bool green = false;
  bool blue = false;
  bool operator==(const Leds&) const = default;
};

struct WheelCommand {
  int id = 0;
  double left = 0;   // wheel speeds, arena units per second in valet-sim
  double right = 0;
  Leds leds;
  bool operator==(const WheelCommand&) const = default;
};

struct SetCommand {
  std::vector<WheelCommand> commands;  // ids unique
  bool operator==(const SetCommand&) const = default;
};

// --- valet-sim test extensions ---------------------------------------------
struct PlaceCommand {
  int id = 0;
  double x = 0;
  double y = 0;
  double angle_rad = 0;  // normalised
  bool operator==(const PlaceCommand&) const = default;
};
// `obstacle X Y` puts the hidden obstruction robot there; `obstacle off`
// removes it from the arena.
struct ObstacleCommand {
  bool present = false;
  double x = 0;
  double y = 0;
  bool operator==(const ObstacleCommand&) const = default;
};
struct PauseCommand {
  bool operator==(const PauseCommand&) const = default;
};
struct ResumeCommand {
  bool operator==(const ResumeCommand&) const = default;
};
struct StatsRequest {
  bool operator==(const StatsRequest&) const = default;
};
struct StatsReport {
  double min_distance = 0;  // between robot centres so far; +inf with fewer than two robots
  int64_t contacts = 0;
  int64_t ticks = 0;
  bool operator==(const StatsReport&) const = default;
};

// What valet-sim accepts from a client, and what a client receives.
using ClientMessage = std::variant<SetCommand, PlaceCommand, ObstacleCommand, PauseCommand,
                                   ResumeCommand, StatsRequest>;
using ServerMessage = std::variant<Poses, StatsReport>;

// Maps any finite angle into [0, 2π).
double NormaliseAngle(double angle_rad);

// Each parser takes one whole message (as produced by MessageAssembler, or
// any text holding exactly one message, with or without its final newline).
// On error the Status (INVALID_ARGUMENT) names the line or robot and what was
// wrong; nothing is returned half-parsed.
Result<Poses> ParsePoses(std::string_view message);
Result<SetCommand> ParseSet(std::string_view message);
Result<StatsReport> ParseStats(std::string_view message);
Result<ServerMessage> ParseServerMessage(std::string_view message);
Result<ClientMessage> ParseClientMessage(std::string_view message);

// Formatters write one line ending in '\n'. Numbers use the shortest text
// that parses back to the same double, so a formatted message round-trips.
std::string FormatPoses(const Poses& poses);
std::string FormatSet(const SetCommand& set);
std::string FormatStats(const StatsReport& stats);
std::string FormatClientMessage(const ClientMessage& message);

}  // namespace valet::dss

#endif  // VALET_SIM_ADAPTER_PROTOCOL_H_
