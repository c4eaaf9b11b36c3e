#include "server/lot/text_file.h"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

namespace valet {

Result<std::string> ReadTextFile(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    return Status::NotFound("cannot read " + path.string() + ": it is a directory");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::NotFound("cannot read " + path.string() + ": " + std::strerror(errno));
  std::ostringstream content;
  content << in.rdbuf();
  if (in.bad()) return Status::NotFound("cannot read " + path.string() + ": " + std::strerror(errno));
  return content.str();
}

}  // namespace valet
