# The seated fixed grip: simulation.yaml's settings that change in it (simcore.seated_model(cfg)).
# F_max at h and h/2 within 0.76 % (median; 3 of 20 benchmark inputs over 3 %) against 7.9 % / 18 of 20 for
# simulation.yaml's model, and a start moved by 10 um changes it by at most 2.4 % (23 % there).
# Not the default yet: fast vs ramp over 3 % on 1 of 20 benchmark inputs (0 in simulation.yaml's model; with gravity
# 0 against 1), 2 inputs outside the hold bracket, pull-up grips of the search that fail at the release, 3x the CPU,
# and the calibration, `hand-grip reproduce` and the atlas are not redone on it. docs/calibration.md (`time_step`).
stage1_exact_lcp: 1        # [measured] no chaos in stage 1 (QuickStep's 8 SOR iterations chatter on the soft contacts)
seat_contacts: 1           # [measured] the fixed grip keeps the fingers' pressing forces, not their impact depths, and
                           # its friction is elastic (Eq. 1's k and d in the tangent plane too), so it is determinate
