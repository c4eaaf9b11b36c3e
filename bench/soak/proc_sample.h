// What the soak watches of valet-server, read from /proc/<pid> (Linux): its
// resident and peak memory, its threads and its open file descriptors, with
// the size of its database and write-ahead log beside them.
#ifndef VALET_BENCH_SOAK_PROC_SAMPLE_H_
#define VALET_BENCH_SOAK_PROC_SAMPLE_H_

#include <sys/types.h>

#include <cstdint>
#include <optional>
#include <string>

namespace valet::bench {

struct ProcSample {
  double sim_s = 0;    // simulated seconds when taken
  double wall_s = 0;   // wall seconds since the soak started
  int64_t rss_kb = 0;  // VmRSS
  int64_t hwm_kb = 0;  // VmHWM (peak RSS)
  int threads = 0;     // entries of /proc/<pid>/task
  int fds = 0;         // entries of /proc/<pid>/fd
  int64_t db_bytes = 0;
  int64_t wal_bytes = 0;  // <db>-wal; 0 when absent
};

// nullopt when the process is gone or /proc cannot be read.
std::optional<ProcSample> SampleProcess(pid_t pid, const std::string& db_file);

}  // namespace valet::bench

#endif  // VALET_BENCH_SOAK_PROC_SAMPLE_H_
