// Stage 2's load search (Algorithm 1 lines 8-17): the release of the holding force, the load levels of
// the "ramp" and "fast" searches (coarse ramp, the elastic grip's prediction, bracket), and the hold test.
#pragma once

#include <limits>
#include <string>

#include "simcore/fixed_grip.hpp"

namespace simcore {

// Where the line through two held levels first meets a limit (GripSimulation::limit_crossing).
struct Crossing {
  double force = std::numeric_limits<double>::infinity();
  bool torque = false;  // a joint torque limit (else the end of the elastic grip)
};

// The smallest force the search found not held: the bracket's upper end.
struct LostLevel {
  double force = -1.0;  // < 0: none yet
  RigidState state;     // where its probe failed, kept when that was a torque limit ...
  bool torque = false;  // ... (the bracket's prediction needs both ends' torques)
  std::string reason = "none";  // why it was not held
};

}  // namespace simcore
