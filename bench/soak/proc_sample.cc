#include "bench/soak/proc_sample.h"

#include <filesystem>
#include <fstream>
#include <sstream>

namespace valet::bench {
namespace {

namespace fs = std::filesystem;

int CountEntries(const fs::path& dir) {
  std::error_code ec;
  int n = 0;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) ++n;
  return ec ? -1 : n;
}

int64_t SizeOr0(const fs::path& file) {
  std::error_code ec;
  const auto size = fs::file_size(file, ec);
  return ec ? 0 : static_cast<int64_t>(size);
}

}  // namespace

std::optional<ProcSample> SampleProcess(pid_t pid, const std::string& db_file) {
  const fs::path proc = "/proc/" + std::to_string(pid);
  std::ifstream status(proc / "status");
  if (!status) return std::nullopt;
  ProcSample s;
  std::string line;
  while (std::getline(status, line)) {
    std::istringstream fields(line);
    std::string key;
    int64_t kb = 0;
    fields >> key >> kb;
    if (key == "VmRSS:") s.rss_kb = kb;
    if (key == "VmHWM:") s.hwm_kb = kb;
  }
  s.threads = CountEntries(proc / "task");
  s.fds = CountEntries(proc / "fd");
  if (s.threads < 0 || s.fds < 0 || s.rss_kb == 0) return std::nullopt;
  s.db_bytes = SizeOr0(db_file);
  s.wal_bytes = SizeOr0(db_file + "-wal");
  return s;
}

}  // namespace valet::bench
