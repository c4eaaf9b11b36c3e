// Counts the warning, error and critical lines of a run's logs. valet-server
// writes "<time> <level> <message>", valet-car spdlog's "[<time>] [<level>]
// <message>"; valet-sim has no levels, so its lines that report something
// refused or lost ("ignored", "failed", "lost", "not reading") count as
// warnings. Messages are grouped by their text with numbers replaced by '#'
// (car-12 and car-7 meet as car-#), one example kept for each.
#ifndef VALET_BENCH_SOAK_LOG_SCAN_H_
#define VALET_BENCH_SOAK_LOG_SCAN_H_

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace valet::bench {

struct LogFinding {
  std::string level;    // "warning", "error", "critical"
  int64_t count = 0;
  std::string example;  // one whole line, as written
  std::string files;    // which logs ("server", "sim", "cars")
};

struct LogScan {
  int64_t lines = 0;
  int64_t warnings = 0;
  int64_t errors = 0;    // error + critical
  std::map<std::string, LogFinding> distinct;  // key: level + normalised text
};

// `kind` is "server", "sim" or "car": how the file's lines give their level.
void ScanLog(const std::string& file, const std::string& kind, LogScan& scan);

// The level of one line ("" when it is not a warning or worse). Exposed for tests.
std::string LineLevel(const std::string& line, const std::string& kind);

}  // namespace valet::bench

#endif  // VALET_BENCH_SOAK_LOG_SCAN_H_
