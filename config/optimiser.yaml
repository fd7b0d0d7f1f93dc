# Grip search (issue 4): Eq. 2 objective, failure penalty, CMA-ES (Algorithm 2) defaults,
# the initial palm placement rule, and the Table 2 case sampler of `hand-grip reproduce`.
# Units SI (m, N, rad) unless a key ends in _deg. Every number says where it came from.

objective:
  # Eq. 2: f = |r_init - r_final| * travel_scale - F_max * w_fingertips.
  # The paper adds metres to newtons as they are (scale 1 N/m), which makes the travel term
  # vanish next to ~100 N. Estimate: 1000 N/m, i.e. 1 mm of palm travel costs as much as 1 N of
  # force, so 1 cm (a typical stage-1 settling shift) is worth ~10 % of a typical F_max: the term
  # decides between grips of similar force and punishes large displacements, as the paper
  # intends ("large hand displacement indicates simulation problems").
  travel_scale: 1000.0      # N per m
  # w_fingertips by the number of fingertips on the handle. Paper: 1.0 for five, lower for
  # fewer. Estimate: four of five is still a firm climbing grip (Fig. 3 b, d): 0.9; below that
  # the weight halves per missing fingertip, so a two-fingertip grip needs ~4x the force of a
  # five-fingertip one to win (measured: without the steep fall, CMA-ES picked 2-fingertip grips of
  # ~330 N with unnatural postures, the "artificial solutions" the paper's weight discourages).
  fingertip_weight: {5: 1.0, 4: 0.9, 3: 0.5, 2: 0.25, 1: 0.1, 0: 0.05}
  # Failed evaluation (status != OK), the paper's rule: a large penalty that grows with the
  # distance travelled and falls with the progress the simulation made:
  #   f_fail = penalty_base + penalty_travel_scale * |r_init - r_final| - penalty_progress * progress
  # Estimate: penalty_base - penalty_progress = 5000 exceeds any OK objective (|F| < 5 kN
  # grips never occur, and the travel term stays < 1000 for < 1 m), so every failure ranks
  # below every success; inside the failures progress (0..1) is worth 5000 and 1 m of travel
  # 1000, so CMA-ES climbs from failing regions towards ones that get further.
  penalty_base: 10000.0
  penalty_travel_scale: 1000.0   # per m
  penalty_progress: 5000.0       # per unit of progress (0..1)

