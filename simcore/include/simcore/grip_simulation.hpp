// Algorithm 1 of Orzechowski, Hämäläinen & Mikkola (2020) on ODE.
#pragma once

#include <ode/ode.h>

#include <limits>
#include <memory>
#include <vector>

#include "simcore/ode_raii.hpp"
#include "simcore/types.hpp"

namespace simcore {

// Mass properties ODE computes for one body spec (mass, 3x3 inertia about the centre of mass in
// the body frame, row-major). Used by hand_description and the Table 1 test.
struct MassProperties {
  double mass = 0.0;
  std::array<double, 9> inertia{};
};
MassProperties mass_properties(const BodySpec& body);

// Throws std::invalid_argument naming the field when the model spec is unusable.
void validate_model(const HandModelSpec& model);

// Role of a geom in collision filtering.
struct GeomInfo {
  enum Kind { Hand, Handle, Wall } kind = Hand;
  int body = -1;    // model body index (hand geoms)
  int finger = -1;  // -1 palm
};

struct JointDrift {
  double off_axis = 0.0;    // rad
  double separation = 0.0;  // m
};

// The fixed grip of stage 2: the hand merged into one rigid body (every geom at its pose at the end
// of stage 1, mass properties summed), the joint axes in that body's frame (the joints are gone; their
// static torques are computed from the contacts), and the finger-finger loads frozen at the merge.
struct FixedGrip {
  struct InternalLoad {
    int body1 = 0, body2 = 0;
    Vec3 local_pos{0, 0, 0};     // rigid-body frame
    Vec3 local_normal{0, 0, 0};  // rigid-body frame, into body1
    Vec3 force{0, 0, 0};         // on body1, world frame (orientation is locked)
  };
  dBodyID body = nullptr;          // owned by the world
  std::vector<Vec3> anchor, axis;  // per joint axis, rigid-body frame
  std::vector<InternalLoad> internal;
};

// The multibody hand: 16 ODE bodies, hinges / one universal joint, motors and stops.
class HandModel {
 public:
  HandModel(const HandModelSpec& spec, dWorldID world, dSpaceID space, const Quat& q_hand,
            const Vec3& r_palm, double strength, std::vector<GeomInfo>& geom_infos);

  int body_count() const { return static_cast<int>(geoms_.size()); }
  dBodyID body(int i) const { return bodies_[i]; }
  dGeomID geom(int i) const { return geoms_[i]; }
  const HandModelSpec& spec() const { return spec_; }

  double angle(int axis) const;
  double rate(int axis) const;
  // Velocity command (flexion positive) and the torque cap of one axis's motor.
  void set_motor(int axis, double velocity, double fmax);
  // World anchor and world axis (flexion positive) of one joint axis, current pose.
  void axis_frame(int axis, Vec3& anchor, Vec3& dir) const;
  // Bodies distal of a joint axis (the child and everything attached further out).
  const std::vector<int>& distal(int axis) const { return distal_[axis]; }
  // How far the joints have come apart (constraint violation of the multibody): the largest
  // angle between a hinge axis as carried by its parent and by its child (for the universal thumb
  // CMC, the deviation of its two axes from perpendicular), and the largest distance between a
  // joint's anchor as carried by its two bodies.
  JointDrift joint_drift() const;
  // Moves the bodies onto the joint constraints, proximal joints first: each child (with everything
  // distal of it) is turned by the smallest rotation that aligns its axis with the parent's and
  // shifted so the anchors coincide. The joint angles are kept. The integrator leaves the joints off
  // by round-off (the exact LCP) or more (an iterative solver); the fixed grip must be a posture of the hand.
  void project_onto_joints();
  // Merge the bodies into the fixed grip's one rigid body: the joints and the 16 bodies are destroyed
  // (body() is then invalid), the geoms move onto the new body.
  FixedGrip merge(dWorldID world);

