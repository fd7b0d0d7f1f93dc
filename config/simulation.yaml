# Simulation, contact and controller settings for simcore (Algorithm 1).
# Sources: [paper] Orzechowski et al. 2020 section 2; [ODE] ODE user manual defaults;
# [est] estimate with the derivation next to it.

# --- contacts and integrator
time_step: 5.0e-4          # [measured] h = 0.5 ms; the paper's 1 ms is not converged for the light phalanxes' impacts:
                           # at 1 ms vs 0.5 ms 8 of the 20 benchmark inputs are over 3 % apart (up to 68 %), at 0.5 vs
                           # 0.25 ms all within 1.5 % (docs/calibration.md `time_step`)
erp: 4.872372845575796e-4  # [paper] w_ERP = 9.74e-4 at h = 1 ms, recomputed for h so that Eq. 1's k and d stay
cfm: 3.191554286937739e-4  # [paper] w_CFM = 3.19e-4 at h = 1 ms (m/N/s), recomputed: k = erp/(h cfm) = 3.05 kN/m,
                           # d = (1-erp)/cfm = 3.13 kN s/m (Eq. 1; simcore.time_step_variant)
mu: 1.0                    # [paper] friction coefficient, pyramid approximation (dContactApprox1)
max_contacts_per_pair: 3   # [est] enough for capsule-box (<= 2 per segment) and box-box faces; more costs time only
                           # (at most 16, the collision buffer)
max_contacts_per_step: 1024  # [est] contact joints per step: 16 bodies x 2 others x 3 = 96 hand-environment plus
                           # finger-finger pairs, ~10x headroom; a step over it makes the evaluation UNSTABLE
quickstep_iterations: 8    # [est] QuickStep SOR iterations; at most 8 (simcore rejects more: ODE 0.16 reorders rows
                           # from iteration 8 on with a process-global seed, breaking determinism across threads)
# stage 2 steps the fixed grip (one rigid body, ~10 contacts) with ODE's exact LCP (Dantzig, dWorldStep):
# QuickStep's unconverged friction rows let the fixed hand creep sideways by mm over seconds. Friction is
# Coulomb: each contact's pyramid (ODE's dPlaneSpace tangents) is mu x its normal force, and a step is
# re-solved from the same state with the normal forces it produced until they agree (simcore/README.md).
coulomb_tolerance: 0.005   # [est] relative: friction <= mu n (1 + 0.005) is Coulomb (the certificate's bar is 2 %)
coulomb_abs_tolerance: 1.0e-6  # [est] N: a friction component below this is round-off (ODE's LCP leaves it on unloaded
                           # contacts): 1e-8 of the paper's mean F_max, 1e-7 N m on a joint against limits >= 0.38 N m;
                           # the certificate judges friction above it (config/certificate.yaml)
coulomb_max_solves: 10     # [est] LCP solves per step at most (measured: see simcore/README.md)
coulomb_scale_recovery: 0.01  # [est] per step a contact's friction-coefficient correction relaxes by 1 % towards mu
                           # (back to mu within ~0.1 s once a sliding contact sticks)
quickstep_sor: 1.3         # [ODE] default over-relaxation
# --- issue 10's time-step bar (simcore/README.md, docs/calibration.md `time_step`): the seated fixed grip at
# h = 0.5 ms; config/overlap_grip.yaml is the fixed grip on the geoms' overlap, the model before it
stage1_exact_lcp: 0        # [measured] 1: stage 1 steps with ODE's exact LCP (dWorldStep) instead of QuickStep
speculative_margin: 0.0    # [measured] m: stage 1 gives a hand geom this close to the handle or wall that does not touch it
                           # a contact that stops it at the surface within the step (0: off); else its impact depth
                           # (~v h) stays in the grip
seat_contacts: 1           # [measured] 1: the merge seats each pressing contact: an unloaded Eq. 1 spring-damper along
                           # its normal and in its tangent plane at the contact point, capped by Coulomb (mu n);
                           # 0: the fixed grip's contacts come from the geoms' overlap, with stage 1's depths
seated_lift_off: 1.0e-9    # [est] m: a seated contact is off the handle once the hand has moved this far from it along
                           # its normal; it starts at zero depth, where round-off of the merge (~1e-17 m) would decide
