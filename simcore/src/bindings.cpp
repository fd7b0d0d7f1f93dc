// pybind11 module simcore._simcore: thin bindings; validation and defaults live in the Python layer.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "simcore/grip_simulation.hpp"

namespace py = pybind11;
using namespace simcore;

#define RW(cls, field) .def_readwrite(#field, &cls::field)
#define RO(cls, field) .def_readonly(#field, &cls::field)

PYBIND11_MODULE(_simcore, m) {
  m.doc() = "ODE hand-to-handle simulation (Algorithm 1); use the simcore package, not this module";
  OdeRuntime::ensure_initialised();

  py::class_<BodySpec>(m, "BodySpec")
      .def(py::init<>()) RW(BodySpec, name) RW(BodySpec, shape) RW(BodySpec, size) RW(BodySpec, radius)
          RW(BodySpec, length) RW(BodySpec, mass) RW(BodySpec, inertia) RW(BodySpec, position) RW(BodySpec, orientation)
              RW(BodySpec, finger) RW(BodySpec, fingertip);
  py::class_<AxisSpec>(m, "AxisSpec")
      .def(py::init<>()) RW(AxisSpec, name) RW(AxisSpec, parent) RW(AxisSpec, child) RW(AxisSpec, anchor)
          RW(AxisSpec, axis) RW(AxisSpec, lower) RW(AxisSpec, upper) RW(AxisSpec, max_torque);
  py::class_<HandModelSpec>(m, "HandModelSpec")
      .def(py::init<>()) RW(HandModelSpec, bodies) RW(HandModelSpec, axes);
  py::class_<HandleGeometry>(m, "HandleGeometry")
      .def(py::init<>()) RW(HandleGeometry, width) RW(HandleGeometry, height) RW(HandleGeometry, depth)
          RW(HandleGeometry, inclination);
  py::class_<SimSettings>(m, "SimSettings")
      .def(py::init<>()) RW(SimSettings, time_step) RW(SimSettings, erp) RW(SimSettings, cfm) RW(SimSettings, mu)
          RW(SimSettings, max_contacts_per_pair) RW(SimSettings, quickstep_iterations) RW(SimSettings, coulomb_tolerance) RW(SimSettings, coulomb_abs_tolerance) RW(SimSettings, coulomb_max_solves) RW(SimSettings, coulomb_scale_recovery)
              RW(SimSettings, quickstep_sor) RW(SimSettings, world_erp) RW(SimSettings, world_cfm)
                  RW(SimSettings, gravity) RW(SimSettings, orientation_lock_max_torque) RW(SimSettings, orientation_lock_rate) RW(SimSettings, palm_kp)
                      RW(SimSettings, palm_ki) RW(SimSettings, palm_kd) RW(SimSettings, palm_max_force)
                          RW(SimSettings, finger_kp) RW(SimSettings, finger_ki) RW(SimSettings, finger_kd)
                              RW(SimSettings, finger_max_speed) RW(SimSettings, finger_saturation_error) RW(SimSettings, delta_palm_speed)
                                  RW(SimSettings, delta_finger_speed) RW(SimSettings, stage1_min_steps)
                                      RW(SimSettings, stage1_settle_steps) RW(SimSettings, stage1_max_steps)
                                          RW(SimSettings, delta_holding_force) RW(SimSettings, start_force)
                                              RW(SimSettings, release_steps) RW(SimSettings, release_alternations) RW(SimSettings, torque_tolerance) RW(SimSettings, equilibrium_force_residual)
                                                  RW(SimSettings, torque_violation_steps)
                                                      RW(SimSettings, max_palm_travel) RW(SimSettings, runaway_speed) RW(SimSettings, max_initial_penetration) RW(SimSettings, max_joint_separation) RW(SimSettings, runaway_angular_speed)
                                                          RW(SimSettings, max_force) RW(SimSettings, ramp_force_step)
                                                              RW(SimSettings, ramp_hold_steps) RW(SimSettings, ramp_settle)
                                                                  RW(SimSettings, alternation_growth) RW(SimSettings, fast_step) RW(SimSettings, fast_step_fraction)
                                                                      RW(SimSettings, fast_rel_tolerance)
                                                                          RW(SimSettings, fast_probe_steps) RW(SimSettings, settle_jumps) RW(SimSettings, settle_window_steps) RW(SimSettings, settle_max_jump)
                                                                              RW(SimSettings, stage2_max_steps);
  py::class_<EvaluationInput>(m, "EvaluationInput")
      .def(py::init<>()) RW(EvaluationInput, hand_orientation) RW(EvaluationInput, force_direction)
          RW(EvaluationInput, palm_position_init) RW(EvaluationInput, finger_angles_target)
              RW(EvaluationInput, gravity) RW(EvaluationInput, handle) RW(EvaluationInput, strength)
                  RW(EvaluationInput, fast) RW(EvaluationInput, trajectory_every) RW(EvaluationInput, fixed_force);
  py::class_<ContactInfo>(m, "ContactInfo")
      .def(py::init<>()) RO(ContactInfo, body) RO(ContactInfo, other) RO(ContactInfo, fingertip)
          RO(ContactInfo, position) RO(ContactInfo, normal) RO(ContactInfo, force);
  py::class_<InternalContactInfo>(m, "InternalContactInfo")
      .def(py::init<>()) RO(InternalContactInfo, body1) RO(InternalContactInfo, body2)
          RO(InternalContactInfo, position) RO(InternalContactInfo, normal) RO(InternalContactInfo, force);
  py::class_<BodyPose>(m, "BodyPose") RO(BodyPose, position) RO(BodyPose, orientation);
  py::class_<TrajectoryFrame>(m, "TrajectoryFrame") RO(TrajectoryFrame, time) RO(TrajectoryFrame, poses);
  py::class_<EvaluationOutput>(m, "EvaluationOutput")
      .def_property_readonly("status", [](const EvaluationOutput& o) { return static_cast<int>(o.status); })
      .def_property_readonly("status_name", [](const EvaluationOutput& o) { return status_name(o.status); })
          RO(EvaluationOutput, status_message) RO(EvaluationOutput, max_force) RO(EvaluationOutput, palm_position)
              RO(EvaluationOutput, palm_travel) RO(EvaluationOutput, finger_angles) RO(EvaluationOutput, contacts)
                  RO(EvaluationOutput, fingertips_in_contact) RO(EvaluationOutput, steps_stage1)
                      RO(EvaluationOutput, steps_stage2) RO(EvaluationOutput, steps) RO(EvaluationOutput, stage2_solves) RO(EvaluationOutput, force_residual) RO(EvaluationOutput, coulomb_unconverged) RO(EvaluationOutput, cpu_time) RO(EvaluationOutput, wall_time)
                          RO(EvaluationOutput, step_time) RO(EvaluationOutput, collide_time)
                              RO(EvaluationOutput, progress) RO(EvaluationOutput, body_poses)
                                  RO(EvaluationOutput, joint_torques) RO(EvaluationOutput, torque_limits)
                                      RO(EvaluationOutput, trajectory) RO(EvaluationOutput, holding_force_stage1)
                                          RO(EvaluationOutput, held) RO(EvaluationOutput, internal_contacts) RO(EvaluationOutput, fail_reason)
                                                  RO(EvaluationOutput, stage1_joint_off_axis) RO(EvaluationOutput, stage1_joint_separation)
                                                  RO(EvaluationOutput, joint_off_axis) RO(EvaluationOutput, joint_separation)
                                              RO(EvaluationOutput, ode_messages);

  m.def("evaluate", &simcore::evaluate, py::arg("model"), py::arg("sim"), py::arg("input"),
        py::call_guard<py::gil_scoped_release>(),
        "Run Algorithm 1 once (releases the GIL; each call owns its ODE world).");
  m.def(
      "mass_properties",
      [](const BodySpec& b) {
        MassProperties p = mass_properties(b);
        return py::make_tuple(p.mass, p.inertia);
      },
      py::arg("body"));
  m.def("validate_model", &validate_model, py::arg("model"));
  m.def("ode_error_selftest", &ode_error_selftest);
}
