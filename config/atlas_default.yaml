# The small default grip atlas (issue 6): Algorithm 2 solved in advance on a grid of hand poses
# for the default handle, so `lookup_max_force` works out of the box. Generated, never edited:
#   hand-grip atlas config/atlas_default.yaml --out data/atlas_default.parquet
#   (equivalently: python -m hand_grip_node.studies.atlas config/atlas_default.yaml)
# Rerunning after an interruption computes only the missing cases. Angles in degrees; the axes
# are explained in hand_grip_node/studies/atlas/spec.py. An axis is a list, one value, or {from, to, num}
# (inclusive, evenly spaced); every combination of the axis values is one case.
name: default
output: data/atlas_default.parquet
# Base of the per-case seeds (each case's seed is a hash of this and the case's inputs).
# Any fixed number; 6 = the issue number.
seed: 6

axes:
  # "" = the `default:` preset of config/handles.yaml (the single source of truth for handles).
  handle: [""]
  # The paper advises relying on the no-gravity model (section 4: with gravity "the results are
  # not consistent ... many of the simulations failed"), so the default atlas has none.
  gravity: [false]
  # Joint-torque factor (docs/design.md: one `strength` factor scales the torque limits for a climber
  # profile). `config` = the `strength:` of config/joints.yaml, i.e. what the node uses by default.
  strength: [config]
  # Pull down and pull up: the paper's two scenarios (section 3, Table 2).
  direction: [down, up]
  # Angle of the pull out of the wall plane (0 = along the wall). config/optimiser.yaml's sampler
  # measured F_max 71-153 N from 0 to 40 deg and no grip at 50 and 60 deg (the fingers slip off the
  # edge; the model before issue 10 reported ~11 N there that was not an equilibrium); the atlas spans
  # 0..60 deg so a climber model sees that collapse as "no grip" instead of "outside the atlas". Estimate: 10 deg steps, 7 values; the paper's Fig. 4 fits
  # the force against this angle with a straight line, so linear interpolation between 10 deg
  # neighbours follows its trend.
  pull_angle_deg: {from: 0.0, to: 60.0, num: 7}
  # Palm twist about the pull axis: the sampler's range (`sampler.twist_deg`: +-15 deg, a
  # climber's natural pronation/supination on an edge); estimate: 3 values (-15, 0, 15).
  twist_deg: [-15.0, 0.0, 15.0]
  # The paper never pulls sideways and always along the palm (section 3): single values 0.
  pull_side_deg: [0.0]
  pull_palmar_deg: [0.0]
  pull_radial_deg: [0.0]

# Independent CMA-ES runs per case. The node's search is one run of 200 evaluations, whose answer
# varies from seed to seed by a median 9.5 %, worst 40 % (issue 11, hand_grip_node/bench/bench_search.py); the atlas is
# solved once, in advance, so each case runs that search five times (its runs share the case's
# max_evaluations below, 200 each) and answers with the best. Measured (docs/calibration.md, atlas):
# with three runs the trend test found 5 rises of F_max with the pull angle beyond the rows' spread,
# with five 1 (the same seeds: runs 1-3 are the three-run atlas), at 508 s instead of 474 s. Every row says how many of them
# reached its answer (restarts_agreeing, within agreement_tolerance), their spread
# (restart_spread), and lists each run's best (restart_forces): (max - min) / max of those is the
# uncertainty the row states (test/unit/test_atlas_shipped.py holds the trend of the pull angle to it).
restarts: 5

# Algorithm 2 settings per case: keys of config/optimiser.yaml's `search:` section override it;
# here only the budget (5 runs x 200 evaluations, population 10, stage2 fast, as the node's default
# run). Each case runs on one thread; the sweep runs cases in parallel instead (bench/bench_atlas.py
# measures cases per minute).
search: {max_evaluations: 1000}
