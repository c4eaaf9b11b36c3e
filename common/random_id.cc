#include "common/random_id.h"

#include <openssl/rand.h>

#include <cstdio>
#include <cstdlib>

namespace valet {

std::string RandomHexId() {
  unsigned char bytes[16];
  if (RAND_bytes(bytes, sizeof bytes) != 1) {
    // An id that could repeat or be guessed would let one session be taken
    // for another: no process is better than that.
    std::fputs("valet: RAND_bytes failed; cannot draw a random id\n", stderr);
    std::abort();
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string id;
  id.reserve(2 * sizeof bytes);
  for (const unsigned char b : bytes) {
    id += kHex[b >> 4];
    id += kHex[b & 0xf];
  }
  return id;
}

}  // namespace valet
