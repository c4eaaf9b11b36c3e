// The bundled lots, as tests load them.
#ifndef VALET_TESTS_SERVER_LOT_SEED_LOT_H_
#define VALET_TESTS_SERVER_LOT_SEED_LOT_H_

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace valet::lot_testing {

inline std::filesystem::path LotsDir() { return std::filesystem::path(VALET_SOURCE_DIR) / "lots"; }

inline std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream content;
  content << in.rdbuf();
  return content.str();
}

inline std::string Seed16GraphText() { return ReadFile(LotsDir() / "seed-16.graph"); }

}  // namespace valet::lot_testing

#endif  // VALET_TESTS_SERVER_LOT_SEED_LOT_H_
