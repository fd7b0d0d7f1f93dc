// simcore: plain value types shared by the model, the simulation and the bindings.
// Every default that matters physically is filled in from config/*.yaml by the
// Python layer; the C++ side only checks that values are usable.
#pragma once

#include <array>
#include <map>
#include <string>
#include <vector>

namespace simcore {

using Vec3 = std::array<double, 3>;
using Quat = std::array<double, 4>;  // (x, y, z, w), ROS order

enum class Status : int {
  OK = 0,
  NO_HANDLE_CONTACT = 1,
  UNSTABLE = 2,
  STAGE1_TIMEOUT = 3,
  STAGE2_TIMEOUT = 4,
  TORQUE_LIMIT = 5,
};

const char* status_name(Status s);

// One rigid body of the hand, pose given in the palm frame at zero joint angles.
struct BodySpec {
  std::string name;
  std::string shape;  // "box" (size = full extents x,y,z) or "capsule" (radius, length along local z)
  Vec3 size{0, 0, 0};
  double radius = 0.0;
  double length = 0.0;  // cylindrical part h_c
  double mass = 0.0;    // kg
  // principal inertia about the centre of mass in the body frame (kg m^2); all > 0: used as given,
  // otherwise computed by ODE from the shape and the mass
  Vec3 inertia{0, 0, 0};
  Vec3 position{0, 0, 0};
  Quat orientation{0, 0, 0, 1};
  int finger = -1;  // -1 palm, 0 index .. 3 little, 4 thumb
  bool fingertip = false;
};

// One joint axis (16 of them). Two consecutive axes with the same parent and child form
// a universal joint (thumb CMC); a single axis is a hinge.
struct AxisSpec {
  std::string name;
  int parent = 0;  // body index
  int child = 0;   // body index
  Vec3 anchor{0, 0, 0};  // palm frame, zero angles
  Vec3 axis{1, 0, 0};    // palm frame, zero angles; positive rotation = flexion / abduction
  double lower = 0.0;    // rad
  double upper = 0.0;    // rad
  double max_torque = 0.0;  // N·m, before the strength factor
};

struct HandModelSpec {
  std::vector<BodySpec> bodies;
  std::vector<AxisSpec> axes;
};

struct HandleGeometry {
  double width = 0.2;   // x, m
  double height = 0.03; // y, m
  double depth = 0.03;  // z, m (sticks out of the wall)
  double inclination = 0.0;  // rad about x through the base centre
};

// Numerical and controller settings (config/simulation.yaml).
struct SimSettings {
  // contacts and integrator
  double time_step = 1e-3;
  double erp = 9.74e-4;
  double cfm = 3.19e-4;
  double mu = 1.0;
  int max_contacts_per_pair = 3;
  int quickstep_iterations = 8;
  double coulomb_tolerance = 0.005;     // relative: friction <= mu n (1 + this) counts as Coulomb
  double coulomb_abs_tolerance = 1e-6;  // N
  int coulomb_max_solves = 10;          // LCP solves per stage-2 step at most
  double coulomb_scale_recovery = 0.01; // per step: a friction-coefficient scale recovers towards 1
  double quickstep_sor = 1.3;
  double world_erp = 0.2;
  double world_cfm = 1e-10;
  double gravity = 9.81;
  double orientation_lock_max_torque = 1e4;  // N·m, AMotor fmax
  double orientation_lock_rate = 50.0;       // 1/s, drift correction of the lock
  // palm holding force (PI(D) on palm position)
  double palm_kp = 2e4;
  double palm_ki = 2e5;
  double palm_kd = 200.0;
  double palm_max_force = 2000.0;
  // finger joints: PID on angle -> velocity command of an ODE motor capped at the torque limit
  double finger_kp = 20.0;
  double finger_ki = 0.0;
  double finger_kd = 0.0;
  double finger_max_speed = 20.0;  // rad/s
  double finger_saturation_error = 0.5;  // rad: torque cap = limit * min(1, |e| / this)
  // stage 1 settling
  double delta_palm_speed = 0.02;    // m/s
  double delta_finger_speed = 0.2;   // rad/s
  int stage1_min_steps = 150;
  int stage1_settle_steps = 30;
  int stage1_max_steps = 3000;
  // stage 2
  double delta_holding_force = 0.1;  // N
  double start_force = 2.0;          // N
  int release_steps = 100;
  int release_alternations = 4;  // Algorithm 1 lines 9-16: release / raise-F rounds after a failed release
  double torque_tolerance = 0.01;    // relative
  double equilibrium_force_residual = 0.005;  // relative net force on the hand in a judged equilibrium
  int torque_violation_steps = 3;
  double max_palm_travel = 0.05;     // m; beyond this the hand is considered slipped off
  double max_initial_penetration = 0.01;  // m
  double max_joint_separation = 0.005;    // m
  double runaway_speed = 5.0;          // m/s: UNSTABLE
  double runaway_angular_speed = 500.0; // rad/s: UNSTABLE
  double max_force = 5000.0;         // N; search cap
  // ramp mode
  double ramp_force_step = 0.05;     // N per level
  int ramp_hold_steps = 10;
  int ramp_settle = 1;  // 1: every ramp level is settled quasi-statically like a fast probe
  // fast mode
  double alternation_growth = 2.0;  // F factor of one release alternation
  double fast_step = 3.0;            // N: coarse ramp level step of the fast search ...
  double fast_step_fraction = 0.05;  // ... or this fraction of F when larger
  double fast_rel_tolerance = 0.004;
  int fast_probe_steps = 40;
  int settle_jumps = 3;            // quasi-static extrapolation windows per probe
  int settle_window_steps = 15;
  double settle_max_jump = 0.005;  // m
  int stage2_max_steps = 200000;
};

struct EvaluationInput {
  Quat hand_orientation{0, 0, 0, 1};
  Vec3 force_direction{0, 0, 0};  // unit vector, wall frame (already resolved)
  Vec3 palm_position_init{0, 0, 0};
  std::vector<double> finger_angles_target;  // 16
  bool gravity = false;
  HandleGeometry handle;
  double strength = 1.0;
  bool fast = true;            // stage2 "fast" (true) or "ramp" (false)
  int trajectory_every = 0;
  double fixed_force = -1.0;   // >= 0: hold-test at this force instead of searching
};

struct ContactInfo {
  std::string body;
  std::string other;  // "handle" or "wall"
  bool fingertip = false;
  Vec3 position{0, 0, 0};
  Vec3 normal{0, 0, 0};
  Vec3 force{0, 0, 0};  // on the hand, wall frame
};

// A finger-finger contact of the last stage-1 step, frozen into the fixed grip as an internal load:
// `force` acts on body1 (body2 takes -force); position and normal in the wall frame at F_max.
struct InternalContactInfo {
  std::string body1, body2;
  Vec3 position{0, 0, 0};
  Vec3 normal{0, 0, 0};  // points into body1
  Vec3 force{0, 0, 0};
};

struct BodyPose {
  Vec3 position{0, 0, 0};
  Quat orientation{0, 0, 0, 1};
};

struct TrajectoryFrame {
  double time = 0.0;
  std::vector<BodyPose> poses;  // same order as the model bodies
};

struct EvaluationOutput {
  Status status = Status::OK;
  std::string status_message;
  double max_force = 0.0;
  Vec3 palm_position{0, 0, 0};
  double palm_travel = 0.0;
  std::vector<double> finger_angles;
  std::vector<ContactInfo> contacts;
  int fingertips_in_contact = 0;
  long steps_stage1 = 0;
  long steps_stage2 = 0;
  long steps = 0;
  double force_residual = 0.0;     // net force on the hand at F_max / its load (0 in equilibrium)
  long stage2_solves = 0;          // LCP solves in stage 2 (>= its steps: re-solves for Coulomb friction)
  long coulomb_unconverged = 0;    // stage-2 steps whose friction missed Coulomb after coulomb_max_solves
  double cpu_time = 0.0;
  double wall_time = 0.0;     // wall seconds of the whole evaluation
  double step_time = 0.0;     // wall time inside dWorldQuickStep
  double collide_time = 0.0;  // wall time inside collision detection
  double progress = 0.0;
  std::vector<BodyPose> body_poses;
  std::vector<double> joint_torques;
  std::vector<double> torque_limits;
  std::vector<TrajectoryFrame> trajectory;
  Vec3 holding_force_stage1{0, 0, 0};
  std::vector<InternalContactInfo> internal_contacts;  // finger-finger loads frozen into the fixed grip
  // joint drift of the multibody at the end of stage 1 as QuickStep left it, and of the fixed grip
  // (after the projection onto the joints; the rigid hand keeps it up to F_max)
  double stage1_joint_off_axis = 0.0, stage1_joint_separation = 0.0;  // rad, m
  double joint_off_axis = 0.0, joint_separation = 0.0;                // rad, m
  bool held = false;  // hold-test result (fixed_force >= 0)
  std::string fail_reason;  // hold-test / search: why equilibrium was lost
  std::vector<std::string> ode_messages;
};

}  // namespace simcore
