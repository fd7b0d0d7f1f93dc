# Physics certificate of an evaluation (simcore.certificate, issue 10 deliverables 3 and 4): how the
# state at F_max is checked from outside the simulator, and the bars the certificate tests assert.
# Units SI (m, N, rad) unless a key ends in _deg. Every number says where it came from.
# Not part of a case's result: the atlas config hash skips this file.

numerics:
  # A contact's friction component at or below simulation.yaml's coulomb_abs_tolerance is not
  # judged (ratio 0); above it, a contact with normal force n <= 0 has ratio inf.
  # F_static (the linear program, scipy.optimize.linprog HiGHS) in simcore.evaluate's certificate
  # (true), or only for published grips (false: GripEvaluation messages, certificate.with_static_force).
  # Measured on this 2-core machine (shared, loaded): 4.2 ms CPU per LP on the reference jug
  # (5 contacts), median 4.7 ms over the 20 benchmark results (5-8 contacts); linprog's own floor
  # is 2.4-2.6 ms (a one-variable LP). That is above the issue's ~2 ms bar whatever an evaluation
  # costs (15-40 ms); the rest of the certificate costs 0.7-1.2 ms. So: false.
  static_force_every_evaluation: false
  # N, F_static's bound on one contact's normal force (estimate: no tissue under one phalanx or the palm presses
  # harder than the whole hand on a hold, 420 +- 46 N for climbers, Quaine et al. 2003; bounds self-balanced jams)
  max_contact_normal_force: 420.0

acceptance:
  # The bars of issue 10 deliverable 4 (tests assert them on every OK evaluation of seeded
  # searches and on every best grip). Torques: the bar is 1 + simulation.yaml torque_tolerance,
  # the simulator's own acceptance (1.01 today, the issue's "torques <= 1.01 x limit").
  friction_ratio: 1.02         # issue 10: friction <= 1.02 mu n per pyramid component (within 2 %)
  force_residual: 0.01         # issue 10: force residual <= 1 % of max(F, weight)
  joint_off_axis_deg: 1.0      # issue 10 deliverable 2: max hinge off-axis angle <= 1 deg
  joint_separation: 3.0e-4     # m, issue 10 deliverable 2: max anchor separation <= 0.3 mm
  static_ratio: 1.02           # issue 10: F_max <= 1.02 x F_static
  # Reported joint torques against the torques recomputed from the exposed contacts, internal loads
  # and weights, |diff| / limit. Estimate: the issue measured <= 2e-5 where no finger-finger
  # contact exists; 1e-3 leaves room for round-off of the positions (1 um x 100 N = 1e-4 N m).
  torque_mismatch: 1.0e-3
