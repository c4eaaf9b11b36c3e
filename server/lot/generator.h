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
// alternative route.
//
// With bays = N > 1 the single entrance becomes a frontage road along the
// bottom edge, from the left spine's foot to the right spine's foot, with N
// entrance vertices E evenly spaced on it; each has its own drop-off D and
// pick-up U below it, like a garage's entrance lanes:
//
//     L═══lane─…─lane═══R      aisle 0
//     ║                 ║
//     E────E────…──────E       frontage road (y = 7)
//    D U  D U         D U      one drop-off and one pick-up per bay (y = 2)
//
// The bays' vertices are ids 1..3N (E, D, U per bay, left to right). The seed picks which leaves are charging stations and
// which few leaves are left out (pillars) to hit the target count exactly.
// Same options → identical lot, on every platform (no std distributions).
#ifndef VALET_SERVER_LOT_GENERATOR_H_
#define VALET_SERVER_LOT_GENERATOR_H_

#include <cstdint>

#include "common/status.h"
#include "server/lot/lot.h"

namespace valet {

struct GeneratorOptions {
  int target_vertices = 200;  // clamped to kMinGeneratedVertices..kMaxGeneratedVertices
  std::uint32_t seed = 1;
  int bays = 1;  // kMinBays..kMaxBays; needs target_vertices >= kMinGeneratedVertices + 3 * (bays - 1)
};

inline constexpr int kMinGeneratedVertices = 16;
inline constexpr int kMaxGeneratedVertices = 100000;
inline constexpr int kMinBays = 1;
inline constexpr int kMaxBays = 8;  // the bays' pitch on the 88-unit frontage road stays >= 11

// OK, or InvalidArgument naming the bad field: bays outside kMinBays..kMaxBays,
// or too few vertices (after clamping) for that many bays.
Status CheckGeneratorOptions(const GeneratorOptions& options);

// Exactly the (clamped) target number of vertices, ids 1..N, two-way lanes,
// connected; named "gen-N-seed-S" (bays = 1, the lots as they always were) or
// "gen-N-seed-S-bays-B"; policy defaults except vertex_radius, which shrinks
// with the spacing so that neighbouring vertices' radii do not overlap.
// The options must pass CheckGeneratorOptions (asserted).
Lot GenerateLot(const GeneratorOptions& options);

// CheckGeneratorOptions, then GenerateLot.
Result<Lot> TryGenerateLot(const GeneratorOptions& options);

}  // namespace valet

#endif  // VALET_SERVER_LOT_GENERATOR_H_
