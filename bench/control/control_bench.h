// valet-bench control: pose-to-command reaction time of real valet-car
// processes, measured inside valet-sim (--reaction-log): from the moment the
// simulator queues a `poses` line to a car's connection until that car's
// next `set` arrives — one clock, the simulator's. Cells: 1, 5 and 20 cars
// (with a server and traffic keeping them on missions), at real-time ticks
// (100 ms) and accelerated ones.
#ifndef VALET_BENCH_CONTROL_CONTROL_BENCH_H_
#define VALET_BENCH_CONTROL_CONTROL_BENCH_H_

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

namespace valet::bench {

struct ControlOptions {
  std::vector<int> cars = {1, 5, 20};
  std::vector<double> tick_ms = {100, 25};
  double sim_seconds = 60;      // measured per cell, after warm-up
  double warmup_sim_s = 10;     // traffic runs this long before samples count
  std::string lot = "soak-50";
  std::string out;              // .json report; empty: none
  std::string dir;
  uint32_t seed = 1;
  std::string sim_binary, server_binary, car_binary;
  std::string command_line;
};

// Prints the table to `out`, progress to stderr. 0 when every cell ran and
// every process exited 0.
int RunControlBench(const ControlOptions& options, std::ostream& out);

// One line of valet-sim's reaction log, parsed.
struct ReactionSample {
  int64_t tick = 0;
  int robot = 0;
  int64_t us = 0;
  int poses = 0;
};
// Reads the log (the `#` header skipped); lines that do not parse are counted in *bad.
std::vector<ReactionSample> ReadReactionLog(const std::string& path, int64_t* bad);

}  // namespace valet::bench

#endif  // VALET_BENCH_CONTROL_CONTROL_BENCH_H_
