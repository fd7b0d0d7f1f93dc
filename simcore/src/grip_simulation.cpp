#include "simcore/grip_simulation.hpp"

#include <time.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <stdexcept>
#include <string>

namespace simcore {
namespace {

// a contact's friction coefficient is corrected by at most this factor per re-solve (a contact that
// pulls, friction ratio infinite, loses its friction over a few re-solves instead of at once)
constexpr double kMaxFrictionCorrection = 4.0;
// The fast search's predicted levels (fractions of fast_rel_tolerance): a torque limit predicted
// within the coarse level is probed this far past it (the level expected to fail closes the bracket
// within the tolerance of the limit) ...
constexpr double kPastPredictedLimit = 0.5;
// ... a bracket is probed this far below and above the limit its ends' torques predict (two levels
// that close a bracket narrower than the tolerance) ...
constexpr double kPredictedHalfWidth = 0.45;
// ... and a predicted bracket level keeps this fraction of the bracket's width from its ends, so that
// every level shrinks the bracket
constexpr double kBracketMargin = 0.05;

// ROS (x,y,z,w) <-> ODE (w,x,y,z)
void to_ode(const Quat& q, dQuaternion out) {
  out[0] = q[3];
  out[1] = q[0];
  out[2] = q[1];
  out[3] = q[2];
}
Quat from_ode(const dReal* q) { return {q[1], q[2], q[3], q[0]}; }

Vec3 v3(const dReal* p) { return {p[0], p[1], p[2]}; }

Vec3 mat_vec(const dMatrix3 R, const Vec3& v) {
  dVector3 in{v[0], v[1], v[2], 0}, out;
  dMultiply0_331(out, R, in);
  return v3(out);
}

Vec3 rotate(const Quat& q, const Vec3& v) {
  dQuaternion oq;
  to_ode(q, oq);
  dMatrix3 R;
  dRfromQ(R, oq);
  return mat_vec(R, v);
}

Quat qmul(const Quat& a, const Quat& b) {
  dQuaternion oa, ob, oc;
  to_ode(a, oa);
  to_ode(b, ob);
  dQMultiply0(oc, oa, ob);
  return from_ode(oc);
}

Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }
Vec3 scale(const Vec3& a, double k) { return {a[0] * k, a[1] * k, a[2] * k}; }
Vec3 add(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
// ODE's own tangent directions of a contact (dPlaneSpace of its normal): the axes of the Approx1
// friction pyramid and of its friction rows
std::array<Vec3, 2> pyramid_tangents(const Vec3& normal) {
  dVector3 nd{normal[0], normal[1], normal[2], 0}, t1, t2;
  dPlaneSpace(nd, t1, t2);
  return {v3(t1), v3(t2)};
}
Vec3 body_point(dBodyID b, const Vec3& local) {
  dVector3 w;
  dBodyGetRelPointPos(b, local[0], local[1], local[2], w);
  return v3(w);
}
Vec3 body_vector(dBodyID b, const Vec3& local) {
  dVector3 w;
  dBodyVectorToWorld(b, local[0], local[1], local[2], w);
  return v3(w);
}
Vec3 local_point(dBodyID b, const Vec3& world) {
  dVector3 l;
  dBodyGetPosRelPoint(b, world[0], world[1], world[2], l);
  return v3(l);
}
Vec3 local_vector(dBodyID b, const Vec3& world) {
  dVector3 l;
  dBodyVectorFromWorld(b, world[0], world[1], world[2], l);
  return v3(l);
}
double angle_between(const Vec3& a, const Vec3& b) {
  return std::atan2(norm(cross(a, b)), dot(a, b));
}
// The smallest rotation (ODE rotation matrix) that turns unit vector a onto unit vector b.
void rotation_between(const Vec3& a, const Vec3& b, dMatrix3 R) {
  Vec3 c = cross(a, b);
  double s = norm(c);
  double angle = std::atan2(s, dot(a, b));
  if (s < 1e-15) {
    dRSetIdentity(R);
    return;
  }
  dRFromAxisAndAngle(R, c[0], c[1], c[2], angle);
}

bool finite3(const dReal* p) { return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]); }

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

void set_mass(dMass& m, const BodySpec& b) {
  if (b.inertia[0] > 0 && b.inertia[1] > 0 && b.inertia[2] > 0) {
    dMassSetParameters(&m, b.mass, 0, 0, 0, b.inertia[0], b.inertia[1], b.inertia[2], 0, 0, 0);
  } else if (b.shape == "box") {
    dMassSetBoxTotal(&m, b.mass, b.size[0], b.size[1], b.size[2]);
  } else {
    dMassSetCapsuleTotal(&m, b.mass, 3, b.radius, b.length);
  }
}

}  // namespace

MassProperties mass_properties(const BodySpec& body) {
  OdeRuntime::ensure_initialised();
  dMass m;
  set_mass(m, body);
  MassProperties out;
  out.mass = m.mass;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out.inertia[r * 3 + c] = m.I[r * 4 + c];
  return out;
}

