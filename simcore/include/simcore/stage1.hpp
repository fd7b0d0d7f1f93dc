// Stage 1 of Algorithm 1 (lines 1-6): the hand closes on the handle, the fingers driven to their target
// angles by PID motors and the palm held at its start by the PI(D) holding force, until it settles.
// Defined in stage1.cpp (GripSimulation::stage1 and its helpers); this header holds its settle test.
// Its contract with the rest of GripSimulation: each step it sets the finger motors (hand_) and the
// palm's holding force (holding_, integrators integ_ / palm_integ_), then collide() and step(); it
// counts stage1_steps_ and returns OK once settled on the handle (else a failure with
// out.status_message). fix_grip then reads the hand's pose, the last step's contacts (data_,
// feedback_) and holding_ (reported as holding_force_stage1; a seated grip restarts from the weight).
#pragma once

#include <algorithm>
#include <cstddef>
#include <deque>
#include <utility>
#include <vector>

#include "simcore/settings.hpp"
#include "simcore/types.hpp"

namespace simcore {

// The settle test's window: the joint angles and palm position at the last checks (one every
// stage1_settle_check_steps), oldest first; the window's start is the one stage1_settle_steps back.
struct SettleWindow {
  struct Snapshot {
    std::vector<double> angles;
    Vec3 palm;
  };
  explicit SettleWindow(const SimSettings& sim)
      : steps(std::max(1, sim.stage1_settle_steps)),
        every(std::max(1, sim.stage1_settle_check_steps)),  // divides steps (validate_settings)
        per_window(static_cast<size_t>(steps / every)) {}
  // a check is due after step k (0-based)
  bool due(long k) const { return (k + 1) % every == 0; }
  // a whole window lies behind the newest check
  bool full() const { return checks.size() == per_window; }
  void push(Snapshot now) {
    checks.push_back(std::move(now));
    if (checks.size() > per_window) checks.pop_front();
  }
  const int steps, every;
  const size_t per_window;
  std::deque<Snapshot> checks;
};

}  // namespace simcore