 private:
  struct OdeAxis {
    dJointID joint = nullptr;
    bool universal = false;
    int slot = 0;       // 0: hinge / universal axis 1, 1: universal axis 2
    double sign = 1.0;  // ODE angle = sign * flexion angle
    // anchor and axis in the parent's and in the child's body frame (from the build pose)
    Vec3 anchor_parent{0, 0, 0}, anchor_child{0, 0, 0}, axis_parent{1, 0, 0}, axis_child{1, 0, 0};
  };
  HandModelSpec spec_;
  std::vector<dBodyID> bodies_;
  std::vector<dGeomID> geoms_;
  std::vector<OdeAxis> axes_;
  std::vector<std::vector<int>> distal_;
};

class GripSimulation {
 public:
  GripSimulation(const HandModelSpec& model, const SimSettings& sim, const EvaluationInput& in);
  EvaluationOutput run();

 private:
  struct StepData {
    int handle_contacts = 0;
    std::vector<int> contact_body;     // per external contact
    std::vector<int> contact_other;    // GeomInfo::Kind
    std::vector<dContactGeom> contact_geom;
    std::vector<uint64_t> contact_key;  // identity of the contact across steps
    std::vector<intptr_t> contact_index1, contact_index2;  // its geoms (hand, other): geom data indices
    std::vector<char> contact_speculative;  // a gap closing within the step, not a touch (speculative_margin)
    std::vector<int> internal_body1, internal_body2;  // finger-finger contacts (stage 1)
    std::vector<dContactGeom> internal_geom;
  };

  // stage 2: a contact of the last stage-1 step kept as a point of the rigid hand (seat_contacts)
  struct SeatedContact {
    uint64_t key = 0, pair = 0;
    intptr_t hand_index = 0, other_index = 0;  // geom data indices
    dContactGeom geom{};     // at the merge (normal, geoms)
    Vec3 world{0, 0, 0};     // rest point on the environment, wall frame (the springs' anchor)
    Vec3 local{0, 0, 0};     // the contact point on the hand at the merge, in the rigid hand's frame
  };
  struct RigidState {
    Vec3 pos, vel, avel;
    Quat quat;  // ODE order w,x,y,z
    std::vector<std::pair<uint64_t, double>> friction_scale;  // contacts whose coefficient is scaled
    std::vector<SeatedContact> seated;  // their anchors slide
    // the contact solution of the step that ended in this state (what a result reports of it)
    StepData data;
    std::vector<dJointFeedback> feedback;
    std::vector<double> torques;
    Vec3 support{0, 0, 0}, holding{0, 0, 0};
  };
  enum class Probe { Held, Torque, Slip, NoContact, Unbalanced, Unstable };
  // consecutive judged steps that broke a limit
  struct Violations {
    int torque = 0, residual = 0;
  };

  void build_environment();
  void lock_orientation(dBodyID body);
  void correct_orientation();
  void collide();
  void step();
  void solve_coulomb();
  double friction_scale(uint64_t key) const;
  double contact_stiffness() const;
  double contact_damping() const;
  static uint64_t pair_key(intptr_t hand_index, intptr_t other_index);
  static uint64_t contact_key(intptr_t hand_index, intptr_t other_index, int i);
  bool seated_pair(uint64_t pair) const;
  // spring: a seated contact's tangential spring-damper (rest point s.world), null for the others
  void add_contact(const dContactGeom& geom, intptr_t hand_index, intptr_t other_index, uint64_t key,
                   const SeatedContact* spring = nullptr, double gap = 0.0);
  void collide_speculative(const std::vector<uint64_t>& touching);
  void slide_seated_anchors();
  double friction_ratio(size_t contact) const;
  bool any_nonfinite_or_runaway();
  void record_trajectory();
  // stage 1
  Status stage1(EvaluationOutput& out);
  // fixed grip
  void seat_contacts();
  void fix_grip();
  void compute_joint_torques();
  bool torque_violation() const;
  RigidState save() const;
  void restore(const RigidState& s);
  // What a held step is judged on: Equilibrium = speed, torque limits, contact, travel; NoTorque (the
  // release of the holding force) = all but the torque limits; Contact (the creep windows of a settle)
  // = contact, travel and divergence only, speed and torques are judged in its final window
  enum class Check { Equilibrium, NoTorque, Contact };
  double weight() const;
  double force_residual() const;
  Probe check_equilibrium(Violations& count, Check check = Check::Equilibrium);
  Probe hold(double force, int steps, Check check = Check::Equilibrium);
  Probe settle(double force, int final_steps);
  // next level of the fast search's coarse ramp above f
  double coarse_level(double f) const;
  // the fast search's load path (fast_load_prediction): the next level above the last held one, and
  // one level along it
  struct Crossing {
    double force = std::numeric_limits<double>::infinity();
    bool torque = false;  // a joint torque limit (else the end of the elastic grip)
  };
  double next_level(bool& predicted) const;
  Probe load_level(double force, int final_steps, bool predicted);
  bool sticks_between(const RigidState& a, const RigidState& b) const;
  Crossing limit_crossing(double fa, const RigidState& a, double fb, const RigidState& b, double lo, double hi,
                          bool path_events) const;
  Vec3 creep_velocity() const;
  // stage 2 and its phases
  Status stage2(EvaluationOutput& out);
  Status release(EvaluationOutput& out);
  Status hold_test(EvaluationOutput& out);
  Status load_search(EvaluationOutput& out);
  // restore the last held state, settle at force and judge; a hold becomes the last held state
  Probe probe(double force, int final_steps);
  bool out_of_steps(EvaluationOutput& out) const;
  Status fail(EvaluationOutput& out, Probe p, const std::string& where);
  void capture(EvaluationOutput& out, double force);
  static const char* probe_text(Probe p);

