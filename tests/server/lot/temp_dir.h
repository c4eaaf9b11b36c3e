// A fresh directory per test for loader tests that need real files; removed
// with everything in it when the test ends.
#ifndef VALET_TESTS_SERVER_LOT_TEMP_DIR_H_
#define VALET_TESTS_SERVER_LOT_TEMP_DIR_H_

#include <stdlib.h>

#include <cassert>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

namespace valet::lot_testing {

class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "valet-lot-test-XXXXXX").string();
    const char* made = mkdtemp(pattern.data());
    assert(made != nullptr);
    path_ = made;
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }

  std::filesystem::path Write(std::string_view name, std::string_view content) const {
    const std::filesystem::path file = path_ / name;
    std::ofstream(file, std::ios::binary) << content;
    return file;
  }

 private:
  std::filesystem::path path_;
};

}  // namespace valet::lot_testing

#endif  // VALET_TESTS_SERVER_LOT_TEMP_DIR_H_