void validate_settings(const SimSettings& sim) {
  auto reject = [](const char* name, const std::string& why) {
    throw std::invalid_argument(std::string("simulation.") + name + ": " + why);
  };
#define SIMCORE_CHECK_FINITE(type, name) \
  if (!std::isfinite(static_cast<double>(sim.name))) reject(#name, "not finite");
  SIMCORE_SIM_SETTINGS(SIMCORE_CHECK_FINITE)
#undef SIMCORE_CHECK_FINITE
  // the Eq. 1 contact and the integrator need these strictly positive, the error-reduction
  // parameters below 1 (ODE's own range)
  if (!(sim.time_step > 0)) reject("time_step", "must be > 0");
  if (!(sim.erp > 0 && sim.erp < 1)) reject("erp", "must be in (0, 1)");
  if (!(sim.cfm > 0)) reject("cfm", "must be > 0");
  if (!(sim.world_erp > 0 && sim.world_erp <= 1)) reject("world_erp", "must be in (0, 1]");
  if (sim.mu < 0) reject("mu", "must be >= 0");
  if (sim.quickstep_iterations < 1 || sim.quickstep_iterations > kMaxQuickStepIterations)
    reject("quickstep_iterations", "must be 1.." + std::to_string(kMaxQuickStepIterations) +
                                       ": from iteration 8 on ODE reorders rows with a process-global random seed, "
                                       "which breaks bit-for-bit determinism between threads");
  if (sim.max_contacts_per_pair < 1 || sim.max_contacts_per_pair > kMaxContactsPerPair)
    reject("max_contacts_per_pair", "must be 1.." + std::to_string(kMaxContactsPerPair));
  // counts of steps, windows and solves: a zero would end a phase before it ran
  const std::pair<const char*, int> at_least_one[] = {
      {"max_contacts_per_step", sim.max_contacts_per_step},
      {"coulomb_max_solves", sim.coulomb_max_solves},
      {"stage1_settle_steps", sim.stage1_settle_steps},
      {"stage1_settle_check_steps", sim.stage1_settle_check_steps},
      {"stage1_max_steps", sim.stage1_max_steps},
      {"release_steps", sim.release_steps},
      {"torque_violation_steps", sim.torque_violation_steps},
      {"ramp_hold_steps", sim.ramp_hold_steps},
      {"fast_probe_steps", sim.fast_probe_steps},
      {"settle_window_steps", sim.settle_window_steps},
      {"stage2_max_steps", sim.stage2_max_steps}};
  for (const auto& [name, value] : at_least_one)
    if (value < 1) reject(name, "must be >= 1");
  const std::pair<const char*, double> not_negative[] = {
      {"stage1_min_steps", sim.stage1_min_steps}, {"release_alternations", sim.release_alternations},
      {"settle_jumps", sim.settle_jumps},         {"coulomb_tolerance", sim.coulomb_tolerance},
      {"coulomb_abs_tolerance", sim.coulomb_abs_tolerance}, {"torque_tolerance", sim.torque_tolerance},
      {"equilibrium_force_residual", sim.equilibrium_force_residual}, {"settle_max_jump", sim.settle_max_jump},
      {"speculative_margin", sim.speculative_margin}, {"seated_lift_off", sim.seated_lift_off}};
  for (const auto& [name, value] : not_negative)
    if (value < 0) reject(name, "must be >= 0");
  const std::pair<const char*, int> switches[] = {{"stage1_exact_lcp", sim.stage1_exact_lcp},
                                                  {"seat_contacts", sim.seat_contacts},
                                                  {"fast_load_prediction", sim.fast_load_prediction}};
  for (const auto& [name, value] : switches)
    if (value != 0 && value != 1) reject(name, "must be 0 or 1");
  if (!(sim.fast_prediction_fraction > 0 && sim.fast_prediction_fraction <= 1))
    reject("fast_prediction_fraction", "must be in (0, 1]");
  if (!(sim.fast_rel_tolerance > 0 && sim.fast_rel_tolerance < 1)) reject("fast_rel_tolerance", "must be in (0, 1)");
  // both are >= 1 here (at_least_one above)
  if (sim.stage1_settle_steps % sim.stage1_settle_check_steps != 0)
    reject("stage1_settle_check_steps", "must divide stage1_settle_steps (the window is judged on whole checks)");
}

void validate_model(const HandModelSpec& model) {
  if (model.bodies.empty() || model.bodies[0].shape != "box")
    throw std::invalid_argument("hand_model.bodies: the first body must be the palm box");
  for (const auto& b : model.bodies) {
    if (!(b.mass > 0)) throw std::invalid_argument("hand_model." + b.name + ".mass must be > 0");
    bool any_inertia = b.inertia[0] != 0 || b.inertia[1] != 0 || b.inertia[2] != 0;
    if (any_inertia && !(b.inertia[0] > 0 && b.inertia[1] > 0 && b.inertia[2] > 0))
      throw std::invalid_argument("hand_model." + b.name + ".inertia must be > 0");
    if (b.shape == "box") {
      for (double s : b.size)
        if (!(s > 0)) throw std::invalid_argument("hand_model." + b.name + ".size must be > 0");
    } else if (b.shape == "capsule") {
      if (!(b.radius > 0) || !(b.length > 0))
        throw std::invalid_argument("hand_model." + b.name + ": capsule radius/length must be > 0");
    } else {
      throw std::invalid_argument("hand_model." + b.name + ".shape must be box or capsule");
    }
  }
  const int n = static_cast<int>(model.bodies.size());
  for (const auto& a : model.axes) {
    if (a.parent < 0 || a.parent >= n || a.child <= 0 || a.child >= n || a.parent == a.child)
      throw std::invalid_argument("joints." + a.name + ": bad parent/child");
    if (!(a.lower <= 0.0 && a.upper >= 0.0))
      throw std::invalid_argument("joints." + a.name + ": ROM must contain 0 (the straight start pose)");
    if (!(a.max_torque > 0)) throw std::invalid_argument("joints." + a.name + ".max_torque must be > 0");
    if (!(norm(a.axis) > 0)) throw std::invalid_argument("joints." + a.name + ".axis must be non-zero");
  }
}

// ---------------------------------------------------------------------------------------------
// HandModel

HandModel::HandModel(const HandModelSpec& spec, dWorldID world, dSpaceID space, const Quat& q_hand,
                     const Vec3& r_palm, double strength, std::vector<GeomInfo>& geom_infos)
    : spec_(spec) {
  for (const auto& b : spec_.bodies) {
    dBodyID body = dBodyCreate(world);
    dMass m;
    set_mass(m, b);
    dBodySetMass(body, &m);
    Vec3 p = rotate(q_hand, b.position);
    dBodySetPosition(body, r_palm[0] + p[0], r_palm[1] + p[1], r_palm[2] + p[2]);
    dQuaternion oq;
    to_ode(qmul(q_hand, b.orientation), oq);
    dBodySetQuaternion(body, oq);
    dGeomID g = b.shape == "box" ? dCreateBox(space, b.size[0], b.size[1], b.size[2])
                                 : dCreateCapsule(space, b.radius, b.length);
    dGeomSetBody(g, body);
    GeomInfo info;
    info.kind = GeomInfo::Hand;
    info.body = static_cast<int>(bodies_.size());
    info.finger = b.finger;
    geom_infos.push_back(info);
    dGeomSetData(g, reinterpret_cast<void*>(static_cast<intptr_t>(geom_infos.size())));
    bodies_.push_back(body);
    geoms_.push_back(g);
  }
  const int naxes = static_cast<int>(spec_.axes.size());
  axes_.resize(naxes);
  for (int i = 0; i < naxes; ++i) {
    const AxisSpec& a = spec_.axes[i];
    const bool universal = i + 1 < naxes && spec_.axes[i + 1].parent == a.parent &&
                           spec_.axes[i + 1].child == a.child;
    dBodyID parent = bodies_[a.parent], child = bodies_[a.child];
    Vec3 anchor = rotate(q_hand, a.anchor);
    for (int k = 0; k < 3; ++k) anchor[k] += r_palm[k];
    if (universal) {
      const AxisSpec& a2 = spec_.axes[i + 1];
      Vec3 ax1 = rotate(q_hand, a.axis), ax2 = rotate(q_hand, a2.axis);
      dJointID j = dJointCreateUniversal(world, nullptr);
      dJointAttach(j, parent, child);
      dJointSetUniversalAnchor(j, anchor[0], anchor[1], anchor[2]);
      dJointSetUniversalAxis1(j, ax1[0], ax1[1], ax1[2]);
      dJointSetUniversalAxis2(j, ax2[0], ax2[1], ax2[2]);
      axes_[i] = {j, true, 0, 1.0};
      axes_[i + 1] = {j, true, 1, 1.0};
      // sign of ODE's angle rate for a unit flexion rate of the child about each axis
      for (int s = 0; s < 2; ++s) {
        const Vec3& ax = s == 0 ? ax1 : ax2;
        dBodySetAngularVel(child, ax[0], ax[1], ax[2]);
        double r = s == 0 ? dJointGetUniversalAngle1Rate(j) : dJointGetUniversalAngle2Rate(j);
        axes_[i + s].sign = r >= 0 ? 1.0 : -1.0;
      }
      dBodySetAngularVel(child, 0, 0, 0);
      for (int s = 0; s < 2; ++s) {
        const AxisSpec& as = spec_.axes[i + s];
        double sg = axes_[i + s].sign;
        double lo = sg > 0 ? as.lower : -as.upper, hi = sg > 0 ? as.upper : -as.lower;
        dJointSetUniversalParam(j, s == 0 ? dParamLoStop : dParamLoStop2, lo);
        dJointSetUniversalParam(j, s == 0 ? dParamHiStop : dParamHiStop2, hi);
        dJointSetUniversalParam(j, s == 0 ? dParamFMax : dParamFMax2, as.max_torque * strength);
      }
      ++i;
    } else {
      Vec3 ax = rotate(q_hand, a.axis);
      dJointID j = dJointCreateHinge(world, nullptr);
      dJointAttach(j, parent, child);
      dJointSetHingeAnchor(j, anchor[0], anchor[1], anchor[2]);
      dJointSetHingeAxis(j, ax[0], ax[1], ax[2]);
      dBodySetAngularVel(child, ax[0], ax[1], ax[2]);
      double r = dJointGetHingeAngleRate(j);
      dBodySetAngularVel(child, 0, 0, 0);
      double sg = r >= 0 ? 1.0 : -1.0;
      axes_[i] = {j, false, 0, sg};
      double lo = sg > 0 ? a.lower : -a.upper, hi = sg > 0 ? a.upper : -a.lower;
      dJointSetHingeParam(j, dParamLoStop, lo);
      dJointSetHingeParam(j, dParamHiStop, hi);
      dJointSetHingeParam(j, dParamFMax, a.max_torque * strength);
    }
  }
  // each axis's anchor and direction in its parent's and its child's body frame (build pose)
  for (int i = 0; i < naxes; ++i) {
    const AxisSpec& a = spec_.axes[i];
    Vec3 anchor = add(rotate(q_hand, a.anchor), r_palm), ax = rotate(q_hand, a.axis);
    OdeAxis& o = axes_[i];
    o.anchor_parent = local_point(bodies_[a.parent], anchor);
    o.anchor_child = local_point(bodies_[a.child], anchor);
    o.axis_parent = local_vector(bodies_[a.parent], ax);
    o.axis_child = local_vector(bodies_[a.child], ax);
  }
  // distal body sets
  distal_.resize(naxes);
  for (int i = 0; i < naxes; ++i) {
    std::vector<int> set{spec_.axes[i].child};
    bool grown = true;
    while (grown) {
      grown = false;
      for (const auto& a : spec_.axes) {
        bool has_parent = std::find(set.begin(), set.end(), a.parent) != set.end();
        bool has_child = std::find(set.begin(), set.end(), a.child) != set.end();
        if (has_parent && !has_child) {
          set.push_back(a.child);
          grown = true;
        }
      }
    }
    distal_[i] = set;
  }
}

double HandModel::angle(int i) const {
  const OdeAxis& a = axes_[i];
  double v = a.universal ? (a.slot == 0 ? dJointGetUniversalAngle1(a.joint) : dJointGetUniversalAngle2(a.joint))
                         : dJointGetHingeAngle(a.joint);
  return a.sign * v;
}

double HandModel::rate(int i) const {
  const OdeAxis& a = axes_[i];
  double v = a.universal ? (a.slot == 0 ? dJointGetUniversalAngle1Rate(a.joint)
                                        : dJointGetUniversalAngle2Rate(a.joint))
                         : dJointGetHingeAngleRate(a.joint);
  return a.sign * v;
}

void HandModel::set_motor(int i, double velocity, double fmax) {
  const OdeAxis& a = axes_[i];
  if (a.universal) {
    dJointSetUniversalParam(a.joint, a.slot == 0 ? dParamVel : dParamVel2, a.sign * velocity);
    dJointSetUniversalParam(a.joint, a.slot == 0 ? dParamFMax : dParamFMax2, fmax);
  } else {
    dJointSetHingeParam(a.joint, dParamVel, a.sign * velocity);
    dJointSetHingeParam(a.joint, dParamFMax, fmax);
  }
}

void HandModel::axis_frame(int i, Vec3& anchor, Vec3& dir) const {
  const OdeAxis& a = axes_[i];
  dVector3 p, d;
  if (a.universal) {
    dJointGetUniversalAnchor(a.joint, p);
    if (a.slot == 0)
      dJointGetUniversalAxis1(a.joint, d);
    else
      dJointGetUniversalAxis2(a.joint, d);
  } else {
    dJointGetHingeAnchor(a.joint, p);
    dJointGetHingeAxis(a.joint, d);
  }
  anchor = v3(p);
  // the world axis as set at build time (positive child rotation about it = flexion); the
  // measured sign only maps ODE's angle convention, not the physical axis
  dir = v3(d);
}

JointDrift HandModel::joint_drift() const {
  JointDrift d;
  const int n = static_cast<int>(axes_.size());
  for (int i = 0; i < n; ++i) {
    const OdeAxis& a = axes_[i];
    if (a.universal && a.slot == 1) continue;  // the universal joint is judged at its first axis
    dBodyID p = bodies_[spec_.axes[i].parent], c = bodies_[spec_.axes[i].child];
    Vec3 ap = body_vector(p, a.axis_parent);
    double off = a.universal ? std::fabs(0.5 * M_PI - angle_between(ap, body_vector(c, axes_[i + 1].axis_child)))
                             : angle_between(ap, body_vector(c, a.axis_child));
    d.off_axis = std::max(d.off_axis, off);
    d.separation = std::max(d.separation, norm(sub(body_point(p, a.anchor_parent), body_point(c, a.anchor_child))));
  }
  return d;
}

void HandModel::project_onto_joints() {
  const int n = static_cast<int>(axes_.size());
  for (int i = 0; i < n; ++i) {
    const OdeAxis& a = axes_[i];
    if (a.universal && a.slot == 1) continue;
    dBodyID p = bodies_[spec_.axes[i].parent], c = bodies_[spec_.axes[i].child];
    Vec3 target, current;
    if (a.universal) {  // axis 2 (carried by the child) back perpendicular to axis 1 (the parent's)
      Vec3 a1 = body_vector(p, a.axis_parent);
      current = body_vector(c, axes_[i + 1].axis_child);
      target = sub(current, scale(a1, dot(current, a1)));
      target = scale(target, 1.0 / norm(target));
    } else {
      target = body_vector(p, a.axis_parent);
      current = body_vector(c, a.axis_child);
    }
    dMatrix3 R;
    rotation_between(current, target, R);
    const Vec3 pivot = body_point(c, a.anchor_child), anchor = body_point(p, a.anchor_parent);
    for (int b : distal_[i]) {
      dBodyID body = bodies_[b];
      Vec3 x = add(anchor, mat_vec(R, sub(v3(dBodyGetPosition(body)), pivot)));
      dMatrix3 Rb;
      dMultiply0_333(Rb, R, dBodyGetRotation(body));
      dBodySetPosition(body, x[0], x[1], x[2]);
      dBodySetRotation(body, Rb);
    }
  }
}

FixedGrip HandModel::merge(dWorldID world) {
  FixedGrip grip;
  const int n = static_cast<int>(axes_.size());
  std::vector<Vec3> anchor(n), axis(n);
  for (int i = 0; i < n; ++i) axis_frame(i, anchor[i], axis[i]);
  // one rigid body with all geoms at their current poses, mass properties summed, momentum kept
  dMass total;
  dMassSetZero(&total);
  Vec3 vel{0, 0, 0};
  for (dBodyID b : bodies_) {
    dMass m;
    dBodyGetMass(b, &m);
    dMassRotate(&m, dBodyGetRotation(b));
    const dReal* p = dBodyGetPosition(b);
    dMassTranslate(&m, p[0], p[1], p[2]);
    dMassAdd(&total, &m);
    const dReal* v = dBodyGetLinearVel(b);
    for (int a = 0; a < 3; ++a) vel[a] += m.mass * v[a];
  }
  Vec3 com{total.c[0], total.c[1], total.c[2]};
  for (auto& x : vel) x /= total.mass;
  dMassTranslate(&total, -com[0], -com[1], -com[2]);
  grip.body = dBodyCreate(world);
  dBodySetPosition(grip.body, com[0], com[1], com[2]);
  dBodySetMass(grip.body, &total);
  dBodySetLinearVel(grip.body, vel[0], vel[1], vel[2]);
  for (dGeomID g : geoms_) {
    const Vec3 p = v3(dGeomGetPosition(g));
    dQuaternion q;
    dGeomGetQuaternion(g, q);
    dGeomSetBody(g, grip.body);
    dGeomSetOffsetWorldPosition(g, p[0], p[1], p[2]);
    dGeomSetOffsetWorldQuaternion(g, q);
  }
  // joint anchors and axes move with the rigid hand from now on: kept in its body frame
  grip.anchor.resize(n);
  grip.axis.resize(n);
  for (int i = 0; i < n; ++i) {
    grip.anchor[i] = local_point(grip.body, anchor[i]);
    grip.axis[i] = local_vector(grip.body, axis[i]);
  }
  dJointID last = nullptr;
  for (auto& a : axes_) {
    if (a.joint != last) dJointDestroy(a.joint);
    last = a.joint;
    a.joint = nullptr;
  }
  for (dBodyID b : bodies_) dBodyDestroy(b);
  bodies_.clear();  // the multibody is gone; its geoms belong to the fixed grip's body
  return grip;
}

// ---------------------------------------------------------------------------------------------
// GripSimulation

GripSimulation::GripSimulation(const HandModelSpec& model, const SimSettings& sim, const EvaluationInput& in)
    : sim_(sim), in_(in) {
  dWorldID w = scene_.world.get();
  dWorldSetGravity(w, 0, in.gravity ? -sim.gravity : 0.0, 0);
  dWorldSetERP(w, sim.world_erp);
  dWorldSetCFM(w, sim.world_cfm);
  dWorldSetQuickStepNumIterations(w, sim.quickstep_iterations);
  dWorldSetQuickStepW(w, sim.quickstep_sor);
  dWorldSetAutoDisableFlag(w, 0);
  dWorldSetContactSurfaceLayer(w, 0.0);
  build_environment();
  hand_ = std::make_unique<HandModel>(model, w, scene_.space.get(), in.hand_orientation,
                                      in.palm_position_init, in.strength, geom_infos_);
  // palm orientation lock: angular motor to the static environment, zero velocity on 3 axes
  lock_orientation(hand_->body(0));
  feedback_.resize(sim.max_contacts_per_step);
  internal_feedback_.resize(sim.max_contacts_per_step);
  contact_joints_.reserve(sim.max_contacts_per_step);
  integ_.assign(model.axes.size(), 0.0);
  limits_.resize(model.axes.size());
  for (size_t i = 0; i < model.axes.size(); ++i) limits_[i] = model.axes[i].max_torque * in.strength;
  torques_.assign(model.axes.size(), 0.0);
}

// Orientation lock: an angular motor to the static environment with zero velocity on the three
// world axes (Algorithm 1 line 1, "fix hand orientation with constraint equations").
void GripSimulation::lock_orientation(dBodyID body) {
  lock_body_ = body;
  const dReal* q = dBodyGetQuaternion(body);
  for (int i = 0; i < 4; ++i) lock_target_[i] = q[i];
  lock_ = dJointCreateAMotor(scene_.world.get(), nullptr);
  dJointAttach(lock_, body, nullptr);
  dJointSetAMotorMode(lock_, dAMotorUser);
  dJointSetAMotorNumAxes(lock_, 3);
  dJointSetAMotorAxis(lock_, 0, 0, 1, 0, 0);
  dJointSetAMotorAxis(lock_, 1, 0, 0, 1, 0);
  dJointSetAMotorAxis(lock_, 2, 0, 0, 0, 1);
  for (int p : {dParamVel, dParamVel2, dParamVel3}) dJointSetAMotorParam(lock_, p, 0.0);
  for (int p : {dParamFMax, dParamFMax2, dParamFMax3})
    dJointSetAMotorParam(lock_, p, sim_.orientation_lock_max_torque);
}

// The lock's velocity constraint drifts with QuickStep's finite iterations; command the angular
// velocity that removes the orientation error at orientation_lock_rate (1/s), like a joint ERP.
void GripSimulation::correct_orientation() {
  const dReal* q = dBodyGetQuaternion(lock_body_);
  dQuaternion inv{lock_target_[0], -lock_target_[1], -lock_target_[2], -lock_target_[3]}, cur, err;
  for (int i = 0; i < 4; ++i) cur[i] = q[i];
  dQMultiply0(err, cur, inv);  // world-frame rotation from target to current
  if (err[0] < 0)
    for (double& x : err) x = -x;
  double sn = std::sqrt(err[1] * err[1] + err[2] * err[2] + err[3] * err[3]);
  double angle = 2.0 * std::atan2(sn, err[0]);
  double k = sn > 1e-12 ? angle / sn : 2.0;
  const int vel[3] = {dParamVel, dParamVel2, dParamVel3};
  for (int a = 0; a < 3; ++a) dJointSetAMotorParam(lock_, vel[a], -sim_.orientation_lock_rate * k * err[a + 1]);
}

void GripSimulation::build_environment() {
  dSpaceID s = scene_.space.get();
  dGeomID wall = dCreatePlane(s, 0, 0, 1, 0);
  geom_infos_.push_back({GeomInfo::Wall, -1, -1});
  dGeomSetData(wall, reinterpret_cast<void*>(static_cast<intptr_t>(geom_infos_.size())));
  const HandleGeometry& h = in_.handle;
  dGeomID box = dCreateBox(s, h.width, h.height, h.depth);
  dMatrix3 R;
  dRFromAxisAndAngle(R, 1, 0, 0, h.inclination);
  // box centre at (0, 0, depth/2) in the handle frame, rotated about x through the base centre
  dVector3 c{0, 0, h.depth / 2, 0}, cw;
  dMultiply0_331(cw, R, c);
  dGeomSetPosition(box, cw[0], cw[1], cw[2]);
  dGeomSetRotation(box, R);
  geom_infos_.push_back({GeomInfo::Handle, -1, -1});
  dGeomSetData(box, reinterpret_cast<void*>(static_cast<intptr_t>(geom_infos_.size())));
  const double m = sim_.speculative_margin;
  if (m > 0) {
    dGeomID wall_m = dCreatePlane(margin_space_.get(), 0, 0, 1, m);
    dGeomSetData(wall_m, dGeomGetData(wall));
    dGeomID box_m = dCreateBox(margin_space_.get(), h.width + 2 * m, h.height + 2 * m, h.depth + 2 * m);
    dGeomSetPosition(box_m, cw[0], cw[1], cw[2]);
    dGeomSetRotation(box_m, R);
    dGeomSetData(box_m, dGeomGetData(box));
  }
}

// Speculative contacts (stage 1): the Eq. 1 contact only exists once the geoms overlap, so a fingertip
// closing at v reaches about v h into the handle before its contact is found, and that depth (1.3 mm
// at h = 1 ms, 0.03 mm at h/2 on big_jug) stays in the grip. A hand geom within speculative_margin of
// the handle or wall that does not touch it gets a contact whose normal row allows it to approach by
// its gap within the step (ODE's motionN = -gap / h on a zero depth): inactive unless the geom would
// cross the surface, then it stops there, as the over-damped contact does within microseconds.
void GripSimulation::collide_speculative(const std::vector<uint64_t>& touching) {
  const double m = sim_.speculative_margin;
  const int maxc = std::min(std::max(1, sim_.max_contacts_per_pair), kMaxContactsPerPair);
  dContactGeom contacts[kMaxContactsPerPair];
  for (int i = 0; i < hand_->body_count(); ++i) {
    dGeomID gh = hand_->geom(i);
    const auto hi = reinterpret_cast<intptr_t>(dGeomGetData(gh));
    for (int e = 0; e < dSpaceGetNumGeoms(margin_space_.get()); ++e) {
      dGeomID ge = dSpaceGetGeom(margin_space_.get(), e);
      const auto ei = reinterpret_cast<intptr_t>(dGeomGetData(ge));
      const uint64_t pair = pair_key(hi, ei);
      if (std::find(touching.begin(), touching.end(), pair) != touching.end()) continue;
      const int n = dCollide(gh, ge, maxc, contacts, sizeof(dContactGeom));
      for (int c = 0; c < n; ++c) {
        const double gap = m - contacts[c].depth;
        if (!(gap > 0)) continue;  // the grown box's corners reach further than the margin
        contacts[c].depth = 0.0;
        add_contact(contacts[c], hi, ei, contact_key(hi, ei, c), nullptr, gap);
      }
    }
  }
}

void GripSimulation::collide() {
  auto t0 = Clock::now();
  dJointGroupEmpty(scene_.contacts.get());
  contact_joints_.clear();
  data_.handle_contacts = 0;
  data_.contact_body.clear();
  data_.contact_other.clear();
  data_.contact_geom.clear();
  data_.contact_key.clear();
  data_.contact_index1.clear();
  data_.contact_index2.clear();
  data_.contact_speculative.clear();
  data_.internal_body1.clear();
  data_.internal_body2.clear();
  data_.internal_geom.clear();
  struct Ctx {
    GripSimulation* self;
    std::vector<uint64_t> touching;  // hand-environment pairs with contacts
  } ctx{this, {}};
  auto cb = [](void* p, dGeomID o1, dGeomID o2) {
    GripSimulation* self = static_cast<Ctx*>(p)->self;
    auto idx1 = reinterpret_cast<intptr_t>(dGeomGetData(o1));
    auto idx2 = reinterpret_cast<intptr_t>(dGeomGetData(o2));
    if (idx1 <= 0 || idx2 <= 0) return;
    GeomInfo g1 = self->geom_infos_[idx1 - 1], g2 = self->geom_infos_[idx2 - 1];
    if (g1.kind != GeomInfo::Hand && g2.kind != GeomInfo::Hand) return;
    if (g1.kind != GeomInfo::Hand) {
      std::swap(o1, o2);
      std::swap(g1, g2);
      std::swap(idx1, idx2);
    }
    bool internal = g2.kind == GeomInfo::Hand;
    if (internal) {
      // finger-finger of different fingers only (never the palm, never within a finger)
      if (g1.finger < 0 || g2.finger < 0 || g1.finger == g2.finger) return;
      if (self->grip_.body) return;  // one rigid body in stage 2
    }
    // a pair seated at the merge keeps its stage-1 contacts (seat_contacts)
    if (!internal && self->grip_.body && self->seated_pair(pair_key(idx1, idx2))) return;
    const int maxc = std::max(1, self->sim_.max_contacts_per_pair);
    dContact contacts[kMaxContactsPerPair];
    int n = dCollide(o1, o2, std::min(maxc, kMaxContactsPerPair), &contacts[0].geom, sizeof(dContact));
    for (int i = 0; i < n; ++i)
      self->add_contact(contacts[i].geom, idx1, idx2, contact_key(idx1, idx2, i));
    if (n > 0 && !internal) static_cast<Ctx*>(p)->touching.push_back(pair_key(idx1, idx2));
  };
  dSpaceCollide(scene_.space.get(), &ctx, cb);
  if (!grip_.body && sim_.speculative_margin > 0) collide_speculative(ctx.touching);
  for (const auto& s : seated_) {
    // where the seated point is now: it moves with the rigid hand, its depth with the hand's
    // motion along the normal (the handle's faces and the wall are planes)
    dContactGeom g = s.geom;
    const Vec3 p = body_point(grip_.body, s.local);
    g.depth = -dot(sub(p, s.world), v3(s.geom.normal));
    // lifted off (it comes back when the hand returns); the merge leaves it at zero depth up to round-off
    if (g.depth < -sim_.seated_lift_off) continue;
    g.depth = std::max(0.0, g.depth);
    for (int a = 0; a < 3; ++a) g.pos[a] = p[a];
    add_contact(g, s.hand_index, s.other_index, s.key, &s);
  }
  collide_wall_ += seconds_since(t0);
}

uint64_t GripSimulation::pair_key(intptr_t hand_index, intptr_t other_index) {
  return (static_cast<uint64_t>(hand_index) << 32) ^ (static_cast<uint64_t>(other_index) << 8);
}

// contact identity across steps: (hand geom, other geom, index within the pair)
uint64_t GripSimulation::contact_key(intptr_t hand_index, intptr_t other_index, int i) {
  return pair_key(hand_index, other_index) ^ static_cast<uint64_t>(i);
}

bool GripSimulation::seated_pair(uint64_t pair) const {
  for (const auto& s : seated_)
    if (s.pair == pair) return true;
  return false;
}

void GripSimulation::add_contact(const dContactGeom& geom, intptr_t hand_index, intptr_t other_index, uint64_t key,
                                 const SeatedContact* spring, double gap) {
  const GeomInfo& g1 = geom_infos_[hand_index - 1];
  const GeomInfo& g2 = geom_infos_[other_index - 1];
  if (static_cast<int>(contact_joints_.size()) >= sim_.max_contacts_per_step) {
    ++contacts_dropped_;  // the step is judged UNSTABLE (any_nonfinite_or_runaway)
    return;
  }
  const bool internal = g2.kind == GeomInfo::Hand;
  dContact c{};
  c.geom = geom;
  c.surface.mode = dContactSoftERP | dContactSoftCFM | dContactApprox1;
  c.surface.mu = sim_.mu;
  c.surface.soft_erp = sim_.erp;
  c.surface.soft_cfm = sim_.cfm;
  if (gap > 0) {
    c.surface.mode |= dContactMotionN;
    c.surface.motionN = -gap / sim_.time_step;
  }
  if (!internal && grip_.body) {
    // stage 2: Coulomb friction. ODE's Approx1 pyramid bounds the friction by mu x the normal force
    // the Dantzig LCP has when it adds the friction row, not by the final one; the contact's own
    // coefficient scale (solve_coulomb) corrects that
    c.surface.mu = sim_.mu * friction_scale(key);
    if (spring) {
      // a seated contact is Eq. 1's spring-damper in its tangent plane too, pulling the hand back
      // to its rest point: force -k (delta + h v) - d v per friction row, i.e. the row's velocity
      // target -k delta / (h k + d) with constraint force mixing 1 / (h k + d) (ODE's motion and
      // slip); the Approx1 bounds still cap it at mu n, and slide_seated_anchors moves the rest
      // point of a contact that slides. With rigid friction rows the friction of several sticking
      // contacts of the rigid hand is statically indeterminate, and the split the LCP picked (and
      // with it the joint that reached its limit first) changed with the step
      const double k = contact_stiffness(), hkd = sim_.time_step * k + contact_damping();
      const Vec3 delta = sub(v3(geom.pos), spring->world);
      const auto t = pyramid_tangents(v3(geom.normal));
      c.surface.mode |= dContactMotion1 | dContactMotion2 | dContactSlip1 | dContactSlip2;
      c.surface.motion1 = -k * dot(delta, t[0]) / hkd;
      c.surface.motion2 = -k * dot(delta, t[1]) / hkd;
      c.surface.slip1 = c.surface.slip2 = 1.0 / hkd;
    }
  }
  dJointID j = dJointCreateContact(scene_.world.get(), scene_.contacts.get(), &c);
  dJointAttach(j, dGeomGetBody(geom.g1), internal ? dGeomGetBody(geom.g2) : nullptr);
  if (internal) {
    const size_t k = data_.internal_geom.size();
    if (k < internal_feedback_.size()) {
      dJointSetFeedback(j, &internal_feedback_[k]);
      data_.internal_body1.push_back(g1.body);
      data_.internal_body2.push_back(g2.body);
      data_.internal_geom.push_back(c.geom);
    }
  } else {
    dJointSetFeedback(j, &feedback_[data_.contact_geom.size()]);
    data_.contact_body.push_back(g1.body);
    data_.contact_other.push_back(g2.kind);
    data_.contact_geom.push_back(c.geom);
    data_.contact_key.push_back(key);
    data_.contact_index1.push_back(hand_index);
    data_.contact_index2.push_back(other_index);
    data_.contact_speculative.push_back(gap > 0);
    if (g2.kind == GeomInfo::Handle && !(gap > 0)) ++data_.handle_contacts;
  }
  contact_joints_.push_back(j);
}

void GripSimulation::step() {
  correct_orientation();
  auto t0 = Clock::now();
  // stage1_exact_lcp: stage 1 with ODE's exact LCP (Dantzig) too; QuickStep's few SOR iterations
  // leave stage 1 chaotic (a start moved by 10 um changes F_max by up to 23 %, simcore/README.md)
  if (grip_.body) {
    solve_coulomb();
    slide_seated_anchors();
  } else if (sim_.stage1_exact_lcp)
    dWorldStep(scene_.world.get(), sim_.time_step);
  else
    dWorldQuickStep(scene_.world.get(), sim_.time_step);
  step_wall_ += seconds_since(t0);
  ++step_count_;
  if (in_.trajectory_every > 0 && step_count_ % in_.trajectory_every == 0) record_trajectory();
}

// Coulomb on a seated contact's tangential spring: where the spring would pull harder than mu n
// (per pyramid component, ODE's dPlaneSpace tangents) the contact slides, and its rest point follows
// so that the spring carries exactly mu n there.
void GripSimulation::slide_seated_anchors() {
  if (seated_.empty()) return;
  const double k = contact_stiffness();
  for (size_t c = 0; c < data_.contact_geom.size(); ++c) {
    for (auto& s : seated_) {
      if (s.key != data_.contact_key[c]) continue;
      const Vec3 nrm = v3(s.geom.normal);
      const double cap = sim_.mu * std::max(0.0, dot(v3(feedback_[c].f1), nrm)) / k;
      const Vec3 p = body_point(grip_.body, s.local);
      for (const Vec3& t : pyramid_tangents(nrm)) {
        const double stretch = dot(sub(p, s.world), t);
        if (std::fabs(stretch) > cap) s.world = add(s.world, scale(t, stretch - std::copysign(cap, stretch)));
      }
      break;
    }
  }
}

// Eq. 1: the soft contacts' stiffness k = erp / (h cfm) and damping d = (1 - erp) / cfm
double GripSimulation::contact_stiffness() const { return sim_.erp / (sim_.time_step * sim_.cfm); }
double GripSimulation::contact_damping() const { return (1.0 - sim_.erp) / sim_.cfm; }

double GripSimulation::friction_scale(uint64_t key) const {
  for (const auto& ks : friction_scale_)
    if (ks.first == key) return ks.second;
  return 1.0;
}

// One stage-2 step with Coulomb friction. ODE's exact LCP (Dantzig, dWorldStep) with the Approx1
// pyramid bounds each contact's friction by its coefficient x the normal force the solver holds when
// it adds the friction rows; the final normal force can be smaller (the artefact CMA-ES exploited:
// up to 2.4 mu n). A contact whose friction exceeds mu x its final normal force (per pyramid component,
// ODE's dPlaneSpace tangents) gets its coefficient scaled down by the excess and the step is solved
// again from the same state, until every contact is within coulomb_tolerance (or coulomb_max_solves).
// Scales persist across steps (a sliding contact keeps its correction) and recover towards 1 by
// coulomb_scale_recovery per step where they are not needed, so no contact stays weaker than mu n.
void GripSimulation::solve_coulomb() {
  // what a re-solve starts from: the body's state and applied load (the contacts are re-created by
  // collide(), the scales are carried explicitly)
  dBodyID b = grip_.body;
  const Vec3 pos = v3(dBodyGetPosition(b)), vel = v3(dBodyGetLinearVel(b)), avel = v3(dBodyGetAngularVel(b));
  const dReal* q0 = dBodyGetQuaternion(b);
  const dQuaternion quat{q0[0], q0[1], q0[2], q0[3]};
  const Vec3 force = v3(dBodyGetForce(b)), torque = v3(dBodyGetTorque(b));
  for (int solve = 1;; ++solve) {
    dWorldStep(scene_.world.get(), sim_.time_step);
    ++solves_;
    bool coulomb = true;
    std::vector<std::pair<uint64_t, double>> scales;
    scales.reserve(data_.contact_geom.size());
    for (size_t c = 0; c < data_.contact_geom.size(); ++c) {
      const double ratio = friction_ratio(c);
      const uint64_t key = data_.contact_key[c];
      double sc = friction_scale(key);
      if (ratio > 1.0 + sim_.coulomb_tolerance) {
        // a contact whose friction is not at its pyramid bound does not respond to a small
        // correction: the k-th re-solve of a step divides by ratio^(2^k)
        coulomb = false;
        sc /= std::pow(std::min(ratio, kMaxFrictionCorrection), std::ldexp(1.0, solve - 1)) *
              (1.0 + 0.5 * sim_.coulomb_tolerance);
      } else {
        sc = std::min(1.0, sc * (1.0 + sim_.coulomb_scale_recovery));
      }
      if (sc < 1.0) scales.emplace_back(key, sc);
    }
    friction_scale_ = std::move(scales);
    if (coulomb) return;
    if (solve >= sim_.coulomb_max_solves) {
      ++coulomb_unconverged_;
      return;
    }
    dBodySetPosition(b, pos[0], pos[1], pos[2]);
    dBodySetLinearVel(b, vel[0], vel[1], vel[2]);
    dBodySetAngularVel(b, avel[0], avel[1], avel[2]);
    dBodySetQuaternion(b, quat);
    dBodyAddForce(b, force[0], force[1], force[2]);
    dBodyAddTorque(b, torque[0], torque[1], torque[2]);
    collide();
  }
}

// Friction of external contact c over mu x its normal force: the larger pyramid component in ODE's
// own tangent directions (dPlaneSpace of the normal); a contact pulling (n <= 0) with friction above
// coulomb_abs_tolerance counts as infinitely far outside.
double GripSimulation::friction_ratio(size_t c) const {
  const Vec3 f = v3(feedback_[c].f1), n = v3(data_.contact_geom[c].normal);
  const auto t = pyramid_tangents(n);
  const double ft = std::max(std::fabs(dot(f, t[0])), std::fabs(dot(f, t[1])));
  if (ft <= sim_.coulomb_abs_tolerance) return 0.0;
  const double bound = sim_.mu * dot(f, n);
  return bound > 0 ? ft / bound : std::numeric_limits<double>::infinity();
}

void GripSimulation::record_trajectory() {
  TrajectoryFrame f;
  f.time = step_count_ * sim_.time_step;
  for (int i = 0; i < hand_->body_count(); ++i) {
    dGeomID g = hand_->geom(i);
    dQuaternion q;
    dGeomGetQuaternion(g, q);
    f.poses.push_back({v3(dGeomGetPosition(g)), from_ode(q)});
  }
  trajectory_.push_back(std::move(f));
}

bool GripSimulation::any_nonfinite_or_runaway() {
  if (contacts_dropped_ > 0) {
    runaway_ = std::to_string(contacts_dropped_) + " contact(s) over max_contacts_per_step (" +
               std::to_string(sim_.max_contacts_per_step) + ")";
    return true;
  }
  auto bad = [&](dBodyID b, int i) {
    const dReal* p = dBodyGetPosition(b);
    const dReal* v = dBodyGetLinearVel(b);
    const dReal* w = dBodyGetAngularVel(b);
    const char* name = i < 0 ? "hand" : hand_->spec().bodies[i].name.c_str();
    if (!finite3(p) || !finite3(v) || !finite3(w)) {
      runaway_ = std::string(name) + ": non-finite state";
      return true;
    }
    if (norm(v3(v)) > sim_.runaway_speed || norm(v3(w)) > sim_.runaway_angular_speed) {
      runaway_ = std::string(name) + ": speed " + std::to_string(norm(v3(v))) + " m/s, " +
                 std::to_string(norm(v3(w))) + " rad/s";
      return true;
    }
    return false;
  };
  if (grip_.body) return bad(grip_.body, -1);
  for (int i = 0; i < hand_->body_count(); ++i)
    if (bad(hand_->body(i), i)) return true;
  return false;
}

Status GripSimulation::stage1(EvaluationOutput& out) {
  const int n = static_cast<int>(hand_->spec().axes.size());
  const double h = sim_.time_step;
  dBodyID palm = hand_->body(0);
  std::string last_diag;
  // joint angles and palm position at the last checks, oldest first: the window's start is the one
  // stage1_settle_steps back
  struct Snapshot {
    std::vector<double> angles;
    Vec3 palm;
  };
  std::deque<Snapshot> checks;
  const int win = std::max(1, sim_.stage1_settle_steps);
  const int every = std::max(1, sim_.stage1_settle_check_steps);  // divides win (validate_settings)
  const size_t per_window = static_cast<size_t>(win / every);
  bool ever_contact = false;
  for (long k = 0; k < sim_.stage1_max_steps; ++k) {
    // finger PID -> motor velocity command, torque capped at limit x strength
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
    // palm PI(D) holding force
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
    collide();
    if (k == 0) {
      double deepest = 0.0;
      for (const auto& c : data_.contact_geom) deepest = std::max(deepest, c.depth);
      if (deepest > sim_.max_initial_penetration) {
        out.status_message = "stage 1: the initial placement penetrates the handle or wall by " +
                             std::to_string(deepest * 1000) + " mm (max_initial_penetration " +
                             std::to_string(sim_.max_initial_penetration * 1000) + " mm)";
        return Status::UNSTABLE;
      }
    }
    step();
    ++stage1_steps_;
    if (any_nonfinite_or_runaway()) {
      out.status_message = "stage 1: simulation diverged (" + runaway_ + ")";
      return Status::UNSTABLE;
    }
    ever_contact = ever_contact || data_.handle_contacts > 0;
    // settling is judged on the mean rates over the last stage1_settle_steps (jitter of the light
    // phalanxes on the soft contacts averages out; a closing finger or a sliding palm does not), every
    // stage1_settle_check_steps: a hand that settles between two windows' ends stops there
    if ((k + 1) % every == 0) {
      double sep = hand_->joint_drift().separation;
      if (sep > sim_.max_joint_separation) {
        out.status_message = "stage 1: simulation diverged (joints separated by " + std::to_string(sep * 1000) +
                             " mm)";
        return Status::UNSTABLE;
      }
      Snapshot now{std::vector<double>(n), v3(dBodyGetPosition(palm))};
      for (int i = 0; i < n; ++i) now.angles[i] = hand_->angle(i);
      if (checks.size() == per_window && k + 1 >= sim_.stage1_min_steps) {
        const Snapshot& start = checks.front();
        double wmax = 0.0;
        int wax = 0;
        for (int i = 0; i < n; ++i) {
          double w = std::fabs(now.angles[i] - start.angles[i]) / (win * h);
          if (w > wmax) {
            wmax = w;
            wax = i;
          }
        }
        double vp = norm(sub(now.palm, start.palm)) / (win * h);
        if (wmax < sim_.delta_finger_speed && vp < sim_.delta_palm_speed) {
          if (data_.handle_contacts > 0) return Status::OK;
          out.status_message = "stage 1: the hand settled without touching the handle";
          return Status::NO_HANDLE_CONTACT;
        }
        last_diag = "fastest joint " + hand_->spec().axes[wax].name + " " + std::to_string(wmax) +
                    " rad/s, palm " + std::to_string(vp) + " m/s (window means), handle contacts " +
                    std::to_string(data_.handle_contacts);
      }
      checks.push_back(std::move(now));
      if (checks.size() > per_window) checks.pop_front();
    }
  }
  if (!ever_contact) {
    out.status_message = "stage 1: the hand never touched the handle";
    return Status::NO_HANDLE_CONTACT;
  }
  out.status_message = "stage 1: fingers/palm did not settle within stage1_max_steps (" + last_diag + ")";
  return Status::STAGE1_TIMEOUT;
}

// The seated fixed grip (seat_contacts): each contact that presses at the end of stage 1 stays a
// point of the rigid hand with its normal, an Eq. 1 spring-damper along the normal and in the tangent
// plane that starts unloaded at the contact point. Its depth follows the hand's motion along the
// normal, not the geoms' overlap; dCollide is skipped for seated pairs and still finds every other
// contact. Why unloaded: the contacts' stage-1 forces balanced the palm's holding force, which the
// release removes, and what would remain of them is the self-equilibrated part, which depends on when
// stage 1 stopped (the Eq. 1 contacts creep with tau = d/k ~ 1 s and the fingers press by their angle
// error) and on the step: kept, it moved F_max by up to 36 % between h and h/2; unloaded, the load is
// shared by the contacts' positions, normals and stiffness, and F_max moves by 1.5 % at most between
// h = 0.5 and 0.25 ms (simcore/README.md). Called before the merge (the contacts' geoms are the
// stage-1 ones), completed after it by locating the points on the rigid hand.
void GripSimulation::seat_contacts() {
  seated_.clear();
  for (size_t c = 0; c < data_.contact_geom.size(); ++c) {
    const dContactGeom& g = data_.contact_geom[c];
    const double n = dot(v3(feedback_[c].f1), v3(g.normal));
    if (data_.contact_speculative[c]) continue;  // a gap closing, not a touch
    if (!(n > 0)) continue;  // not seated (dCollide finds it again unless its pair has a seated contact)
    SeatedContact s;
    s.key = data_.contact_key[c];
    s.pair = pair_key(data_.contact_index1[c], data_.contact_index2[c]);
    s.hand_index = data_.contact_index1[c];
    s.other_index = data_.contact_index2[c];
    s.geom = g;
    s.world = v3(g.pos);
    seated_.push_back(s);
  }
}

void GripSimulation::fix_grip() {
  drift_stage1_ = hand_->joint_drift();
  if (sim_.seat_contacts) seat_contacts();
  hand_->project_onto_joints();
  drift_fixed_ = hand_->joint_drift();
  dJointDestroy(lock_);
  grip_ = hand_->merge(scene_.world.get());
  for (auto& s : seated_) s.local = local_point(grip_.body, v3(s.geom.pos));  // the contact point on the hand
  if (!seated_.empty()) {
    // the seated grip starts unloaded and at rest: the holding force carries only the weight
    holding_ = {0, in_.gravity ? weight() : 0.0, 0};
    dBodySetLinearVel(grip_.body, 0, 0, 0);
  }
  // finger-finger contact forces of the last stage-1 step become constant internal loads of the
  // rigid hand (they press one finger on another, e.g. a thumb lock); positions in its body frame
  for (size_t c = 0; c < data_.internal_geom.size(); ++c) {
    FixedGrip::InternalLoad l;
    l.body1 = data_.internal_body1[c];
    l.body2 = data_.internal_body2[c];
    l.local_pos = local_point(grip_.body, v3(data_.internal_geom[c].pos));
    l.local_normal = local_vector(grip_.body, v3(data_.internal_geom[c].normal));
    l.force = v3(internal_feedback_[c].f1);
    grip_.internal.push_back(l);
  }
  lock_orientation(grip_.body);
}

// Static constraint torque of each fixed joint: the torque about the joint axis that balances the
// contact forces and the weight of the bodies distal of the joint (flexion positive).
void GripSimulation::compute_joint_torques() {
  const auto& spec = hand_->spec();
  const int n = static_cast<int>(spec.axes.size());
  const double g = in_.gravity ? -sim_.gravity : 0.0;
  std::vector<char> in_set(spec.bodies.size());
  for (int i = 0; i < n; ++i) {
    std::fill(in_set.begin(), in_set.end(), 0);
    for (int b : hand_->distal(i)) in_set[b] = 1;
    dVector3 aw, uw;
    dBodyGetRelPointPos(grip_.body, grip_.anchor[i][0], grip_.anchor[i][1], grip_.anchor[i][2], aw);
    dBodyVectorToWorld(grip_.body, grip_.axis[i][0], grip_.axis[i][1], grip_.axis[i][2], uw);
    const Vec3 a = v3(aw), u = v3(uw);
    double m_ext = 0.0;
    for (size_t c = 0; c < data_.contact_geom.size(); ++c) {
      if (!in_set[data_.contact_body[c]]) continue;
      Vec3 f = v3(feedback_[c].f1);
      m_ext += dot(cross(sub(v3(data_.contact_geom[c].pos), a), f), u);
    }
    for (const auto& l : grip_.internal) {
      const bool in1 = in_set[l.body1] != 0, in2 = in_set[l.body2] != 0;
      if (in1 == in2) continue;  // both or neither distal: no moment across this joint
      dVector3 pw;
      dBodyGetRelPointPos(grip_.body, l.local_pos[0], l.local_pos[1], l.local_pos[2], pw);
      Vec3 f = in1 ? l.force : Vec3{-l.force[0], -l.force[1], -l.force[2]};
      m_ext += dot(cross(sub(v3(pw), a), f), u);
    }
    if (g != 0.0) {
      for (int b : hand_->distal(i)) {
        Vec3 p = v3(dGeomGetPosition(hand_->geom(b)));
        Vec3 w{0, spec.bodies[b].mass * g, 0};
        m_ext += dot(cross(sub(p, a), w), u);
      }
    }
    torques_[i] = -m_ext;
  }
}

bool GripSimulation::torque_violation() const {
  for (size_t i = 0; i < torques_.size(); ++i)
    if (std::fabs(torques_[i]) > limits_[i] * (1.0 + sim_.torque_tolerance)) return true;
  return false;
}

GripSimulation::RigidState GripSimulation::save() const {
  RigidState s;
  s.pos = v3(dBodyGetPosition(grip_.body));
  s.vel = v3(dBodyGetLinearVel(grip_.body));
  s.avel = v3(dBodyGetAngularVel(grip_.body));
  const dReal* q = dBodyGetQuaternion(grip_.body);
  s.quat = {q[0], q[1], q[2], q[3]};
  s.friction_scale = friction_scale_;
  s.seated = seated_;
  s.data = data_;
  s.feedback.assign(feedback_.begin(), feedback_.begin() + data_.contact_geom.size());
  s.torques = torques_;
  s.support = support_;
  s.holding = holding_;
  return s;
}

void GripSimulation::restore(const RigidState& s) {
  dBodySetPosition(grip_.body, s.pos[0], s.pos[1], s.pos[2]);
  dBodySetLinearVel(grip_.body, s.vel[0], s.vel[1], s.vel[2]);
  dBodySetAngularVel(grip_.body, s.avel[0], s.avel[1], s.avel[2]);
  dQuaternion q{s.quat[0], s.quat[1], s.quat[2], s.quat[3]};
  dBodySetQuaternion(grip_.body, q);
  friction_scale_ = s.friction_scale;
  seated_ = s.seated;
  data_ = s.data;
  std::copy(s.feedback.begin(), s.feedback.end(), feedback_.begin());
  torques_ = s.torques;
  support_ = s.support;
  holding_ = s.holding;
}

// The fixed hand's weight (N) when gravity is on.
double GripSimulation::weight() const {
  dMass m;
  dBodyGetMass(grip_.body, &m);
  return m.mass * sim_.gravity;
}

// Net force on the fixed hand (contacts, support force, holding force, weight) over the load it
// carries (the larger of |support force| and the weight): 0 in a static equilibrium. The held
// orientation takes the moments (the arm), so forces are all that must balance.
double GripSimulation::force_residual() const {
  Vec3 net = add(support_, holding_);
  double load = norm(support_);
  if (in_.gravity) {
    net[1] -= weight();
    load = std::max(load, weight());
  }
  for (size_t c = 0; c < data_.contact_geom.size(); ++c) net = add(net, v3(feedback_[c].f1));
  return load > 0 ? norm(net) / load : norm(net);
}

GripSimulation::Probe GripSimulation::check_equilibrium(Violations& count, Check check) {
  if (any_nonfinite_or_runaway()) return Probe::Unstable;
  compute_joint_torques();
  if (data_.handle_contacts == 0) return Probe::NoContact;
  if (check == Check::Contact) return Probe::Held;
  if (norm(v3(dBodyGetLinearVel(grip_.body))) >= sim_.delta_palm_speed) return Probe::Slip;
  if (check != Check::Equilibrium) {
    count = Violations{};
    return Probe::Held;
  }
  // a violation must persist torque_violation_steps (one-step solver noise, and the step after a
  // settle jump, whose contact damping first has to pick the creep up again)
  count.torque = torque_violation() ? count.torque + 1 : 0;
  if (count.torque >= sim_.torque_violation_steps) return Probe::Torque;
  count.residual = force_residual() > sim_.equilibrium_force_residual ? count.residual + 1 : 0;
  if (count.residual >= sim_.torque_violation_steps) return Probe::Unbalanced;
  return Probe::Held;
}

// Apply support force F (and the current holding force) for a number of steps.
GripSimulation::Probe GripSimulation::hold(double force, int steps, Check check) {
  Violations tc;
  // a window ends on a step within every limit: a violation still pending at its end is followed
  // until it clears or persists for torque_violation_steps
  for (int k = 0; k < steps || tc.torque > 0 || tc.residual > 0; ++k) {
    for (int a = 0; a < 3; ++a) support_[a] = force * in_.force_direction[a];
    dBodyAddForce(grip_.body, support_[0] + holding_[0], support_[1] + holding_[1], support_[2] + holding_[2]);
    collide();
    step();
    Probe p = check_equilibrium(tc, check);
    if (p != Probe::Held) return p;
    // travel check against the palm's initial position is done on the palm geom
    Vec3 pp = v3(dGeomGetPosition(hand_->geom(0)));
    if (norm(sub(pp, in_.palm_position_init)) > sim_.max_palm_travel) return Probe::Slip;
  }
  return Probe::Held;
}

// The part of the hand's velocity that is creep into the soft contacts: its projection onto the span
// of the contact normals (tangential motion is sliding, which the jump must not extrapolate).
Vec3 GripSimulation::creep_velocity() const {
  // seated contacts are the same over-damped spring-damper along the normal and in the tangent
  // plane: every direction of the hand creeps with tau, sliding included (its rest point follows)
  if (!seated_.empty()) return v3(dBodyGetLinearVel(grip_.body));
  double M[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
  for (const auto& c : data_.contact_geom)
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) M[a][b] += c.normal[a] * c.normal[b];
  // Jacobi eigen-decomposition of the symmetric 3x3 M
  double V[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (int sweep = 0; sweep < 20; ++sweep) {
    for (int p = 0; p < 2; ++p) {
      for (int q = p + 1; q < 3; ++q) {
        if (std::fabs(M[p][q]) < 1e-15) continue;
        double theta = 0.5 * std::atan2(2 * M[p][q], M[q][q] - M[p][p]);
        double c = std::cos(theta), sn = std::sin(theta);
        for (int k = 0; k < 3; ++k) {  // M <- M J
          double mkp = M[k][p], mkq = M[k][q];
          M[k][p] = c * mkp - sn * mkq;
          M[k][q] = sn * mkp + c * mkq;
        }
        for (int k = 0; k < 3; ++k) {  // M <- J^T M
          double mpk = M[p][k], mqk = M[q][k];
          M[p][k] = c * mpk - sn * mqk;
          M[q][k] = sn * mpk + c * mqk;
        }
        for (int k = 0; k < 3; ++k) {
          double vkp = V[k][p], vkq = V[k][q];
          V[k][p] = c * vkp - sn * vkq;
          V[k][q] = sn * vkp + c * vkq;
        }
      }
    }
  }
  double lmax = std::max({M[0][0], M[1][1], M[2][2]});
  Vec3 v = v3(dBodyGetLinearVel(grip_.body)), out{0, 0, 0};
  if (!(lmax > 0)) return out;
  for (int e = 0; e < 3; ++e) {
    if (M[e][e] < 1e-3 * lmax) continue;
    Vec3 ev{V[0][e], V[1][e], V[2][e]};
    double d = dot(v, ev);
    for (int a = 0; a < 3; ++a) out[a] += d * ev[a];
  }
  return out;
}

// Quasi-static probe: hold F for a few short windows; after each window move the hand by v*tau,
// where tau = h (1 - erp) / erp = d/k is the time constant of the soft contacts (Eq. 1). For a fixed
// contact set this is exactly where the over-damped contacts would creep to; new contacts that form
// on the way are picked up by the next window. The final window checks equilibrium at rest.
GripSimulation::Probe GripSimulation::settle(double force, int final_steps) {
  const double tau = sim_.time_step * (1.0 - sim_.erp) / sim_.erp;
  for (int j = 0; j < sim_.settle_jumps; ++j) {
    Probe p = hold(force, sim_.settle_window_steps, Check::Contact);
    if (p != Probe::Held) return p;
    const dReal* r = dBodyGetPosition(grip_.body);
    Vec3 vc = creep_velocity();
    double jump[3] = {vc[0] * tau, vc[1] * tau, vc[2] * tau};
    double jn = std::sqrt(jump[0] * jump[0] + jump[1] * jump[1] + jump[2] * jump[2]);
    if (jn > sim_.settle_max_jump) {
      for (double& x : jump) x *= sim_.settle_max_jump / jn;
    }
    dBodySetPosition(grip_.body, r[0] + jump[0], r[1] + jump[1], r[2] + jump[2]);
    dBodySetLinearVel(grip_.body, 0, 0, 0);
  }
  return hold(force, final_steps);
}

double GripSimulation::coarse_level(double f) const {
  return f + std::max(sim_.fast_step, sim_.fast_step_fraction * f);
}

// Between two held levels with the same contacts, none of which slid, the fixed grip is elastic: the
// seated contacts are Eq. 1 springs, the load spreads over them in proportion, and torques and contact
// forces are linear in F, whatever path led there. A contact slid where a seated contact's rest point
// moved (slide_seated_anchors) or a friction coefficient is scaled down (solve_coulomb: a contact at
// its friction bound); sliding dissipates, and there the grip depends on the loading path.
bool GripSimulation::sticks_between(const RigidState& a, const RigidState& b) const {
  if (a.data.contact_key != b.data.contact_key || !a.friction_scale.empty() || !b.friction_scale.empty() ||
      a.seated.size() != b.seated.size())
    return false;
  for (size_t i = 0; i < a.seated.size(); ++i)
    if (a.seated[i].key != b.seated[i].key || a.seated[i].world != b.seated[i].world) return false;
  return true;
}

// The smallest F in (lo, hi) where the line through the readings (fa, a) and (fb, b) puts a joint
// torque at its limit (x 1 + torque_tolerance, as judged) or, with path_events, ends the elastic grip:
// a contact's friction at mu x its normal force (per pyramid component: it slides) or its normal force
// at zero (it lifts off). +inf when the line reaches none there.
GripSimulation::Crossing GripSimulation::limit_crossing(double fa, const RigidState& a, double fb,
                                                        const RigidState& b, double lo, double hi,
                                                        bool path_events) const {
  Crossing first;
  const double df = fb - fa;
  if (!(df > 0)) return first;
  // where y(F), linear through (fa, ya) and (fb, yb), equals target
  auto reach = [&](double ya, double yb, double target, bool torque) {
    const double slope = (yb - ya) / df;
    if (slope == 0.0) return;
    const double f = fa + (target - ya) / slope;
    if (f > lo && f < hi && f < first.force) first = {f, torque};
  };
  for (size_t i = 0; i < limits_.size() && i < a.torques.size() && i < b.torques.size(); ++i) {
    const double bound = limits_[i] * (1.0 + sim_.torque_tolerance);
    reach(a.torques[i], b.torques[i], bound, true);
    reach(a.torques[i], b.torques[i], -bound, true);
  }
  if (path_events && a.data.contact_key == b.data.contact_key) {
    for (size_t c = 0; c < a.feedback.size() && c < b.feedback.size(); ++c) {
      const Vec3 nrm = v3(b.data.contact_geom[c].normal);
      const Vec3 fa3 = v3(a.feedback[c].f1), fb3 = v3(b.feedback[c].f1);
      reach(dot(fa3, nrm), dot(fb3, nrm), 0.0, false);
      const double na = sim_.mu * dot(fa3, nrm), nb = sim_.mu * dot(fb3, nrm);
      for (const Vec3& t : pyramid_tangents(nrm)) {
        // mu n - |f.t| = 0 on either side of the pyramid
        reach(na - dot(fa3, t), nb - dot(fb3, t), 0.0, false);
        reach(na + dot(fa3, t), nb + dot(fb3, t), 0.0, false);
      }
    }
  }
  return first;
}

// The fast search's next level above the last held one: the coarse ramp's level; or, where the last
// two held levels show an elastic grip (sticks_between), a longer step along the line through them:
// fast_prediction_fraction of the way to the first torque limit or end of the elastic grip (a contact
// at its friction bound or unloaded) that the line predicts, never shorter than the coarse level; and
// just past a torque limit predicted within the coarse level, so that the level expected to fail
// closes the bracket tightly. `predicted` says which (load_level checks where a predicted one landed).
double GripSimulation::next_level(bool& predicted) const {
  const double coarse = coarse_level(f_held_);
  predicted = false;
  if (!sim_.fast_load_prediction || !predict_levels_ || f_prev_held_ < 0 || !sticks_between(prev_held_, held_))
    return coarse;
  const Crossing event = limit_crossing(f_prev_held_, prev_held_, f_held_, held_, f_held_,
                                        std::numeric_limits<double>::infinity(), true);
  if (!std::isfinite(event.force) || (event.force <= coarse && !event.torque)) return coarse;
  predicted = true;
  if (event.force <= coarse) return std::min(coarse, event.force * (1.0 + kPastPredictedLimit * sim_.fast_rel_tolerance));
  return std::min(f_held_ + sim_.fast_prediction_fraction * (event.force - f_held_), std::max(coarse, sim_.max_force));
}

// One level of the fast search's load path (probe). A predicted level that held must have landed in
// the elastic grip it was predicted from (the same contacts, none slid since the level before):
// then every force on the way is an equilibrium of that grip, the one the ramp passes through. Where
// it did not, the jump may have skipped a failure on the way (measured: a search grip that slips at
// 27.5 N along the coarse ramp and at 24.6 N along the 0.1 N ramp held 122 N after a jump, and the
// search made it its answer), so the level is undone and the coarse ramp walks on from the level
// before it, without predictions until one of its own levels has passed a change of the grip.
GripSimulation::Probe GripSimulation::load_level(double force, int final_steps, bool predicted) {
  Probe p = probe(force, final_steps);
  if (p != Probe::Held) return p;
  if (!predicted && !predict_levels_ && !sticks_between(prev_held_, held_)) predict_levels_ = true;
  if (predicted && !sticks_between(prev_held_, held_)) {
    held_ = std::move(prev_held_);
    f_held_ = f_prev_held_;
    f_prev_held_ = -1.0;
    predict_levels_ = false;
  }
  return p;
}

const char* GripSimulation::probe_text(Probe p) {
  switch (p) {
    case Probe::Held: return "held";
    case Probe::Torque: return "joint torque limit exceeded";
    case Probe::Slip: return "palm moved (slip or travel limit)";
    case Probe::NoContact: return "lost contact with the handle";
    case Probe::Unbalanced: return "net force on the hand not balanced (sliding)";
    case Probe::Unstable: return "simulation diverged";
  }
  return "?";
}

void GripSimulation::capture(EvaluationOutput& out, double force) {
  out.contacts.clear();
  int tips = 0;
  std::vector<char> tip_touch(hand_->body_count(), 0);
  const auto& spec = hand_->spec();
  for (size_t c = 0; c < data_.contact_geom.size(); ++c) {
    if (data_.contact_speculative[c]) continue;
    ContactInfo ci;
    int b = data_.contact_body[c];
    ci.body = spec.bodies[b].name;
    ci.other = data_.contact_other[c] == GeomInfo::Handle ? "handle" : "wall";
    ci.fingertip = spec.bodies[b].fingertip;
    ci.position = v3(data_.contact_geom[c].pos);
    ci.normal = v3(data_.contact_geom[c].normal);
    ci.force = v3(feedback_[c].f1);
    if (ci.fingertip && data_.contact_other[c] == GeomInfo::Handle) tip_touch[b] = 1;
    out.contacts.push_back(std::move(ci));
  }
  for (char t : tip_touch) tips += t;
  out.fingertips_in_contact = tips;
  out.joint_torques = torques_;
  out.max_force = force;
  out.body_poses.clear();
  for (int i = 0; i < hand_->body_count(); ++i) {
    dGeomID g = hand_->geom(i);
    dQuaternion q;
    dGeomGetQuaternion(g, q);
    out.body_poses.push_back({v3(dGeomGetPosition(g)), from_ode(q)});
  }
  out.palm_position = out.body_poses[0].position;
  out.internal_contacts.clear();
  if (grip_.body) {
    out.force_residual = force_residual();
    for (const auto& l : grip_.internal) {
      InternalContactInfo ic;
      ic.body1 = spec.bodies[l.body1].name;
      ic.body2 = spec.bodies[l.body2].name;
      ic.position = body_point(grip_.body, l.local_pos);
      ic.normal = body_vector(grip_.body, l.local_normal);
      ic.force = l.force;
      out.internal_contacts.push_back(std::move(ic));
    }
  }
  out.palm_travel = norm(sub(out.palm_position, in_.palm_position_init));
}

// Stage 2 (Algorithm 1 lines 8-17) in three phases: release the holding force at the smallest support
// force, then either search the largest held load (F_max) or test one given load. Every load level is
// one probe: restore the last held state, settle at F, judge, and keep the state if it held.
Status GripSimulation::stage2(EvaluationOutput& out) {
  s2_start_ = step_count_;
  Status s = release(out);
  if (s == Status::OK) s = in_.fixed_force >= 0.0 ? hold_test(out) : load_search(out);
  return s;
}

Status GripSimulation::fail(EvaluationOutput& out, Probe p, const std::string& where) {
  out.fail_reason = probe_text(p);
  out.status_message = where + ": " + probe_text(p);
  switch (p) {
    case Probe::Torque: return Status::TORQUE_LIMIT;
    case Probe::Unstable:
      out.status_message += " (" + runaway_ + ")";
      return Status::UNSTABLE;
    default: return Status::NO_HANDLE_CONTACT;
  }
}

bool GripSimulation::out_of_steps(EvaluationOutput& out) const {
  if (step_count_ - s2_start_ <= sim_.stage2_max_steps) return false;
  out.status_message = "stage 2: too many steps (stage2_max_steps)";
  return true;
}

GripSimulation::Probe GripSimulation::probe(double force, int final_steps) {
  restore(held_);
  Probe p = in_.fast || sim_.ramp_settle ? settle(force, final_steps) : hold(force, final_steps);
  if (p == Probe::Held) {
    prev_held_ = std::move(held_);
    f_prev_held_ = f_held_;
    held_ = save();
    f_held_ = force;
  }
  return p;
}

// Release the holding force gradually at the smallest support force (Algorithm 1 lines 8-16). The
// release steps check speed, contact and travel; the torque limits are judged once the hand has
// settled at the smallest F. Right after the merge into one rigid body the exact LCP shares the
// sticking friction among the fingertips anew (friction rows are hard, their split is not unique),
// which for a few steps puts the weakest finger over its limit (measured: reference jug, little DIP
// 1.3 x with 98 % of the holding force still on) although the released, settled grip holds.
// Lines 9-16 alternate "decrease |F_fix| while in equilibrium" and "increase F while in equilibrium":
// when the release slips, the state of the last held level is restored (the hand keeps that part of
// the holding force), F is multiplied by alternation_growth there (a larger pull presses a pull-up grip
// into the handle) and the release continues; at most release_alternations times, else it fails.
Status GripSimulation::release(EvaluationOutput& out) {
  const Vec3 h0 = holding_;
  // the smallest support force: start_force, plus the hand's weight component against e_force when
  // gravity is on (otherwise a pull-up hand would just drop once the holding force is gone)
  double f = sim_.start_force;
  if (in_.gravity) f += std::max(0.0, weight() * in_.force_direction[1]);
  const int rs = std::max(1, sim_.release_steps);
  int k = 1;            // next release step
  double s_held = 1.0;  // holding fraction of the last held level
  RigidState held = save();
  // holding fraction, release step and state where the current release round started
  double s_round = 1.0;
  int k_round = 1;
  RigidState round_state = held;
  for (int alternations = 0;; ++alternations) {
    Probe p = Probe::Held;
    for (; k <= rs; ++k) {
      double s = 1.0 - static_cast<double>(k) / rs;
      if (norm(h0) * s < sim_.delta_holding_force) s = 0.0;
      holding_ = scale(h0, s);
      p = hold(f, 1, Check::NoTorque);
      if (p != Probe::Held) break;
      held = save();
      s_held = s;
      if (s == 0.0) break;
    }
    std::string where;
    if (p == Probe::Held) {
      holding_ = {0, 0, 0};
      p = settle(f, sim_.fast_probe_steps);
      if (p == Probe::Held) break;
      out.progress = 0.75;
      where = "stage 2, at the smallest support force";
      // fully released but not settled: go back to where this release round started
      held = round_state;
      s_held = s_round;
      k = k_round;
    } else {
      out.progress = 0.5 + 0.25 * k / rs;
      where = "stage 2, releasing the holding force";
    }
    // only a slip is answered by raising F (a larger pull presses the grip into the handle); a torque
    // limit, a lost contact or a divergence fails
    const bool slipped = p == Probe::Slip || p == Probe::Unbalanced;
    if (!slipped || alternations >= sim_.release_alternations) {
      Status st = fail(out, p, where);
      if (alternations > 0)
        out.status_message += " (after " + std::to_string(alternations) + " alternations, F = " +
                              std::to_string(f) + " N)";
      return st;
    }
    // restore the last held level (that part of the holding force stays on), raise F by one level and
    // continue the release there: each release step at the new F checks equilibrium again
    restore(held);
    holding_ = scale(h0, s_held);
    f *= sim_.alternation_growth;
    held = save();
    round_state = held;
    s_round = s_held;
    k_round = k;
    if (out_of_steps(out)) return Status::STAGE2_TIMEOUT;
  }
  held_ = save();
  f_held_ = f;
  return Status::OK;
}

// Hold test at one force: load quasi-statically along the fast search's path (its levels, predicted
// ones included), then F. A sudden jump would load only the contacts that exist before the hand sinks into the soft
// contacts, and a stick-slip grip ends where its loading path leads.
Status GripSimulation::hold_test(EvaluationOutput& out) {
  Probe p = Probe::Held;
  bool predicted = false;
  for (double f = next_level(predicted); f < in_.fixed_force && p == Probe::Held; f = next_level(predicted))
    p = load_level(f, sim_.ramp_hold_steps, predicted);
  if (p == Probe::Held) p = probe(in_.fixed_force, sim_.fast_probe_steps);
  out.held = p == Probe::Held;
  out.fail_reason = probe_text(p);
  if (p == Probe::Unstable) return fail(out, p, "hold test");
  capture(out, out.held ? in_.fixed_force : 0.0);
  out.progress = 1.0;
  out.status_message = std::string("hold test: ") + probe_text(p);
  return Status::OK;
}

// F_max: raise F level by level from the last held state while the hand holds (stage2 "ramp": by
// ramp_force_step, paper-faithful; "fast": the same path with coarse levels, then bisection of the
// last level between saved states). F_max is the last held force.
Status GripSimulation::load_search(EvaluationOutput& out) {
  std::string limit_reason = "none";
  bool capped = false;
  double f_lost = -1.0;  // the smallest force found not held ...
  RigidState lost;       // ... the state where its probe failed ...
  bool lost_torque = false;  // ... on a torque limit
  auto judge = [&](double f, bool predicted) {
    Probe p = in_.fast ? load_level(f, sim_.ramp_hold_steps, predicted) : probe(f, sim_.ramp_hold_steps);
    if (p != Probe::Held && p != Probe::Unstable) {
      f_lost = f;
      limit_reason = probe_text(p);
      lost_torque = p == Probe::Torque;
      if (lost_torque) lost = save();
    }
    return p;
  };
  while (f_lost < 0) {
    bool predicted = false;
    const double f = in_.fast ? next_level(predicted) : f_held_ + sim_.ramp_force_step;
    if (f > sim_.max_force) {
      capped = true;
      break;
    }
    if (judge(f, predicted) == Probe::Unstable) return fail(out, Probe::Unstable, "stage 2");
    if (out_of_steps(out)) return Status::STAGE2_TIMEOUT;
  }
  // the bracket [last held, f_lost]: bisection. With fast_load_prediction, where a torque limit failed
  // the upper end, the force where the line through the two ends' torques reaches the limit, probed
  // just below and just above (a bracket of fast_rel_tolerance in two levels where the torques are
  // linear in F), with a bisection after every such level that did not halve the bracket; and where
  // the grip is not elastic up to the upper end, no level more than a coarse step above the last held
  // one (the ramp's path there is not a line)
  const bool prediction = sim_.fast_load_prediction != 0;
  bool predict = prediction;
  while (in_.fast && !capped && f_lost - f_held_ > sim_.fast_rel_tolerance * f_lost) {
    const double width = f_lost - f_held_, margin = kBracketMargin * width;
    double f = 0.5 * (f_held_ + f_lost);
    const double cross = predict && lost_torque ? limit_crossing(f_held_, held_, f_lost, lost, f_held_, f_lost, false).force
                                                : std::numeric_limits<double>::infinity();
    const bool predicted = std::isfinite(cross);
    if (predicted) {
      const double half = kPredictedHalfWidth * sim_.fast_rel_tolerance * f_lost;
      f = cross - half > f_held_ + margin ? cross - half : cross + half;
      f = std::min(std::max(f, f_held_ + margin), f_lost - margin);
    }
    if (prediction && !(lost_torque && sticks_between(held_, lost))) f = std::min(f, coarse_level(f_held_));
    if (judge(f, false) == Probe::Unstable) return fail(out, Probe::Unstable, "stage 2");
    predict = prediction && (!predicted || f_lost - f_held_ <= 0.5 * width);
    if (out_of_steps(out)) return Status::STAGE2_TIMEOUT;
  }
  // the result is the judged state of the last equilibrium, with its contact solution
  restore(held_);
  capture(out, f_held_);
  out.fail_reason = limit_reason;
  out.progress = 1.0;
  out.status_message = capped ? "F_max reached the search cap max_force"
                              : "F_max found; equilibrium lost above it: " + limit_reason;
  return Status::OK;
}

EvaluationOutput GripSimulation::run() {
  EvaluationOutput out;
  const double cpu0 = thread_cpu_seconds();
  const auto wall0 = Clock::now();
  out.torque_limits = limits_;
  out.joint_torques.assign(limits_.size(), 0.0);
  try {
    Status s1 = stage1(out);
    out.steps_stage1 = stage1_steps_;
    out.finger_angles.resize(hand_->spec().axes.size());
    for (size_t i = 0; i < out.finger_angles.size(); ++i) out.finger_angles[i] = hand_->angle(static_cast<int>(i));
    out.holding_force_stage1 = holding_;
    if (s1 != Status::OK) {
      out.status = s1;
      out.progress = 0.5 * std::min(1.0, static_cast<double>(stage1_steps_) / std::max(1, sim_.stage1_max_steps));
      if (s1 == Status::STAGE1_TIMEOUT) out.progress = 0.45;
      capture(out, 0.0);
      out.max_force = 0.0;
    } else {
      fix_grip();
      out.stage1_joint_off_axis = drift_stage1_.off_axis;
      out.stage1_joint_separation = drift_stage1_.separation;
      out.joint_off_axis = drift_fixed_.off_axis;
      out.joint_separation = drift_fixed_.separation;
      out.status = stage2(out);
      if (out.status != Status::OK) {
        capture(out, 0.0);
        out.max_force = 0.0;
      }
    }
  } catch (const OdeError& e) {
    out.status = Status::UNSTABLE;
    out.status_message = std::string("ODE error: ") + e.what();
    out.max_force = 0.0;
  }
  if (!std::isfinite(out.max_force)) {
    out.status = Status::UNSTABLE;
    out.max_force = 0.0;
  }
  out.steps = step_count_;
  out.stage2_solves = solves_;
  out.coulomb_unconverged = coulomb_unconverged_;
  out.steps_stage2 = step_count_ - stage1_steps_;
  out.step_time = step_wall_;
  out.collide_time = collide_wall_;
  out.trajectory = std::move(trajectory_);
  out.ode_messages = OdeRuntime::take_messages();
  out.cpu_time = thread_cpu_seconds() - cpu0;
  out.wall_time = seconds_since(wall0);
  return out;
}

EvaluationOutput evaluate(const HandModelSpec& model, const SimSettings& sim, const EvaluationInput& in) {
  OdeRuntime::ensure_thread();
  validate_model(model);
  if (in.finger_angles_target.size() != model.axes.size())
    throw std::invalid_argument("finger_angles_target: expected " + std::to_string(model.axes.size()) + " values");
  validate_settings(sim);
  try {
    GripSimulation g(model, sim, in);
    return g.run();
  } catch (const OdeError& e) {  // raised while building the scene
    EvaluationOutput out;
    out.status = Status::UNSTABLE;
    out.status_message = std::string("ODE error while building the scene: ") + e.what();
    out.ode_messages = OdeRuntime::take_messages();
    return out;
  }
}

std::string ode_error_selftest() {
  OdeRuntime::ensure_thread();
  OdeScene scene;
  dBodyID b = dBodyCreate(scene.world.get());
  dMass m;
  dMassSetZero(&m);
  m.mass = -1.0;  // invalid: ODE's dMassCheck reports it through the debug handler
  try {
    dBodySetMass(b, &m);
  } catch (const OdeError& e) {
    return e.what();
  }
  return "";
}

}  // namespace simcore
