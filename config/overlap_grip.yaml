# The overlap fixed grip: simulation.yaml's settings as they were before issue 10's time-step work
# (simcore.overlap_grip_model(cfg)), kept to measure against in `make bench` (figure `overlap_grip`).
# Stage 1 on QuickStep, no speculative contacts, and the fixed grip's contacts from the geoms' overlap,
# with the depths stage 1 left: F_max at h and h/2 differs by 7.9 % (median), 18 of 20 benchmark inputs
# over 3 %, worst 49 %; a start moved by 10 um changes it by up to 23 % (simcore/README.md).
stage1_exact_lcp: 0        # [measured] QuickStep (8 SOR iterations) in stage 1
speculative_margin: 0.0    # [measured] contacts only once the geoms overlap
seat_contacts: 0           # [measured] the fixed grip's contacts from dCollide, at stage 1's depths
