// Where on the lot a point is, in the ledger's terms: the vertices a robot
// whose centre is there may physically occupy. The server's half of the
// corridor rule (issue 20; the car's half is client/corridor.h): when a car
// reports it is off its path, the ledger follows the robot, not the plan.
#ifndef VALET_SERVER_LOT_CORRIDOR_H_
#define VALET_SERVER_LOT_CORRIDOR_H_

#include <vector>

#include "server/lot/lot.h"

namespace valet {

// Ascending ids of the vertices whose radius contains `p`, and of both ends
// of every edge whose corridor contains it (within policy.max_deviation of
// the segment, where `p` projects onto it): a robot between two vertices is
// on the lane joining them and may be about to enter either.
std::vector<VertexId> VerticesAt(const Lot& lot, Point p);

}  // namespace valet

#endif  // VALET_SERVER_LOT_CORRIDOR_H_
