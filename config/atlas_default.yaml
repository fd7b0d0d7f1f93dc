# The small default grip atlas (issue 6): Algorithm 2 solved in advance on a grid of hand poses for
# the default handle, so `lookup_max_force` works out of the box. Generated, never edited:
#   hand-grip atlas config/atlas_default.yaml --out data/atlas_default.parquet
# A rerun computes only the missing cases; after a change of the config's form only, `--restamp`.
# Angles in degrees; the axes: hand_grip_node/studies/atlas/spec.py. An axis is a list, one value,
# or {from, to, num} (inclusive, evenly spaced); every combination of the axis values is one case.
name: default
output: data/atlas_default.parquet
seed: 6                    # base of the per-case seeds (a hash of it and the case's inputs); any fixed number, 6 = the issue

axes:
  handle: [""]             # "" = the `default:` preset of config/handles.yaml
  gravity: [false]         # the paper advises the no-gravity model (section 4: with gravity "many of the simulations failed")
  strength: [config]       # config = the `strength:` of config/joints.yaml, what the node uses by default
  direction: [down, up]    # the paper's two scenarios (section 3, Table 2)
  pull_angle_deg: {from: 0.0, to: 60.0, num: 7}   # 10 deg steps past the sampler's 40 so "no grip" at 50-60 shows (docs/calibration.md#pull-angle-range); the paper's Fig. 4 is linear in it
  twist_deg: [-15.0, 0.0, 15.0]   # the sampler's range (sampler.twist_deg), 3 values; estimate
  pull_side_deg: [0.0]     # the paper never pulls sideways (section 3)
  pull_palmar_deg: [0.0]   # the paper pulls along the palm (section 3)
  pull_radial_deg: [0.0]   # the paper pulls along the palm (section 3)

restarts: 5                # independent CMA-ES runs per case sharing max_evaluations, the best answers; measured: docs/calibration.md#atlas-restarts

search: {max_evaluations: 1000}   # overrides of config/optimiser.yaml `search:`: 5 runs x 200 evaluations, the node's single run each
