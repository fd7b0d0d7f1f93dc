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
  # Algorithm 2 (CMA-ES over Algorithm 1), grouped as SearchSettings groups it; the measurements
  # behind these values: docs/calibration.md#search-settings.
  max_evaluations: 200      # evaluations of one search, every probe and replica included; measured: docs/calibration.md#budget
  population_size: 10       # CMA-ES population; pycma's default 4 + floor(3 ln n) for the n = 10 variables (3 palm + 7 synergies)
  seed: 1                   # default seed of one search (a search depends only on its seed)
  workers: 0                # evaluations of a generation run in parallel; 0 = os.cpu_count()
  parallel: threads         # threads (simcore releases the GIL) or processes (spawned, same config folder)
  stage2: fast              # simcore stage-2 mode: fast or ramp (paper-faithful)
  initial_posture: full_crimp   # start posture of postures.yaml (null: database mean); measured: docs/calibration.md#initial-posture
  progress_interval_s: 0.5  # s, FindMaxForce feedback at least this often; estimate: half the issue's 1 s bar
  cmaes:
    sigma0: 0.5             # normalised, 5 mm of palm / half a standard deviation of posture; estimate: 1/5 of the bound (pycma's advice)
    tolfun: 0.1             # objective units (0.1 N); pycma option; estimate: below what the simulation resolves
    tolx: 0.001             # normalised (10 um of palm); pycma option; estimate: below what the simulation resolves
    tolstagnation_generations: 30   # generations; pycma's tolstagnation; estimate
    tolflatfitness: 10      # generations of equal fitness (a generation failing alike) before pycma stops; estimate
  space:
    palm_step_m: 0.01       # m per normalised palm unit; estimate: a finger's width, the scale at which a grip changes
    palm_bound_m: 0.03      # m, palm offset bound around the placement rule; estimate: beyond it the palm is off the handle or in the wall
    coefficient_bound: 2.5  # synergy standard deviations; estimate: database postures lie within +-1.85 (measured), the ROM clip guards the rest
  restarts:
    count: 1                # independent CMA-ES runs sharing the budget (0: each run all that is left); measured: docs/calibration.md#restarts
    postures: [half_crimp, half_crimp]   # start postures of runs 1.. (cycled); estimate
    population_growth: 1.0  # run r has population_size * growth**r (IPOP: 2); estimate: ~270 evaluations per run leave too few generations doubled
    agreement_tolerance: 0.03   # relative; a run "reached the answer" within it; issue 11's bar for the seed spread
  verification:
    replicas: 5             # simulations per verified candidate (its median counts); measured: docs/calibration.md#verification
    top: 6                  # best candidates of each run verified; estimate
    jitter_palm_m: 1.0e-5   # m, standard deviation of a replica's palm start; measured: F_max is chaotic at this scale (docs/calibration.md#verification)
    jitter_angle_rad: 1.0e-4   # rad, standard deviation of a replica's finger targets; estimate: far below what a hand controls
  candidates:
    replicas: 1             # simulations per CMA-ES candidate, median counts (1: one); measured: docs/calibration.md#candidate-replicas
    jitter_palm_m: 1.0e-3   # m, their palm start jitter (standard deviation); estimate: what a hand cannot control
    jitter_angle_rad: 1.745e-2   # rad (1 deg), their finger target jitter; estimate: what a hand cannot control
  placement_probe:
    step_m: 0.005           # m out of the wall per step while the start penetrates; measured: docs/calibration.md#placement-probe
    max_steps: 8            # steps at most (4 cm); measured: docs/calibration.md#placement-probe
  start_scan:
    palm_y_m: [0.0, -0.01, -0.02, -0.03]   # m, palm-frame y offsets tried when the start does not hold; measured: docs/calibration.md#start-scan
    palm_z_m: [-0.005, 0.0, 0.005]          # m, palm-frame z offsets tried with them; estimate: +-5 mm out of the wall
    postures: [jug_hook]    # postures tried besides the initial one; measured: docs/calibration.md#start-scan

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