world_erp: 0.1             # [ODE] default joint ERP 0.2 at 1 ms, halved with h (the same correction rate per second)
world_cfm: 1.0e-10         # [ODE] default joint CFM (double precision)
gravity: 9.81              # m/s^2, applied along -y_wall when a request asks for gravity
orientation_lock_max_torque: 1.0e4   # [est] N*m for the palm-orientation angular motor: far above any hand torque
orientation_lock_rate: 50.0          # [est] 1/s: the lock commands -rate x (orientation error) as angular velocity, so the
                                     # drift of QuickStep's unconverged rows (a few deg/s) is removed within ~20 ms

# --- palm holding force F_hand^fix: PI on palm position (+ small damping term)
palm_kp: 2.0e4             # [est] N/m: 100 N of finger reaction moves the palm 5 mm before the integrator acts
palm_ki: 2.0e5             # [est] N/(m s): removes the offset in ~0.1 s (ki/kp)
palm_kd: 200.0             # [est] N s/m: damping ratio kd/(2 sqrt(kp m)) ~ 0.85 for the 0.70 kg hand; the paper's
                           # controller is PI, the hand touches the soft contacts only after moving
palm_max_force: 2000.0     # [est] N saturation of the holding force

# --- finger joints: PID on the angle error -> velocity command of an ODE joint motor whose torque is
# capped at the joint's max_torque x strength (implicit, stable for the 6e-6 kg m^2 distal phalanxes at h = 1 ms)
finger_kp: 30.0            # [est] 1/s: exponential approach to the target with a 33 ms time constant when not in contact
finger_ki: 0.0             # [est] 1/s^2: not needed, the motor removes steady error
finger_kd: 0.0             # [est] the motor's velocity constraint already damps
finger_saturation_error: 0.5  # [est] rad: the motor's torque cap is max_torque x strength x min(1, |error| / 0.5 rad), i.e. a
                           # proportional torque law that saturates at the joint limit (the paper's PID "torques ... saturate");
                           # a finger blocked 0.25 rad short of its target presses with half its limit
finger_max_speed: 20.0     # [est] rad/s command cap (a fast human finger flexion is ~20 rad/s)

# --- stage 1 settling (delta thresholds of Algorithm 1)
delta_palm_speed: 0.02     # [est] m/s: creep on the soft contacts is ~F/(n d) ~ 3 mm/s, slip grows past this in ~10 ms
delta_finger_speed: 0.5    # [est] rad/s: a finger pressing at its torque limit creeps into the soft contact at ~0.2 rad/s (F/(d r) with F ~ 20 N, r ~ 3 cm); free fingers reach this within 0.025 rad of target
stage1_min_steps: 300      # [est] 0.15 s: fingers need ~0.1 s to close at their torque limit
stage1_settle_steps: 60    # [est] the settle condition must hold 30 ms in a row
stage1_settle_check_steps: 20  # [measured] that condition is judged every 10 ms (once per 30 ms window before, which
                           # ended stage 1 at 360 steps where the hand had settled by 320: docs/calibration.md)
stage1_max_steps: 6000     # [est] 3 s timeout
# --- stage 2
delta_holding_force: 0.1   # [est] N: |F_hand^fix| below this counts as released
start_force: 2.0           # [est] N: "small F" of Algorithm 1 line 8 (with gravity on, plus the weight component against e_force)
release_steps: 600         # [measured] holding force lowered linearly to 0 over 0.3 s (docs/calibration.md)
release_alternations: 4    # [measured] Algorithm 1 lines 9-16: a slipping release restores the last held level, raises F
                           # by alternation_growth and continues, at most 4 times, else FAILED (docs/calibration.md)
torque_tolerance: 0.01     # [est] relative tolerance on the torque limits (1 %)
torque_violation_steps: 6  # [est] a violation (torque, force residual) must persist 3 ms (filters one-step solver noise)
equilibrium_force_residual: 0.005  # [est] a judged equilibrium's net force on the hand is at most 0.5 % of its load (m a of
                           # the creep is ~1e-4; a hand that starts to slide below delta_palm_speed has ~1e-2 and more)
max_palm_travel: 0.05      # [est] m from r_init: beyond it the hand has slid off
max_initial_penetration: 0.01  # [est] m: a start pose deeper than this inside the handle/wall is rejected (UNSTABLE) at
                           # step 0; the soft contacts (30 N per cm per point) would trap the light phalanxes
