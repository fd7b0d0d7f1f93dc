# Physics certificate of an evaluation (simcore.certificate, issue 10 deliverables 3 and 4): how the
# state at F_max is checked from outside the simulator, and the bars the certificate tests assert.
# Units SI (m, N, rad) unless a key ends in _deg. One line per value. Not part of a case's result:
# the atlas config hash skips this file. A friction component at or below simulation.yaml's
# coulomb_abs_tolerance is not judged (ratio 0); above it, a contact with n <= 0 has ratio inf.

numerics:
  static_force_every_evaluation: false   # F_static's LP in every evaluation (true) or only for published grips; measured: docs/calibration.md#static-force
  max_contact_normal_force: 420.0   # N, F_static's bound on one contact's normal force; estimate: no phalanx presses harder than a climber's whole hand, 420 +- 46 N (Quaine et al. 2003); bounds self-balanced jams

acceptance:
  # issue 10 deliverable 4's bars; torques: 1 + simulation.yaml torque_tolerance, the simulator's own (1.01)
  friction_ratio: 1.02         # issue 10: friction <= 1.02 mu n per pyramid component (within 2 %)
  force_residual: 0.01         # issue 10: force residual <= 1 % of max(F, weight)
  joint_off_axis_deg: 1.0      # issue 10 deliverable 2: max hinge off-axis angle <= 1 deg
  joint_separation: 3.0e-4     # m, issue 10 deliverable 2: max anchor separation <= 0.3 mm
  static_ratio: 1.02           # issue 10: F_max <= 1.02 x F_static
  torque_mismatch: 1.0e-3      # |reported - recomputed joint torque| / limit; estimate: the issue measured <= 2e-5, room for 1 um x 100 N round-off
