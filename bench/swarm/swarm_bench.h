// `valet-bench swarm`: N synthetic cars (support/swarm.h: one Drive stream
// each, poses at 10 Hz, reserve → drive → arrive → release, from a few
// client threads) against a real valet-server child, one cell per N. The
// server's CPU, memory and threads come from /proc; grant latency is the
// cars' own, from sending ReservePath to its OK reply.
#ifndef VALET_BENCH_SWARM_SWARM_BENCH_H_
#define VALET_BENCH_SWARM_SWARM_BENCH_H_

#include <ostream>
#include <string>
#include <vector>

namespace valet::bench {

struct SwarmBenchOptions {
  std::vector<int> cars = {100, 1000, 5000};
  double seconds = 20;       // measured per cell, after every car is welcomed
  double edge_seconds = 1;   // a car drives one edge in this long
  bool in_step = false;      // all cars tick together (support/swarm.h)
  std::string lot;           // empty: a generated lot of private vertex pairs per cell
  std::string out;           // also write the table here; empty: stdout only
  std::string dir;           // scratch: databases, lots, server logs
  std::string server_binary;
};

// Prints the disk's commit p99 and the table to `out`, progress to stderr.
// Returns 0, or 1 when a cell could not run or saw errors.
int RunSwarmBench(const SwarmBenchOptions& options, std::ostream& out);

}  // namespace valet::bench

#endif  // VALET_BENCH_SWARM_SWARM_BENCH_H_
