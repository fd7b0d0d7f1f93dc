// Stage 1 of Algorithm 1 (lines 1-6): close the hand under the PI holding force until it settles.
// Everything stage 1 does is here; it uses collide() / step() (contacts.cpp, grip_simulation.cpp) and
// leaves the hand to fix_grip (fixed_grip.cpp).
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "simcore/grip_simulation.hpp"
#include "simcore/stage1.hpp"
#include "simcore/vec_math.hpp"

namespace simcore {

Status GripSimulation::stage1(EvaluationOutput& out) {
  dBodyID palm = hand_->body(0);
  std::string last_diag;
  SettleWindow window(sim_);
  bool ever_contact = false;
  for (long k = 0; k < sim_.stage1_max_steps; ++k) {
    drive_fingers();
    drive_palm(palm);
    collide();
    if (k == 0 && penetrates_at_start(out)) return Status::UNSTABLE;
    step();
    ++stage1_steps_;
    if (any_nonfinite_or_runaway()) {
      out.status_message = "stage 1: simulation diverged (" + runaway_ + ")";
      return Status::UNSTABLE;
    }
    ever_contact = ever_contact || data_.handle_contacts > 0;
    Status s = Status::OK;
    if (window.due(k) && settle_check(k, window, last_diag, out, s)) return s;
  }
  if (!ever_contact) {
    out.status_message = "stage 1: the hand never touched the handle";
    return Status::NO_HANDLE_CONTACT;
  }
  out.status_message = "stage 1: fingers/palm did not settle within stage1_max_steps (" + last_diag + ")";
  return Status::STAGE1_TIMEOUT;
}

// finger PID -> motor velocity command, torque capped at limit x strength
void GripSimulation::drive_fingers() {
  const int n = static_cast<int>(hand_->spec().axes.size());
  const double h = sim_.time_step;
  for (int i = 0; i < n; ++i) {
    double th = hand_->angle(i), w = hand_->rate(i);
    double e = in_.finger_angles_target[i] - th;
    integ_[i] += e * h;
    double v = sim_.finger_kp * e + sim_.finger_ki * integ_[i] - sim_.finger_kd * w;
    v = std::max(-sim_.finger_max_speed, std::min(sim_.finger_max_speed, v));
    // torque cap grows with the error and saturates at the joint limit (a P torque law
    // tau = limit * |e| / e_sat, saturated), solved implicitly by the ODE motor
    double cap = limits_[i] * std::min(1.0, std::fabs(e) / sim_.finger_saturation_error);
    hand_->set_motor(i, v, cap);
  }
}

// palm PI(D) holding force F_hand^fix towards the palm's start, capped at palm_max_force
void GripSimulation::drive_palm(dBodyID palm) {
  const double h = sim_.time_step;
  Vec3 r = v3(dBodyGetPosition(palm)), v = v3(dBodyGetLinearVel(palm));
  for (int a = 0; a < 3; ++a) {
    double e = r[a] - in_.palm_position_init[a];
    palm_integ_[a] += e * h;
    holding_[a] = -sim_.palm_kp * e - sim_.palm_ki * palm_integ_[a] - sim_.palm_kd * v[a];
  }
  double hn = norm(holding_);
  if (hn > sim_.palm_max_force) {
    for (auto& x : holding_) x *= sim_.palm_max_force / hn;
  }
  dBodyAddForce(palm, holding_[0], holding_[1], holding_[2]);
}

// the contacts of the first step: a start placed deeper than max_initial_penetration is rejected
bool GripSimulation::penetrates_at_start(EvaluationOutput& out) const {
  double deepest = 0.0;
  for (const auto& c : data_.contact_geom) deepest = std::max(deepest, c.depth);
  if (deepest <= sim_.max_initial_penetration) return false;
  out.status_message = "stage 1: the initial placement penetrates the handle or wall by " +
                       std::to_string(deepest * 1000) + " mm (max_initial_penetration " +
                       std::to_string(sim_.max_initial_penetration * 1000) + " mm)";
  return true;
}

// Settling is judged on the mean rates over the last stage1_settle_steps (jitter of the light
// phalanxes on the soft contacts averages out; a closing finger or a sliding palm does not), every
// stage1_settle_check_steps: a hand that settles between two windows' ends stops there. The joints'
// separation is checked at the same steps.
bool GripSimulation::settle_check(long k, SettleWindow& window, std::string& last_diag, EvaluationOutput& out,
                                  Status& s) {
  const int n = static_cast<int>(hand_->spec().axes.size());
  const double h = sim_.time_step;
  double sep = hand_->joint_drift().separation;
  if (sep > sim_.max_joint_separation) {
    out.status_message = "stage 1: simulation diverged (joints separated by " + std::to_string(sep * 1000) + " mm)";
    s = Status::UNSTABLE;
    return true;
  }
  SettleWindow::Snapshot now{std::vector<double>(n), v3(dBodyGetPosition(hand_->body(0)))};
  for (int i = 0; i < n; ++i) now.angles[i] = hand_->angle(i);
  if (window.full() && k + 1 >= sim_.stage1_min_steps) {
    const SettleWindow::Snapshot& start = window.checks.front();
    double wmax = 0.0;
    int wax = 0;
    for (int i = 0; i < n; ++i) {
      double w = std::fabs(now.angles[i] - start.angles[i]) / (window.steps * h);
      if (w > wmax) {
        wmax = w;
        wax = i;
      }
    }
    double vp = norm(sub(now.palm, start.palm)) / (window.steps * h);
    if (wmax < sim_.delta_finger_speed && vp < sim_.delta_palm_speed) {
      s = data_.handle_contacts > 0 ? Status::OK : Status::NO_HANDLE_CONTACT;
      if (s != Status::OK) out.status_message = "stage 1: the hand settled without touching the handle";
      return true;
    }
    last_diag = "fastest joint " + hand_->spec().axes[wax].name + " " + std::to_string(wmax) + " rad/s, palm " +
                std::to_string(vp) + " m/s (window means), handle contacts " + std::to_string(data_.handle_contacts);
  }
  window.push(std::move(now));
  return false;
}

}  // namespace simcore
