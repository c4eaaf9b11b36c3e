// What `valet-bench swarm` reads of valet-server from /proc/<pid> (Linux):
// the CPU time it has used, the time its threads were ready to run but
// waited for a CPU, its resident memory and its thread count.
#ifndef VALET_BENCH_SWARM_SERVER_STATS_H_
#define VALET_BENCH_SWARM_SERVER_STATS_H_

#include <sys/types.h>

#include <cstdint>
#include <optional>

namespace valet::bench {

struct ServerStats {
  std::int64_t cpu_ticks = 0;  // utime + stime of /proc/pid/stat, in clock ticks
  std::int64_t rss_kb = 0;     // VmRSS of /proc/pid/status
  int threads = 0;             // Threads: of /proc/pid/status
  // Summed over the threads alive now (/proc/pid/task/*/schedstat, field
  // 2): time runnable on a run queue, not running. 0 without schedstats.
  std::int64_t runq_wait_ns = 0;
};

// nullopt when the process is gone or /proc cannot be read.
std::optional<ServerStats> ReadServerStats(pid_t pid);

}  // namespace valet::bench

#endif  // VALET_BENCH_SWARM_SERVER_STATS_H_
