# Parameters of the ROS 2 node `hand_grip` (issue 5).
#   hand-grip-node --ros-args --params-file config/hand_grip_node.yaml
# The node also reads this file (from the config folder: HAND_GRIP_CONFIG_DIR / simcore.config_dir(),
# else the copy installed in share/hand_grip_node/config) for the defaults of every parameter, so
# starting it without --params-file gives the same values. Ranges are enforced by the parameter
# descriptors. Units SI (m, N, rad, s). Every number says where it came from. What decides where
# files go, the caps and limits, worker and thread counts (node.READ_ONLY) is read-only after start;
# default_handle, gravity, search.max_evaluations/population_size and markers.* stay dynamic.
# The key matches a node named hand_grip in any namespace (/right/hand_grip too; a plain
# `hand_grip:` matches only /hand_grip).
/**/hand_grip:
  ros__parameters:
    # Which hand: right | left; "" = the `hand:` of config/hand_model.yaml (the left hand is its
    # mirror image, docs/design.md "Frames"). hand_grip_node/launch/ starts one node of each.
    hand: ""
    # Prefix of every frame the node publishes (wall, palm, links), e.g. "right/", as
    # robot_state_publisher's frame_prefix: two hands in one TF tree never share a frame.
    frame_prefix: ""
    # The z-up frame (REP 103) the wall frame hangs in, on /tf_static; not prefixed, so every
    # hand's wall hangs in one world.
    parent_frame: world
    # Origin of the wall frame in parent_frame [m]: the handle's base centre (docs/design.md).
    # Range +-1000 m. Estimate: larger than any climbing wall; 0 puts the handle at the origin.
    wall_position:
      x: 0.0
      y: 0.0
      z: 0.0
    tf:
      # true: /tf has wall -> palm and every URDF link; false: wall -> palm only, for a
      # robot_state_publisher (with the same frame_prefix) that poses the links from joint_states.
      publish_links: true
    # Handle for requests whose HandleGeometry is empty (preset "" and all sizes 0).
    # "" = the `default:` preset of config/handles.yaml (single source of truth for handles).
    default_handle: ""
    # Gravity for every request: true switches gravity on even when a request leaves it false
    # (a node-wide "with gravity" mode, as in the paper's second Table 2 run); false = as requested.
    gravity: false

    search:
      # CMA-ES settings of FindMaxForce goals whose field is 0. 0 here = the `search:` section of
      # config/optimiser.yaml.
      max_evaluations: 0
      population_size: 0
      # Threads evaluating one CMA-ES generation in parallel; 0 = optimiser.yaml (os.cpu_count()).
      workers: 0
      # Caps: a goal asking for more is refused with a message naming the field.
      # Estimate: 2000 evaluations x <= 60 ms (simcore benchmark) = 2 min of CPU, 10x the
      # default budget; enough for a careful search, short enough not to monopolise 2 cores.
      max_evaluations_cap: 2000
      # Estimate: pycma's default for n = 10 variables is 10; 20x that is far past any use.
      population_size_cap: 200

    service:
      # EvaluateGrip calls simulated at the same time; more wait for a slot (none is refused).
      # Estimate: one per core on the 2-core machines; a goal's workers run besides these.
      workers: 2

    simulation:
      # true: one simcore evaluation at a time across the node (FIFO). Measured: concurrent
      # evaluations run clean since per-world threading (docs/calibration.md).
      serialize: false

    # Threads of the MultiThreadedExecutor. Estimate: 8 concurrent service clients (the
    # issue's test) + the running goal + cancel/goal/result handling + timers = 12.
    executor_threads: 12

    limits:
      # |q| of hand_orientation: not a node limit but simcore's QUATERNION_TOLERANCE (1e-3), so
      # the node and a direct simcore caller accept the same quaternions (docs/design.md).
      # |coordinate| of palm_position_init [m]. Estimate: the hand is 0.2 m long, the largest
      # handle preset < 0.3 m; 1 m from the handle can never touch it.
      position_limit: 1.0
      # Handle sizes [m]. Estimate: 2 mm is thinner than any crimp edge (~5 mm on training
      # boards); 1 m is larger than any climbing-wall volume a hand can grip.
      handle_size_min: 0.002
      handle_size_max: 1.0
      # |inclination| [rad]: pi/2 turns the top face straight down (docs/design.md handle convention).
      handle_inclination_max: 1.5707963267948966
      # |synergy coefficient| of EvaluateGrip. Estimate: optimiser.yaml bounds the search at 2.5
      # standard deviations; 100 is only a sanity bound (angles are clipped to the ROM anyway).
      synergy_coefficient_limit: 100.0

    recording:
      enabled: true
      # Folder for bags, relative to the node's working directory (the repository root under
      # `make demo`); every bag is created inside it with a name the node derives.
      bag_dir: bags/
      # Seconds between chunk flushes: a SIGKILL loses at most this much (issue: <= 1 s).
      flush_period: 0.5

    # Grip atlas (issue 6) behind /hand_grip/lookup_max_force. "" = $HAND_GRIP_ATLAS, else
    # data/atlas_default.parquet beside the config folder; a missing atlas only makes that
    # service answer success=false.
    atlas_path: ""

    markers:
      enabled: true
      # Contact force arrows [m per N]. Estimate: 100 N (the paper's typical F_max is 109 N)
      # split over ~5 contacts draws 2 cm arrows next to 2-5 cm phalanxes.
      force_scale: 0.001
      # Side of the square wall patch drawn behind the handle [m]. Estimate: 2-3 hand lengths.
      wall_size: 0.5
      # Thickness of that patch [m], drawn behind the wall's surface. Estimate: thin enough to
      # read as a plane, thick enough (10 mm) not to flicker against the handle's base in RViz.
      wall_thickness: 0.01
      # Diameter of the contact point spheres [m]; fingertip ones are drawn larger and red.
      # Estimate: a bit smaller than a fingertip capsule (~16-18 mm diameter, Table 1).
      contact_diameter: 0.006
      # Fingertip contact spheres, times contact_diameter. Estimate: 9 mm stands out from the
      # 6 mm ones and still fits inside a fingertip capsule.
      fingertip_contact_scale: 1.5
      # Letter height of the F_max label above the handle [m]. Estimate: 10 mm reads at the
      # ~0.5 m view of the wall patch and is a third of the 30 mm jug's height.
      text_height: 0.01
      # Contact force arrows [m]: shaft diameter, head diameter, head length (RViz ARROW
      # scale x, y, z). Estimate: the shaft a quarter of contact_diameter, the head twice the
      # shaft, so a 2 cm arrow (force_scale) keeps a visible head.
      arrow_shaft_diameter: 0.0015
      arrow_head_diameter: 0.003
      arrow_head_length: 0.004

    shutdown:
      # Seconds a running goal gets after SIGINT/SIGTERM to stop (it checks before every
      # evaluation; one takes 15-40 ms, a generation of workers at most ~1 s with gravity) and
      # to send its result; then the node stops anyway. Estimate: 10x the slowest generation.
      timeout: 10.0
