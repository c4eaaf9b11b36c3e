#include "bench/soak/run_dir.h"

#include <stdlib.h>

#include <filesystem>
#include <stdexcept>
#include <vector>

namespace valet::bench {

std::string MakeRunDir(const std::string& base, const std::string& prefix) {
  std::filesystem::create_directories(base);
  std::string pattern = (std::filesystem::absolute(base) / (prefix + "-XXXXXX")).string();
  std::vector<char> buf(pattern.begin(), pattern.end());
  buf.push_back('\0');
  if (mkdtemp(buf.data()) == nullptr) throw std::runtime_error("cannot create a directory like " + pattern);
  return buf.data();
}

}  // namespace valet::bench
