# The seated fixed grip: simulation.yaml's settings that change in it (simcore.seated_model(cfg)).
# F_max at h and h/2 within 0.34 % (median; worst 4.8 %, 1 of 19 benchmark inputs over 3 %) against 7.9 % / 48.8 % /
# 18 of 20 for simulation.yaml's model, and a start moved by 10 um changes it by at most 1.8 % (23 % there).
# Not the default yet: on 3-5 of the 20 benchmark inputs the 0.1 N ramp ends 10-45 % away from the fast search
# (the ramp itself moves with its step: 39.0 / 42.5 / 50.0 N for 0.1 / 0.5 / 2 N on incut_20 pull down, the fast
# search 49-50 N for any of its steps), and 2x the CPU (80 vs 40 ms median). Measurements: docs/calibration.md (`time_step`).
stage1_exact_lcp: 1        # [measured] no chaos in stage 1 (QuickStep's 8 SOR iterations chatter on the soft contacts)
seat_contacts: 1           # [measured] the fixed grip keeps the fingers' pressing forces, not their impact depths
stage2_friction_slip: 3.0e-6  # [measured] best of 1e-6 / 3e-6 / 1e-5 / 3e-5 for F_max(h) vs F_max(h/2); a contact
                           # creeps 0.03 mm/s under 10 N of friction, which makes the split among sticking contacts unique
