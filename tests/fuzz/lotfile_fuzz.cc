// libFuzzer entry for the TOML lot file. The text claims to live in lots/, so
// `graph = "seed-16.graph"` resolves to the bundled graph.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "server/lot/lot_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  static const std::string kPath = std::string(VALET_SOURCE_DIR) + "/lots/fuzz.toml";
  auto lot = valet::ParseLotFile(text, kPath);
  if (lot.ok() && lot->vertices().empty()) __builtin_trap();  // a lot always has vertices
  return 0;
}
