// A fresh directory under the system temp dir, removed with its contents.
#ifndef VALET_TESTS_SUPPORT_TEMP_DIR_H_
#define VALET_TESTS_SUPPORT_TEMP_DIR_H_

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

namespace valet::testing {

class TempDir {
 public:
  // Under `parent` when given, else the system's temporary directory.
  explicit TempDir(const std::filesystem::path& parent = {}) {
    const std::filesystem::path base =
        parent.empty() ? std::filesystem::temp_directory_path() : parent;
    std::string pattern = (base / "valet-test-XXXXXX").string();
    char* made = mkdtemp(pattern.data());
    path_ = made != nullptr ? made : pattern;
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::string File(const std::string& name) const { return (path_ / name).string(); }

  // Writes `content` to a file of the directory, byte for byte.
  std::filesystem::path Write(std::string_view name, std::string_view content) const {
    const std::filesystem::path file = path_ / name;
    std::ofstream(file, std::ios::binary) << content;
    return file;
  }

 private:
  std::filesystem::path path_;
};

}  // namespace valet::testing

#endif  // VALET_TESTS_SUPPORT_TEMP_DIR_H_
