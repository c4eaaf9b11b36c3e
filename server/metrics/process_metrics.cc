#include "server/metrics/process_metrics.h"

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace valet::metrics {
namespace {

// Fields of /proc/self/stat after the command name (which may hold spaces),
// numbered as in proc(5): field 3 is the state.
std::vector<std::string> StatFields() {
  std::ifstream in("/proc/self/stat");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> fields = {"", "", ""};  // 1: pid, 2: comm (not kept)
  const std::size_t close = line.rfind(')');
  if (close == std::string::npos) return {};
  std::istringstream rest(line.substr(close + 2));
  std::string f;
  while (rest >> f) fields.push_back(f);
  return fields;
}

double Field(const std::vector<std::string>& fields, std::size_t n) {
  return n < fields.size() ? std::stod(fields[n]) : 0;
}

}  // namespace

void AddProcessMetrics(Registry& registry) {
  const double ticks = static_cast<double>(sysconf(_SC_CLK_TCK));
  const double page = static_cast<double>(sysconf(_SC_PAGESIZE));
  registry.AddCollectedCounter("process_cpu_seconds_total", "user and system CPU time",
                               [ticks] {
                                 const auto f = StatFields();
                                 return std::vector<Sample>{{{}, (Field(f, 14) + Field(f, 15)) / ticks}};
                               });
  registry.AddCollectedGauge("process_resident_memory_bytes", "resident set size", [page] {
    return std::vector<Sample>{{{}, Field(StatFields(), 24) * page}};
  });
  registry.AddCollectedGauge("process_threads", "threads of the process", [] {
    return std::vector<Sample>{{{}, Field(StatFields(), 20)}};
  });
  registry.AddCollectedGauge("process_open_fds", "open file descriptors", [] {
    std::error_code ec;
    double n = 0;
    for (auto it = std::filesystem::directory_iterator("/proc/self/fd", ec);
         !ec && it != std::filesystem::directory_iterator(); it.increment(ec)) {
      ++n;
    }
    return std::vector<Sample>{{{}, n}};
  });
  const double started = std::chrono::duration<double>(
                             std::chrono::system_clock::now().time_since_epoch()).count();
  registry.AddCollectedGauge("process_start_time_seconds",
                             "when the process started (metrics registered), seconds since the "
                             "Unix epoch",
                             [started] { return std::vector<Sample>{{{}, started}}; });
}

}  // namespace valet::metrics
