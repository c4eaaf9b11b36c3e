// A one-screen description of a lot for operators (valet-server --check-lot):
// size, roles with their vertex ids, intersections, disconnected parts, policy,
// and warnings about things that load but are probably wrong.
#ifndef VALET_SERVER_LOT_SUMMARY_H_
#define VALET_SERVER_LOT_SUMMARY_H_

#include <string>

#include "server/lot/lot.h"

namespace valet {

// Long id lists are shortened to ranges ("2-5 8") and then cut off with a count,
// so even a 10,000-vertex lot fits on a screen.
std::string SummarizeLot(const Lot& lot);

}  // namespace valet

#endif  // VALET_SERVER_LOT_SUMMARY_H_
