// A fresh directory for a benchmark's databases, under a base directory the
// user picks (default: the build dir), so the floor and the ledger are
// measured on the same disk. Removed with its contents at the end.
#ifndef VALET_BENCH_SUPPORT_SCRATCH_DIR_H_
#define VALET_BENCH_SUPPORT_SCRATCH_DIR_H_

#include <filesystem>
#include <string>

namespace valet::bench {

class ScratchDir {
 public:
  explicit ScratchDir(const std::filesystem::path& base);
  ~ScratchDir();
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  // A path inside the directory that does not exist yet ("name-3.db").
  std::string Fresh(const std::string& stem);

 private:
  std::filesystem::path path_;
  int counter_ = 0;
};

}  // namespace valet::bench

#endif  // VALET_BENCH_SUPPORT_SCRATCH_DIR_H_
