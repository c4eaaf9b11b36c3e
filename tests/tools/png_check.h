// Reads what a test needs of a PNG file: its 8-byte signature and the width
// and height in its IHDR chunk (which must come first, 13 bytes long).
#ifndef VALET_TESTS_TOOLS_PNG_CHECK_H_
#define VALET_TESTS_TOOLS_PNG_CHECK_H_

#include <cstdint>
#include <fstream>
#include <iterator>
#include <string>

namespace valet::testing {

struct PngHeader {
  bool ok = false;
  std::string error;  // what is wrong, when !ok
  std::uint32_t width = 0;
  std::uint32_t height = 0;
};

inline PngHeader ReadPngHeader(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  PngHeader h;
  static const std::string kSignature("\x89PNG\r\n\x1a\n", 8);
  if (bytes.size() < 33) {
    h.error = path + ": " + std::to_string(bytes.size()) + " bytes, too short for a PNG";
    return h;
  }
  if (bytes.compare(0, 8, kSignature) != 0) {
    h.error = path + ": no PNG signature";
    return h;
  }
  auto be32 = [&](std::size_t at) {
    std::uint32_t v = 0;
    for (std::size_t i = 0; i < 4; ++i) v = (v << 8) | static_cast<unsigned char>(bytes[at + i]);
    return v;
  };
  if (be32(8) != 13 || bytes.compare(12, 4, "IHDR") != 0) {
    h.error = path + ": the first chunk is not a 13-byte IHDR";
    return h;
  }
  h.width = be32(16);
  h.height = be32(20);
  h.ok = true;
  return h;
}

}  // namespace valet::testing

#endif  // VALET_TESTS_TOOLS_PNG_CHECK_H_