max_joint_separation: 0.005    # [est] m: a joint whose anchors drift apart this far has diverged (UNSTABLE)
runaway_speed: 50.0        # [est] m/s: any body faster than this = UNSTABLE. A fingertip may legitimately reach
                           # ~8 m/s (three joints at the 20 rad/s cap, 0.13 m finger); a diverging run passes 50 m/s
                           # within a few steps
runaway_angular_speed: 5000.0  # [est] rad/s: any body spinning faster = UNSTABLE (light phalanxes jitter at a few
                           # hundred rad/s when trapped between soft contacts, which stage 1 tolerates)
max_force: 5000.0          # [est] N search cap
stage2_max_steps: 400000   # [est] 200 s: "too many iterations" of Algorithm 1 line 16
# ramp ("paper-faithful"): F raised by small fixed steps while in equilibrium
ramp_force_step: 0.1       # [est] N per level (0.15 % of a 70 N grip, 1 % of a 10 N one)
ramp_hold_steps: 20        # [est] 10 ms: the final equilibrium check of each level
ramp_settle: 1             # [est] 1: each level is settled quasi-statically first (settle_* below); without it the
                           # result depends on the loading rate (docs/calibration.md)
# fast: a coarse ramp from the last equilibrium, then bisection on saved states
fast_step: 6.0             # [measured] N: coarse levels F + max(fast_step, fast_step_fraction x F), each settled like a
fast_step_fraction: 0.1    # [measured] ramp level, then bisection of the last step (benchmark vs the ramp: docs/calibration.md;
                           # 5 N before; at 6 N fast vs ramp within 0.8 %, the strength-4.0 variant 0.8 %, 7 % fewer
                           # stage-2 steps; 7 and 8 N put that variant at 3.8 / 2.8 %)
alternation_growth: 2.0    # [measured] factor on F of one release alternation (release_alternations)
fast_rel_tolerance: 0.004  # [est] bisection stops at 0.4 % bracket width
fast_load_prediction: 1    # [measured] 1: where the last two held levels show an elastic grip (same contacts, none slid), the
                           # next level goes fast_prediction_fraction of the way to the first torque limit or friction bound
                           # the line through them predicts, and a torque-limited bracket is closed by probing just below and
                           # above where its two ends' torques cross the limit; 0: the coarse ramp and bisection only
                           # (simcore/README.md, docs/calibration.md `fast_load_prediction`)
fast_prediction_fraction: 0.95  # [measured] of the way to the predicted limit: the line is exact for an elastic grip, and a
                           # level short of the limit is a held level (its torques give the next, closer prediction)
fast_probe_steps: 80       # [est] 40 ms: the final check window at the smallest F after the release and of a hold test's
                           # force (slip at 1 % overload reaches delta_palm_speed in ~15 ms); fast levels use ramp_hold_steps
# quasi-static settling of a probe (fast mode, the start-force hold and hold tests): the Eq. 1 contacts are
# over-damped with tau = d/k = h (1-erp)/erp = 1.03 s, so a load change needs seconds of creep. Each of
# settle_jumps windows of settle_window_steps steps ends by moving the hand by v*tau (where the creep ends
# for a fixed contact set) and zeroing its velocity; new contacts are picked up by the next window.
settle_jumps: 3            # [est] windows per probe
settle_window_steps: 4     # [measured] 2 ms per window: the seated hand's creep velocity is established within one
                           # step (m / (n d) ~ 20 us); 30 steps gave bit-identical F_max on the 20 benchmark inputs
settle_max_jump: 0.005     # [est] m cap of one jump (5 mm ~ the creep of a 100 N load on 6 contacts)
# --- numerical tuning of stage 2's Coulomb re-solve and of the fast search's predicted levels
coulomb_max_correction: 4.0      # [est] factor: most a contact's friction coefficient is divided by per re-solve, so a pulling contact (ratio infinite) loses its friction over a few re-solves, not at once
fast_past_predicted_limit: 0.5   # [est] fraction of fast_rel_tolerance: a torque limit predicted within the coarse level is probed this far past it, so the level expected to fail closes the bracket within the tolerance
fast_predicted_half_width: 0.45  # [est] fraction of fast_rel_tolerance: a torque-limited bracket is probed this far below and above its predicted limit; under 0.5, so two levels close a bracket narrower than the tolerance
fast_bracket_margin: 0.05        # [est] fraction of the bracket's width that a predicted bracket level keeps from either end, so that every level shrinks the bracket
