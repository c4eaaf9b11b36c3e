// A control-law trial on the simulator's physics (sim/world.h) without
// sockets: one robot follows a path with the Navigator and a ControlLaw,
// ticked every 100 ms of simulated time as dss does. Used by the unit tests
// and by valet-car-lawbench, which measures the laws for client/README.md.
#ifndef VALET_CLIENT_LAW_TRIAL_H_
#define VALET_CLIENT_LAW_TRIAL_H_

#include <vector>

#include "client/control_law.h"
#include "client/lot_map.h"
#include "client/navigator.h"

namespace valet::car {

struct TrialResult {
  bool reached = false;          // came to rest at the path's last vertex in time
  double time_s = 0;             // simulated seconds until then
  double mean_cross_track = 0;   // sim units: mean distance from the path's polyline
  double max_cross_track = 0;
  double final_error = 0;        // distance from the last vertex at rest
  double reverse_distance = 0;   // sim units driven backwards (blind: the IR sensors face forward)
  int reentries = 0;             // ticks spent inside a vertex's radius after releasing it
  // Ticks on which the car's corridor watch (corridor.h, as valet-car
  // configures it) would have stopped the car with OFF_PATH: must stay 0.
  int off_path_ticks = 0;
  std::vector<NavEvent> events;  // in order
};

// REQUIRES: path[0..] are vertices of `lot`; the robot starts on path[0]
// with `start_heading_rad`.
TrialResult RunTrial(const ControlLaw& law, const LotMap& lot, const std::vector<VertexId>& path,
                     double start_heading_rad, double time_limit_s = 120);

// The paper's 16-vertex lot (lots/seed-16.graph) with its policy, for trials.
LotMap Seed16Map();

}  // namespace valet::car

#endif  // VALET_CLIENT_LAW_TRIAL_H_
