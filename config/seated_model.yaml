# The seated fixed grip: simulation.yaml's settings that change in it (simcore.seated_model(cfg)).
# F_max at h and h/2 within 2.6 % on every one of the 20 benchmark inputs (median 0.15 %; simulation.yaml's
# model: 7.9 % / 18 of 20 over 3 %, worst 49 %), at h/2 and h/4 within 1.1 %, a start moved by 10 um changes it
# by at most 0.2 % (23 % there), fast vs ramp within 0.2 % with and without gravity.
# Not the default: its grip starts unloaded, so a grip that holds by squeezing the handle (thumb against fingers,
# fingers against the palm) holds nothing once the holding force is gone; with the default search it found no grip
# for 9 of the 57 Table 2 inputs without gravity (pull angles 20-35 deg; simulation.yaml's model: 0). It costs
# 2.5-3.5x the CPU. simcore/README.md (Time-step convergence), docs/calibration.md (`time_step`).
stage1_exact_lcp: 1        # [measured] no chaos in stage 1 (QuickStep's 8 SOR iterations chatter on the soft contacts)
speculative_margin: 0.003  # [measured] m: a hand geom this close to the handle or wall is stopped at its surface within
                           # the step (at least v h of the fastest fingertip, ~2 m/s at 1 ms)
seat_contacts: 1           # [measured] the fixed grip's contacts are seated, unloaded, with elastic friction
