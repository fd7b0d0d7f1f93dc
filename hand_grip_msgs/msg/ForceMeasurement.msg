# The measured force of one grip: what it holds when a hand places it with a hand's placement noise
# (the grip's start moved by N(0, palm_noise) per palm coordinate and N(0, angle_noise) per finger
# target, on draws no search selected on). A draw that fails, has fewer than min_fingertips
# fingertips on the handle or lets the palm travel more than max_palm_travel counts 0 N.
# All zero (draws = 0): not measured (a canceled search, or no grip).

float64 force                     # [N] the quantile (e.g. the median) of the draws' forces
float64 force_lower               # [N] distribution-free interval of that quantile ...
float64 force_upper               # [N] ...
float64 confidence                # ... at this level (e.g. 0.9)
float64 quantile                  # which quantile (0.5 = the median)
uint32 draws                      # jittered starts simulated
uint32 qualifying                 # of them, how many held under the rules above
float64 palm_noise                # [m] standard deviation per palm coordinate
float64 angle_noise               # [rad] standard deviation per finger target
uint32 min_fingertips
float64 max_palm_travel           # [m]
