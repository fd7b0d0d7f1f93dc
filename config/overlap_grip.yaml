# The overlap fixed grip: simulation.yaml's settings that change in it (simcore.overlap_grip_model(cfg)), the
# model before issue 10's time-step work, kept to measure against (`make bench` figure `overlap_grip`). Its
# fixed grip takes its contacts from the geoms' overlap with the depths stage 1 left, and carries the stage-1
# forces that those depths and the contacts' creep hold: F_max at h and h/2 differs on 18 of the 20 benchmark
# inputs by more than 3 % (49 % worst) at the paper's h = 1 ms (simcore/README.md, Known limitations).
seat_contacts: false       # [measured] the fixed grip's contacts from dCollide, at stage 1's depths
