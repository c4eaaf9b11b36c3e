// Fuzz entry for the dss protocol: the parsers must never crash, and whatever
// they accept must satisfy the protocol's guarantees and survive a
// format/parse round trip unchanged. The assembler must frame the same
// messages however the bytes are split into reads.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "sim_adapter/message_assembler.h"
#include "sim_adapter/protocol.h"

namespace {

using namespace valet::dss;  // NOLINT: a fuzz entry, not a header

#define FUZZ_CHECK(cond)                                                        \
  do {                                                                          \
    if (!(cond)) {                                                              \
      std::fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                             \
    }                                                                           \
  } while (0)

void CheckPoses(const Poses& p) {
  std::set<int> ids;
  for (const auto& r : p.robots) {
    FUZZ_CHECK(r.id >= 0);
    FUZZ_CHECK(ids.insert(r.id).second);
    FUZZ_CHECK(std::isfinite(r.x) && std::isfinite(r.y));
    FUZZ_CHECK(r.angle_rad >= 0 && r.angle_rad < 2 * std::numbers::pi);
    for (double ir : r.ir) FUZZ_CHECK(ir >= 0 && ir <= kIrRange);
  }
  auto again = ParsePoses(FormatPoses(p));
  FUZZ_CHECK(again.ok());
  FUZZ_CHECK(*again == p);
}

void CheckServer(std::string_view text) {
  auto m = ParseServerMessage(text);
  if (!m.ok()) {
    FUZZ_CHECK(!m.status().message().empty());
    return;
  }
  if (const auto* p = std::get_if<Poses>(&*m)) {
    CheckPoses(*p);
  } else {
    const auto& s = std::get<StatsReport>(*m);
    FUZZ_CHECK(s.min_distance >= 0 && s.contacts >= 0 && s.ticks >= 0);
    auto again = ParseStats(FormatStats(s));
    FUZZ_CHECK(again.ok() && *again == s);
  }
}

void CheckClient(std::string_view text) {
  auto m = ParseClientMessage(text);
  if (!m.ok()) {
    FUZZ_CHECK(!m.status().message().empty());
    return;
  }
  if (const auto* set = std::get_if<SetCommand>(&*m)) {
    std::set<int> ids;
    for (const auto& c : set->commands) {
      FUZZ_CHECK(c.id >= 0 && ids.insert(c.id).second);
      FUZZ_CHECK(std::isfinite(c.left) && std::isfinite(c.right));
    }
  }
  auto again = ParseClientMessage(FormatClientMessage(*m));
  FUZZ_CHECK(again.ok());
  FUZZ_CHECK(*again == *m);
}

std::vector<std::string> Frame(std::string_view input, bool split) {
  MessageAssembler a;
  if (!split) {
    a.Feed(input);
  } else {
    // Read sizes taken from the input itself, so libFuzzer explores them too.
    size_t i = 0;
    while (i < input.size()) {
      const size_t n = 1 + static_cast<unsigned char>(input[i]) % 13;
      a.Feed(input.substr(i, n));
      i += n;
    }
  }
  std::vector<std::string> out;
  while (auto m = a.Next()) out.push_back(m->ok() ? **m : "error: " + m->status().message());
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  CheckServer(input);
  CheckClient(input);
  const auto whole = Frame(input, false);
  FUZZ_CHECK(Frame(input, true) == whole);
  for (const auto& message : whole) {
    if (message.rfind("error: ", 0) == 0) continue;
    CheckServer(message);
    CheckClient(message);
  }
  return 0;
}
