#include "bench/support/scratch_dir.h"

#include <unistd.h>

#include <stdexcept>

namespace valet::bench {

ScratchDir::ScratchDir(const std::filesystem::path& base) {
  std::filesystem::create_directories(base);
  std::string pattern = (base / "valet-bench-XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) {
    throw std::runtime_error("cannot create a scratch directory under " + base.string());
  }
  path_ = pattern;
}

ScratchDir::~ScratchDir() {
  std::error_code ignored;
  std::filesystem::remove_all(path_, ignored);
}

std::string ScratchDir::Fresh(const std::string& stem) {
  return (path_ / (stem + "-" + std::to_string(++counter_) + ".db")).string();
}

}  // namespace valet::bench
