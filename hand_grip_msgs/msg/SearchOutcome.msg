# Outcome of one FindMaxForce goal, recorded to MCAP (mirrors the action result).

builtin_interfaces/Time stamp
bool success
string message
float64 max_force         # [N]
GripEvaluation best
uint32 evaluations
uint32 failed_evaluations
string bag_path
uint32 restarts                   # independent CMA-ES runs of the search (restarts)
uint32 restarts_agreeing          # how many of them reached max_force within agreement_tolerance
float64 restart_spread            # (max - min) / max of those runs' best F_max (NaN: none)
float64 agreement_tolerance       # relative, e.g. 0.03 = within 3 % of max_force
float64[] restart_forces          # [N] best F_max of each run, in run order (0 = none held)
