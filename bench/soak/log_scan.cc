#include "bench/soak/log_scan.h"

#include <cctype>
#include <fstream>

namespace valet::bench {
namespace {

// The message after the timestamp and level, digits collapsed.
std::string Normalise(const std::string& line, const std::string& kind) {
  std::string text = line;
  if (kind == "server") {
    // "<time> <level> <message>"
    const auto a = text.find(' ');
    const auto b = a == std::string::npos ? a : text.find(' ', a + 1);
    if (b != std::string::npos) text = text.substr(b + 1);
  } else if (kind == "car") {
    // "[<time>] [<level>] <message>"
    const auto b = text.find("] ", text.find("] ") + 2);
    if (b != std::string::npos) text = text.substr(b + 2);
  }
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (std::isdigit(static_cast<unsigned char>(text[i]))) {
      while (i + 1 < text.size() &&
             (std::isdigit(static_cast<unsigned char>(text[i + 1])) || text[i + 1] == '.')) {
        ++i;
      }
      out += '#';
    } else {
      out += text[i];
    }
  }
  return out;
}

}  // namespace

std::string LineLevel(const std::string& line, const std::string& kind) {
  if (kind == "server") {
    for (const char* level : {"warning", "error", "critical"}) {
      const std::string field = std::string(" ") + level + " ";
      // The level is the second field: right after the timestamp.
      const auto at = line.find(' ');
      if (at != std::string::npos && line.compare(at, field.size(), field) == 0) return level;
    }
    return "";
  }
  if (kind == "car") {
    for (const char* level : {"warning", "error", "critical"}) {
      if (line.find(std::string("] [") + level + "] ") != std::string::npos) return level;
    }
    return "";
  }
  for (const char* word : {"ignored", "failed", "lost", "not reading"}) {
    if (line.find(word) != std::string::npos) return "warning";
  }
  return "";
}

void ScanLog(const std::string& file, const std::string& kind, LogScan& scan) {
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    ++scan.lines;
    const std::string level = LineLevel(line, kind);
    if (level.empty()) continue;
    (level == "warning" ? scan.warnings : scan.errors) += 1;
    LogFinding& f = scan.distinct[level + " " + Normalise(line, kind)];
    if (f.count++ == 0) {
      f.level = level;
      f.example = line;
    }
    const std::string where = kind == "car" ? "cars" : kind;
    if (f.files.find(where) == std::string::npos) f.files += (f.files.empty() ? "" : ",") + where;
  }
}

}  // namespace valet::bench
