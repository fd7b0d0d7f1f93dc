# Joint ranges of motion and maximum torques (simcore), one entry per joint axis in the
# docs/design.md order. Angles in degrees here (converted to rad on load), torques in N*m.
# Sources:
#   [ROM]  Eaton, "Hand: joint motion" and the MyoHand model ranges, as listed in docs/design.md:
#          finger MCP -45..90, PIP 0..100, DIP ~ -30..80; thumb CMC flexion -45..40,
#          abduction -29..45, thumb MCP -10..55, IP -15..80.
#   [PB80] Purves & Berme 1980: index joint torques in maximal tasks up to ~1.0 N*m (MCP),
#          ~0.6 N*m (PIP).
#   [Li02] Li et al. 2002: 4-finger share of maximal grip force index/middle/ring/little
#          32/33/24/12 %; other fingers are scaled from the index by share/32.
#   [SJ03] Stegink Jansen et al. 2003: male tip pinch ~ 69 N.
#   [Q03]  Quaine et al. 2003: climbers' fingertip MVC 420 +- 46 N vs 342 +- 56 N (ratio 1.23).
# PIP limits 0..100 deg: the straight start pose (0) is the lower stop.

# One global factor on every max_torque (a climber profile).
strength: 2.26             # factor on every max_torque (a climber profile); measured: Table 2 mean measured F_max 106.1 N vs the paper's 108.8 N (docs/calibration.md#strength)
benchmark_strength: 2.83   # the benchmark's own strength, so a recalibration does not move it (docs/calibration.md#benchmark-strength)

joints:
  # --- index: [PB80] MCP 1.0, PIP 0.6; DIP [est] = PIP * (PIP/MCP) = 0.36 (same distal ratio)
  index_mcp:      {lower: -45, upper: 90,  max_torque: 1.00}
  index_pip:      {lower: 0,   upper: 100, max_torque: 0.60}
  index_dip:      {lower: -30, upper: 80,  max_torque: 0.36}
  # --- middle: index x 33/32 [Li02]
  middle_mcp:     {lower: -45, upper: 90,  max_torque: 1.031}
  middle_pip:     {lower: 0,   upper: 100, max_torque: 0.619}
  middle_dip:     {lower: -30, upper: 80,  max_torque: 0.371}
  # --- ring: index x 24/32 [Li02]
  ring_mcp:       {lower: -45, upper: 90,  max_torque: 0.750}
  ring_pip:       {lower: 0,   upper: 100, max_torque: 0.450}
  ring_dip:       {lower: -30, upper: 80,  max_torque: 0.270}
  # --- little: index x 12/32 [Li02]
  little_mcp:     {lower: -45, upper: 90,  max_torque: 0.375}
  little_pip:     {lower: 0,   upper: 100, max_torque: 0.225}
  little_dip:     {lower: -30, upper: 80,  max_torque: 0.135}
  # --- thumb
  thumb_cmc_flex: {lower: -45, upper: 40,  max_torque: 1.53}   # [est] 1.5 x MCP (larger thenar muscles; no direct source in our copy)
  thumb_cmc_abd:  {lower: -29, upper: 45,  max_torque: 1.53}   # [est] as the CMC flexion
  thumb_mcp:      {lower: -10, upper: 55,  max_torque: 1.02}   # [est] = IP: the same pinch force, the MCP flexors share the load
  thumb_ip:       {lower: -15, upper: 80,  max_torque: 1.02}   # [est] 69 N tip pinch [SJ03] x 14.8 mm (half the distal cylinder, Table 1)
