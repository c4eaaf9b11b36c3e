// Deterministic parking-lot generator, for tests and benchmarks at sizes the
// paper's 16-vertex lot cannot reach.
//
// Layout (y up, in the 100 × 100 arena):
//
//     L═══lane─lane─lane─…─lane═══R      aisle A-1 (top)
//     ║    P    P    P        P   ║      parking leaves above and below each
//     ║    P    P    P        P   ║      lane vertex
//     L═══lane─lane─lane─…─lane═══R      aisle 0
//     ║
//  D─ E ─U                               entrance E with drop-off D, pick-up U
//
// Two spines (left L, right R) join the aisles' ends, so most trips have an
// alternative route. The seed picks which leaves are charging stations and
// which few leaves are left out (pillars) to hit the target count exactly.
// Same options → identical lot, on every platform (no std distributions).
#ifndef VALET_SERVER_LOT_GENERATOR_H_
#define VALET_SERVER_LOT_GENERATOR_H_

#include <cstdint>

#include "server/lot/lot.h"

namespace valet {

struct GeneratorOptions {
  int target_vertices = 200;  // clamped to kMinGeneratedVertices..kMaxGeneratedVertices
  std::uint32_t seed = 1;
};

inline constexpr int kMinGeneratedVertices = 16;
inline constexpr int kMaxGeneratedVertices = 100000;

// Exactly the (clamped) target number of vertices, ids 1..N, two-way lanes,
// connected; named "gen-N-seed-S"; policy defaults except vertex_radius,
// which shrinks with the spacing so that neighbouring vertices' radii do not overlap.
Lot GenerateLot(const GeneratorOptions& options);

}  // namespace valet

#endif  // VALET_SERVER_LOT_GENERATOR_H_
