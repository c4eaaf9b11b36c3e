// libFuzzer entry for the paper's graph file format: any bytes must give a
// Lot-ready vertex list or an error naming a line, never a crash.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "server/lot/graph_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  for (const bool one_way : {false, true}) {
    auto graph = valet::ParseGraph(text, "fuzz.graph", one_way);
    if (!graph.ok() && graph.status().message().rfind("fuzz.graph:", 0) != 0) {
      __builtin_trap();  // every graph error must name the file and line
    }
  }
  return 0;
}
