// valet-bench soak: N real valet-car processes keep busy on one lot for a
// stretch of accelerated simulated time while valet-server's memory, threads
// and file descriptors (and its database and WAL sizes) are sampled; the
// logs of every process are scanned for warnings and errors; the run ends
// with the ordered shutdown and checks every exit code. A benchmark, not a
// test: it reports FLAT / NOT FLAT and the error count, it never asserts.
#ifndef VALET_BENCH_SOAK_SOAK_BENCH_H_
#define VALET_BENCH_SOAK_SOAK_BENCH_H_

#include <cstdint>
#include <ostream>
#include <string>

namespace valet::bench {

struct SoakOptions {
  int cars = 50;
  double sim_minutes = 10;
  double tick_ms = 50;          // wall ms per 100 ms simulated tick (2x)
  double sample_sim_s = 60;     // a sample every this many simulated seconds
  double warmup_sim_s = 30;     // traffic runs this long before the start sample
  std::string lot = "soak-50";  // lots/NAME.toml or a path
  std::string out;              // .json or .csv; empty: none
  std::string dir;              // the run directory goes under it (kept: logs, db)
  uint32_t seed = 1;
  std::string sim_binary, server_binary, car_binary;
  std::string command_line;     // recorded in the report
};

// Prints the report (markdown) to `out`, progress to stderr. 0 when the run
// completed and every process exited 0; 1 otherwise.
int RunSoakBench(const SoakOptions& options, std::ostream& out);

// Thresholds of the FLAT verdict (end / start, start taken after warm-up).
inline constexpr double kFlatRss = 1.25;
inline constexpr double kFlatThreads = 1.10;
inline constexpr double kFlatFds = 1.10;

}  // namespace valet::bench

#endif  // VALET_BENCH_SOAK_SOAK_BENCH_H_