search:
  # Population: pycma's default 4 + floor(3 ln n) = 10 for the n = 10 variables of Algorithm 2
  # (3 palm coordinates + 7 synergy coefficients); the paper stresses small populations.
  population_size: 10
  # Evaluation budget of one search, all restarts, probes and verification replicas included.
  # measured: the single run strength and the atlas were calibrated with (docs/calibration.md)
  max_evaluations: 200
  seed: 1                   # default seed of one search (results depend only on the seed)
  workers: 0                # evaluations of a generation run in parallel; 0 = os.cpu_count()
  # threads: simcore releases the GIL (the contract); processes: spawned workers that load the
  # config from the same directory (a fallback should threaded simulation be unsafe).
  parallel: threads
  stage2: fast              # simcore stage-2 mode: fast (default) or ramp (paper-faithful)
  # CMA-ES start posture (the mean's 7 coefficients), a posture of postures.yaml or null for the
  # database mean. Measured: at the placement rule, full_crimp is the database posture that holds
  # (130-160 N, 4-5 fingertips) for both pull directions, while the mean posture fails there;
  # starting from the mean left 3 of 57 pull-up searches failing in every evaluation.
  initial_posture: full_crimp
  # Search space (normalised for CMA-ES): palm offset / palm_step_m and raw synergy coefficients.
  # palm_step_m: estimate, 1 cm = a finger's width, the scale at which a grip changes.
  palm_step_m: 0.01
  # Palm offset bounds: +-3 cm around the placement rule (estimate: beyond that the palm is off
  # the handle or inside the wall; stage 1's PI holding force keeps it near r_init).
  palm_bound_m: 0.03
  # Synergy coefficient bounds: +-2.5 standard deviations (estimate: covers every database
  # posture, whose coefficients lie within +-1.85 (measured), while the ROM clip guards the rest).
  coefficient_bound: 2.5
  # sigma0 in normalised units: 0.5 = 5 mm of palm and half a standard deviation of posture
  # (estimate: a fifth of the bound, pycma's advice of ~1/4-1/5 of the search range).
  sigma0: 0.5
  # pycma tolerances (pycma option names). tolfun: 0.1 in objective units = 0.1 N of force;
  # tolx: 1e-3 normalised = 10 um of palm. Estimates well below what the simulation resolves.
  tolfun: 0.1
  tolx: 0.001
  tolstagnation_generations: 30   # estimate: stop after 30 generations without improvement
  # A run also ends when its best fitness has not improved by tolfun for this many generations
  # (0: off): it has converged into its basin, and a restart spends the rest of the budget better.
  # Measured (docs/calibration.md, "Where the seed spread comes from"): a single run of 1000 found
  # its best at evaluation 163 and still had it after 3000; with `restarts: 0` and 15 generations,
  # 1000 evaluations gave a seed spread median 11.4 %, worst 26.8 % on 4 hard inputs, against
  # 5.9 % / 40.8 % for one run of 1000: not better, so off.
  run_stagnation_generations: 0
  # pycma stops after `tolflatfitness` generations whose fitness values are all equal, which
  # happens when a whole generation fails alike; 10 lets the search walk out of such a region.
  tolflatfitness: 10
  # Restarts (issue 11): independent CMA-ES runs one after the other, each from the placement
  # rule with its own start posture and random stream (seed, r), sharing the budget equally;
  # 0 = as many runs as the budget allows, each given all that is left (with
  # run_stagnation_generations, a run ends once it has converged).
  # Default 1 (the single run); the measured restart search (restarts 3, replicas 5, 800
  # evaluations) and why it is not the default: docs/calibration.md.
  restarts: 1
  restart_postures: [half_crimp, half_crimp]
  # pycma's IPOP factor: run r has population_size * population_growth**r. Estimate: 1 (equal
  # populations): with ~270 evaluations per run a doubled population leaves too few generations.
  population_growth: 1.0
  # Verification: the verify_top best candidates of each run are re-simulated replicas - 1 times
  # from jittered starts (N(0, replica_palm_m) per palm coordinate, N(0, replica_angle_rad) per
  # finger target) and count with their median objective; only verified candidates can win.
  # Measured: F_max is chaotic in the start at the 10 um scale (docs/calibration.md). Estimates:
  # 5 replicas (a median that survives two outliers), 6 candidates per run, jitter far below
  # anything a hand controls. Measured (bench_search.py `search_answer_reproduced`, 16 inputs x 3
  # seeds, docs/calibration.md "Answers the simulator reproduces"): without verification 25 of 48
  # answers were reproduced within 3 % by the median of 8 re-simulations from such jittered starts
  # (one, 151.7 N, exists only within ~1 um of its start: 70.5 N from every start 10 um away); with
  # 5 replicas 38 of 48, for 5 % more wall time and a mean F_max 6 % lower; in the default atlas
  # 11 of 30 rows hold over 3 % more than such a median, 20 of 30 before. Hence 5 (1 before).
  replicas: 5
  verify_top: 6
  replica_palm_m: 1.0e-5
  replica_angle_rad: 1.0e-4
  # Neighbourhood fitness (issue 11): every CMA-ES candidate is simulated candidate_replicas times,
  # from its own start and from starts jittered by N(0, candidate_jitter_palm_m) per palm coordinate
  # and N(0, candidate_jitter_angle_rad) per finger target; it counts with the median objective and
  # the median evaluation. A grip on a cliff edge of stage 1 (a 0.1 mm / 0.1 deg change loses a
  # fingertip, docs/calibration.md) then is not a maximum. Estimates: 1 mm / 1 deg, what a hand
  # cannot control; 3 simulations, the smallest count with a median. Measured (1500 evaluations,
  # 3 seeds): seed spread 6.9 % / 2.5 % / 28.4 % on down/a0/t0, up/a0/t0, up/a10/t-15 (29 % /
  # 7-41 % / 9.6 % for one plain run of 1000), but 13.2 % / 16.9 % / 84.9 % on down/a20/t-15,
  # up/a20/t15, up/a25/t-5, at 20-90 s wall: no better than the plain run of 200, so 1 (off).
  candidate_replicas: 1
  candidate_jitter_palm_m: 1.0e-3
  candidate_jitter_angle_rad: 1.745e-2
  # Progress (FindMaxForce feedback) after every generation and, while one runs, at least every
  # progress_interval_s. Estimate: 0.5 s, half the issue's 1 s bar (a generation of 10 takes
  # ~0.3 s on the 2 free cores, measured ~1-3 s under a load average of 5).
  progress_interval_s: 0.5
  # A run "reached the answer" when its best verified F_max is within this of the answer's.
  # Estimate: 3 %, issue 11's bar for the seed-to-seed spread.
  agreement_tolerance: 0.03
  # A last run from the best x with a small sigma (share of the budget); measured on the old
  # physics: it raised one seed from 125 to 152 N and another not at all, i.e. it chases the
  # chaotic outliers that verification now removes. Off.
  polish_fraction: 0.0
  polish_sigma: 0.1

