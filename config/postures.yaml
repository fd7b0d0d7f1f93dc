# Posture database for the posture synergies (issue 4; paper section 2, "eight postures
# demonstrated by an experienced climber", reduced by PCA to seven synergies).
#
# The paper's own eight postures are not published, so ours are seeded from published climbing
# grip types. Angles are in DEGREES (literature unit; converted to radians on load), joint order
# as docs/design.md: index, middle, ring, little (mcp pip dip each), then thumb_cmc_flex,
# thumb_cmc_abd, thumb_mcp, thumb_ip. Flexion positive, extension (hyperextension) negative.
# Every value lies inside the ROM of config/joints.yaml (docs/design.md: finger MCP -45..90,
# PIP 0..100, DIP -30..80; thumb CMC flex -45..40, abd -29..45, MCP -10..55, IP -15..80).
#
# Sources:
#   [F24] Fischer et al. 2024 (climbing grip types, finger joint angles): PIP about 87 deg in the
#         full crimp, 70 deg in the half crimp, 39 deg in the open hand; DIP hyperextended in the
#         full crimp.
#   [S01] Schweizer 2001 (J Biomech 34, crimp grip biomechanics), qualitative only: the crimp
#         keeps the MCP near neutral, the open hand and the hook flex it.
#   Values not given by a source are marked "estimate" with how they were derived.
#
# The little finger is shorter, so on a straight edge it flexes its MCP more than the others
# (estimate: +10..15 deg, from the ~20 mm shorter reach of the little finger, Table 1).
# The eight postures must be affinely independent (8 points spanning 7 dimensions) so that
# PCA yields seven non-zero synergies; small finger-to-finger differences guarantee that.

angle_unit: deg
n_components: 7

postures:
  full_crimp:
    source: "[F24] PIP 87 deg (index..ring), DIP hyperextended (-20 deg, within ROM -30); MCP
      near neutral [S01]; little finger estimate (MCP +12, PIP 80); thumb relaxed beside the
      index, estimate (neutral CMC, slight MCP/IP flexion)."
    angles:
      index:  [5, 87, -20]
      middle: [4, 88, -22]
      ring:   [6, 87, -18]
      little: [17, 80, -10]
      thumb:  [0, 10, 10, 10]
  crimp_thumb_lock:
    source: "Fingers as full_crimp [F24] with 2 deg more MCP flexion (estimate: the locked thumb
      pushes the index down); thumb wrapped over the index nail, estimate from the thumb ROM:
      CMC flexion 35 (of 40), abduction 25, MCP 40, IP 45."
    angles:
      index:  [8, 90, -22]
      middle: [6, 88, -20]
      ring:   [7, 86, -16]
      little: [18, 82, -8]
      thumb:  [35, 25, 40, 45]
  half_crimp:
    source: "[F24] PIP 70 deg; DIP slightly flexed (estimate 15 deg, neither hyperextended as in
      the full crimp nor curled as in the open hand); MCP 20 (estimate, between crimp and open
      hand [S01]); thumb relaxed (estimate)."
    angles:
      index:  [20, 70, 15]
      middle: [18, 71, 14]
      ring:   [21, 69, 17]
      little: [32, 66, 20]
      thumb:  [5, 15, 10, 5]
  open_hand:
    source: "[F24] PIP 39 deg; DIP flexed 40 (estimate: the open hand loads the distal pads with
      DIP flexion of the same order as PIP); MCP 35 (estimate [S01]); thumb abducted away from
      the handle (estimate)."
    angles:
      index:  [35, 39, 40]
      middle: [33, 40, 42]
      ring:   [36, 38, 38]
      little: [45, 42, 35]
      thumb:  [-10, 30, 5, 0]
  three_finger_drag:
    source: "Open hand [F24] on index, middle and ring (PIP 35-40, DIP 35-45, estimate); the
      little finger curled off the hold (estimate: MCP 70, PIP 90, DIP 50, inside ROM); thumb
      relaxed (estimate)."
    angles:
      index:  [30, 36, 38]
      middle: [28, 38, 45]
      ring:   [31, 35, 40]
      little: [70, 90, 50]
      thumb:  [-5, 20, 5, 5]
  slope:
    source: "Estimate: a sloper is held with nearly flat fingers to maximise skin contact; MCP
      25, PIP 20, DIP 15; thumb flat and abducted against the hold (CMC -15 flex, 35 abd,
      MCP 0, IP -5)."
    angles:
      index:  [25, 20, 15]
      middle: [24, 22, 14]
      ring:   [26, 19, 16]
      little: [35, 24, 12]
      thumb:  [-15, 35, 0, -5]
  jug_hook:
    source: "Estimate: the hook grip of a jug flexes every joint (MCP 55, PIP 80, DIP 55, from
      the hook-grip description in [S01]); thumb flexed beside the index (CMC 15, abd 20, MCP 25,
      IP 20)."
    angles:
      index:  [55, 80, 55]
      middle: [52, 82, 57]
      ring:   [56, 79, 52]
      little: [62, 75, 48]
      thumb:  [15, 20, 25, 20]
  pinch:
    source: "Estimate: fingers as a half-open hand on one side of the hold (MCP 40, PIP 50,
      DIP 30); the thumb opposes them on the other side (CMC flex 30, abd 40, MCP 20, IP 25),
      the pinch posture of tip-pinch tests (Stegink Jansen 2003)."
    angles:
      index:  [40, 50, 30]
      middle: [38, 52, 28]
      ring:   [41, 48, 31]
      little: [50, 46, 26]
      thumb:  [30, 40, 20, 25]
