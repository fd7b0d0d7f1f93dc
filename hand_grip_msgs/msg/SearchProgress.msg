# Progress of one FindMaxForce goal, recorded to MCAP (mirrors the action feedback).

builtin_interfaces/Time stamp
uint32 generation
uint32 evaluations
uint32 max_evaluations
float64 best_force        # [N]
float64 best_objective
float64 sigma
uint32 restart           # index of the CMA-ES run (restart) this generation belongs to