placement_probe:
  # If the start (placement rule + initial posture) fails before its first simulation step
  # (simcore: "the initial placement penetrates the handle or wall", e.g. straight fingers of a
  # tilted, twisted hand reaching into the wall), the start moves 5 mm out of the wall, at most
  # 8 times (4 cm). Measured: 2 of 57 sampled starts (pull angle ~38-40 deg, twist -6..-14 deg)
  # penetrated and left CMA-ES a flat, all-failing first generation; from 5-25 mm out they simulate.
  # The probe evaluations count as evaluations of the search.
  step_m: 0.005
  max_steps: 8

start_scan:
  # If the start (placement rule + initial posture, after the placement probe) does not hold,
  # every palm offset palm_y_m x palm_z_m (palm frame: y towards the fingers, z the palmar normal)
  # is tried with the initial posture and each of `postures`, in one batch, and the best holding
  # one by Eq. 2 becomes the start of the search (its centre and its first run's posture). The
  # scan's evaluations count as evaluations of the search; where the start holds there is none.
  # Measured (docs/calibration.md, `start_scan`): at pull angles 25-38 deg no database posture
  # holds at the placement rule, and the grips that searches find lie 15-30 mm back from the edge
  # (palm -y); on 9 such poses x 3 seeds (strength 2.35), searches from this grid's best start found 98-167 N
  # (mean 117.3 N; from the placement rule 0-112 N, from a grid reaching only 15 mm back 6.5-114 N,
  # trapped on one-fingertip grips). Estimates: 10 mm steps to palm_bound_m (a finger's width),
  # +-5 mm out of the wall, 2 postures: 23 evaluations (11.5 % of the default budget).
  palm_y_m: [0.0, -0.01, -0.02, -0.03]
  palm_z_m: [-0.005, 0.0, 0.005]
  postures: [jug_hook]

placement:
  # Initial palm position r_init (CMA-ES mean): palm centre = grip point on the handle +
  # R(hand_orientation) @ offset_palm_frame_m. The grip point is the centre of the handle's outer
  # edge that the fingers wrap: its top edge for a pull down, its bottom edge for a pull up.
  # Offset in the palm frame (x across, y towards the fingers, z palmar normal), taken from
  # simcore's known-good reference grip (simcore.reference_placement: the MCP line, i.e. the palm's
  # top edge, 38.5 mm below the handle's top face; the palmar face on the handle's outer face):
  # y = -(0.1046/2 + 0.0385), z = -0.040/2. The same rule, mirrored by the orientation, serves a
  # pull up (fingers down, wrapping the bottom edge).
  offset_palm_frame_m: [0.0, -0.0908, -0.020]

sampler:
  # Table 2 inputs: N random hand orientations, pull up or pull down, never sideways
  # (paper section 3). The force acts along the palm, pulling (e_force = -y_palm).
  cases: 57                 # the paper's 57
  seed: 2020                # the paper's year; any fixed seed
  pull_up_probability: 0.5  # estimate: paper got 25 up / 32 down of 57, i.e. ~even
  # Angle of the pull from the wall plane: 0 = along the wall, 90 = straight out of it.
  # Estimate: 0..40 deg. Measured with simcore (CMA-ES, 200 evaluations; the default atlas, twists
  # -15/0/15 deg, strength 1.92, the seated grip at h = 0.5 ms, the start scan): F_max 71-153 N from
  # 0 to 40 deg for both pull directions, no grip at 50 and 60 deg, where the fingers slip off the
  # edge (the model before held 0-61 N at 50 deg); the paper's 57 inputs had no failure, so its
  # range ended before that.
  pull_angle_deg: [0.0, 40.0]
  # Twist of the palm about the pull axis (which keeps the pull in the wall's vertical plane).
  # Estimate: +-15 deg, a climber's natural wrist pronation/supination on an edge.
  twist_deg: [-15.0, 15.0]

# F_max as a measurement (hand_grip_node.search.measurement, docs/design.md "What F_max means"): a
# grip's force is the quantile of F_max over starts jittered at a hand's placement noise, from draws
# no search selects on, with a distribution-free interval.
measurement:
  draws: 15                 # jittered starts per measurement (issue 26: the statistic over 15 fresh draws)
  palm_m: 5.0e-4            # m, palm placement noise per coordinate (issue 26: ~0.5 mm, what a hand can control)
  angle_rad: 5.0e-3         # rad, finger-target noise (issue 26: 5 mrad, ~0.3 deg)
  quantile: 0.5             # the median: a hand placed with that noise holds at least this half of the time
  confidence: 0.9           # level of the interval (order statistics 4-12 of 15 for the median: 96.5 %)
  min_fingertips: 4         # a draw counts with >= 4 fingertips on the handle (Eq. 2 halves a 3-fingertip grip: 0.5 vs 0.9)
  max_palm_travel_m: 0.02   # m, and a palm travel <= 2 cm (estimate: Eq. 2 charges 20 N for it; answers travel 4-13 mm)
  seed: 2026                # the draws' own random stream (any fixed value; no search draws from it)
  workers: 2                # threads (estimate: the machine's 2 cores)
