# Outcome of one FindMaxForce goal, recorded to MCAP (mirrors the action result).

builtin_interfaces/Time stamp
bool success
string message
float64 max_force         # [N]
GripEvaluation best
uint32 evaluations
uint32 failed_evaluations
string bag_path
