// Ray distances for the IR sensors. `dir` must be a unit vector; a miss is
// +infinity so callers can take the minimum over all obstacles.
#ifndef VALET_SIM_ADAPTER_SIM_RAY_CAST_H_
#define VALET_SIM_ADAPTER_SIM_RAY_CAST_H_

#include "sim_adapter/sim/geometry.h"

namespace valet::sim {

// Distance along the ray to the disc's edge; 0 when `origin` is inside it.
double RayToDisc(Vec2 origin, Vec2 dir, Vec2 centre, double radius);

// Distance along the ray to the walls of the square [0, size]²; 0 when
// `origin` is outside it.
double RayToArenaWalls(Vec2 origin, Vec2 dir, double size);

}  // namespace valet::sim

#endif  // VALET_SIM_ADAPTER_SIM_RAY_CAST_H_