  const SimSettings& sim_;
  EvaluationInput in_;
  OdeScene scene_;
  std::vector<GeomInfo> geom_infos_;
  // the environment grown by speculative_margin (stage 1): where a hand geom comes within the margin
  // of the handle or wall without touching, a contact that stops it at the surface within the step
  SpacePtr margin_space_{dSimpleSpaceCreate(nullptr)};
  std::unique_ptr<HandModel> hand_;
  dJointID lock_ = nullptr;
  dBodyID lock_body_ = nullptr;
  double lock_target_[4] = {1, 0, 0, 0};  // ODE order w,x,y,z
  FixedGrip grip_;  // stage 2: the fixed-grip hand (grip_.body is null in stage 1)
  RigidState held_;        // stage 2: the last held state ...
  double f_held_ = 0.0;    // ... and its support force
  RigidState prev_held_;   // the held level before it (the fast search's linear prediction) ...
  double f_prev_held_ = -1.0;  // ... and its force (< 0: none yet)
  bool predict_levels_ = true;  // false after a predicted level that left the elastic grip
  long s2_start_ = 0;      // step count when stage 2 began
  std::vector<dJointFeedback> feedback_;
  std::vector<dJointFeedback> internal_feedback_;
  std::vector<dJointID> contact_joints_;
  StepData data_;
  // contact key -> scale (< 1) of its friction coefficient that keeps its friction within mu x its
  // final normal force (solve_coulomb); contacts not listed have scale 1
  std::vector<std::pair<uint64_t, double>> friction_scale_;
  std::vector<SeatedContact> seated_;  // stage 2 (seat_contacts)
  std::vector<double> integ_;
  Vec3 palm_integ_{0, 0, 0};
  Vec3 holding_{0, 0, 0};
  Vec3 support_{0, 0, 0};
  std::vector<double> torques_, limits_;
  JointDrift drift_stage1_, drift_fixed_;
  long step_count_ = 0;
  long solves_ = 0;               // stage-2 LCP solves (a step is re-solved until friction is Coulomb)
  long coulomb_unconverged_ = 0;  // stage-2 steps whose friction did not reach Coulomb in coulomb_max_solves
  long stage1_steps_ = 0;
  double step_wall_ = 0.0, collide_wall_ = 0.0;
  std::vector<TrajectoryFrame> trajectory_;
  std::string runaway_;
  long contacts_dropped_ = 0;  // contacts over max_contacts_per_step so far (the evaluation is UNSTABLE)
};

EvaluationOutput evaluate(const HandModelSpec& model, const SimSettings& sim, const EvaluationInput& in);

// Provokes an ODE user-assertion (invalid mass) and returns the message the installed handler
// turned into an exception ("" if ODE did not complain). Proves ODE errors do not abort.
std::string ode_error_selftest();

}  // namespace simcore
