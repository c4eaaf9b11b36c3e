#include "bench/fleet/mission_script.h"

namespace valet::bench {

ScriptStream::ScriptStream(std::uint64_t seed, int car, int mission, int attempt)
    : state_(seed * 0x9E3779B97F4A7C15ull ^ (static_cast<std::uint64_t>(car) << 40) ^
             (static_cast<std::uint64_t>(mission) << 20) ^ static_cast<std::uint64_t>(attempt)) {
  Next();
  Next();
}

std::uint64_t ScriptStream::Next() {
  std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double ScriptStream::Uniform(double lo, double hi) {
  const double unit = static_cast<double>(Next() >> 11) * 0x1.0p-53;
  return lo + (hi - lo) * unit;
}

bool ScriptStream::Chance(double p) { return Uniform(0, 1) < p; }

}  // namespace valet::bench
