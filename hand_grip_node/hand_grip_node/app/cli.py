"""``hand-grip``: the project's command line (ros2cli is not installable here).

  hand-grip evaluate ...        call /hand_grip/evaluate_grip, print the answer as YAML
  hand-grip optimise ...        send a FindMaxForce goal, progress bar; Ctrl-C cancels it
  hand-grip bag info BAG        topics, counts, duration, forces (also unfinished bags)
  hand-grip bag recover BAG     rewrite an unfinished (killed) bag as a complete one
  hand-grip bag play BAG        republish a bag with its timing (--rate, --loop)
  hand-grip report BAG          PNG: force per evaluation, best so far, the best grip
  hand-grip demo                start the node, run one goal, print and report, stop the node
  hand-grip reproduce ...       the paper's Table 2 / Figs. 3-4 (issue 4)
  hand-grip atlas SPEC ...      the grip atlas sweep on Dask (issue 6)

Defaults for the grip inputs come from ``simcore.reference_request()`` (a known-good pull-down
grip on the default handle), so ``hand-grip evaluate`` and ``hand-grip optimise`` work bare.
"""
from __future__ import annotations

import argparse
import math
import signal
import sys

from .client import call_service, fill_common, grip_summary, print_yaml, reference, run_goal, with_ros

# ---------------------------------------------------------------- argument helpers

def _add_grip_inputs(p: argparse.ArgumentParser, posture: bool) -> None:
    g = p.add_argument_group("grip inputs (wall frame, SI units; defaults: simcore.reference_request())")
    g.add_argument("--orientation", nargs=4, type=float, metavar=("X", "Y", "Z", "W"),
                   help="hand orientation: quaternion of the palm frame in the wall frame")
    g.add_argument("--force-direction", nargs=3, type=float, metavar=("X", "Y", "Z"),
                   help="unit pull on the hand; 0 0 0 = -y_palm ('along the palm, pulling'); "
                        "pull down has a -y component")
    if posture:
        g.add_argument("--palm-position", nargs=3, type=float, metavar=("X", "Y", "Z"),
                       help="initial palm centre r_init [m]")
        g.add_argument("--angles", nargs=16, type=float, metavar="RAD",
                       help="16 target finger angles [rad], docs/design.md joint order")
        g.add_argument("--degrees", action="store_true", help="--angles are in degrees")
        g.add_argument("--synergy", nargs="+", type=float, metavar="C",
                       help="up to 7 posture-synergy coefficients instead of --angles")
    g.add_argument("--gravity", action="store_true", help="simulate with gravity (-9.81 m/s^2 along y)")
    g.add_argument("--handle", metavar="PRESET", default="",
                   help="handle preset of config/handles.yaml (default: the node's default handle)")
    g.add_argument("--handle-size", nargs="+", type=float, metavar="V",
                   help="custom handle: WIDTH HEIGHT DEPTH [m] [INCLINATION rad]")
    p.add_argument("--timeout", type=float, default=60.0,
                   help="seconds for the whole call: finding the node and its answer (optimise: "
                        "at the deadline the goal is canceled and its best grip so far shown; "
                        "default 60)")


# ---------------------------------------------------------------- evaluate

def cmd_evaluate(args) -> int:
    from hand_grip_msgs.srv import EvaluateGrip
    req = EvaluateGrip.Request()
    fill_common(req, args)
    ref = reference()
    req.palm_position_init.x, req.palm_position_init.y, req.palm_position_init.z = \
        (float(v) for v in (args.palm_position or ref.palm_position_init))
    if args.synergy:
        req.synergy_coefficients = [float(c) for c in args.synergy]
    else:
        angles = args.angles or ref.finger_angles_target
        req.finger_angles_target = [math.radians(a) if args.degrees else float(a) for a in angles]
    return with_ros("hand_grip_cli_evaluate", lambda ros: call_service(ros, req, args.timeout))


# ---------------------------------------------------------------- optimise

def _goal_from_args(args):
    from hand_grip_msgs.action import FindMaxForce
    goal = FindMaxForce.Goal()
    fill_common(goal, args)
    goal.max_evaluations = int(args.max_evaluations)
    goal.population_size = int(args.population)
    goal.seed = int(args.seed)
    return goal


def cmd_optimise(args) -> int:
    return with_ros("hand_grip_cli_optimise", lambda ros: _optimise(ros, args))


def _optimise(ros, args) -> int:
    from action_msgs.msg import GoalStatus
    status, result, _ = run_goal(ros, _goal_from_args(args), args.timeout, progress=not args.quiet)
    data = grip_summary(result)
    data["status"] = {GoalStatus.STATUS_SUCCEEDED: "succeeded", GoalStatus.STATUS_CANCELED:
                      "canceled", GoalStatus.STATUS_ABORTED: "aborted"}.get(status, str(status))
    print_yaml(data)
    return 0 if result.success else 1


# ---------------------------------------------------------------- bag, report, demo

def cmd_bag_info(args) -> int:
    from ..ros.bag import info
    print_yaml(info(args.bag))
    return 0


def cmd_bag_recover(args) -> int:
    from ..ros.recover import recover
    print_yaml(recover(args.bag))
    return 0


def cmd_bag_play(args) -> int:
    from ..ros.bag import play
    signal.signal(signal.SIGINT, signal.default_int_handler)   # Ctrl-C ends --loop
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    try:
        play(args.bag, rate=args.rate, loop=args.loop, topics=args.topics,
             start_delay=args.delay, log=lambda text: print(text, file=sys.stderr))
    except KeyboardInterrupt:
        pass
    return 0


def cmd_report(args) -> int:
    from .report import write_report
    print(write_report(args.bag, args.output))
    return 0


def cmd_demo(args) -> int:
    from .demo import run_demo
    return run_demo(args)


# ---------------------------------------------------------------- parser

def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hand-grip", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser("evaluate", help="one Algorithm-1 evaluation via the node's service",
                       description="Call /hand_grip/evaluate_grip once and print the response as "
                                   "YAML. Exit 0 when the grip held (status OK), 1 otherwise, 2 "
                                   "when the node is not reachable.")
    _add_grip_inputs(p, posture=True)
    p.set_defaults(func=cmd_evaluate)

    p = sub.add_parser("optimise", aliases=["optimize"],
                       help="Algorithm 2 (CMA-ES) via the node's action, with a progress bar",
                       description="Send one FindMaxForce goal, draw a progress bar from its "
                                   "feedback and print max force, grip and bag as YAML. Ctrl-C "
                                   "cancels the goal and prints the best grip so far.")
    _add_grip_inputs(p, posture=False)
    p.add_argument("--max-evaluations", type=int, default=0,
                   help="evaluation budget (0 = the node's default)")
    p.add_argument("--population", type=int, default=0,
                   help="CMA-ES population size (0 = the node's default)")
    p.add_argument("--seed", type=int, default=1, help="CMA-ES seed (default 1)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_optimise)

    p = sub.add_parser("bag", help="inspect or replay a recorded bag",
                       description="Bags are rosbag2 (Jazzy) directories with one MCAP file; "
                                   "both commands also read files left unfinished by a crash.")
    bag_sub = p.add_subparsers(dest="bag_command", metavar="BAG_COMMAND", required=True)
    q = bag_sub.add_parser("info", help="topics, counts, duration, forces",
                           description="Print topics (type, count, durability), duration, the "
                                       "number of evaluations, the search's answer "
                                       "(search_best_force: the best Eq. 2 objective) and the "
                                       "largest F_max of any evaluation "
                                       "(largest_evaluation_force) as YAML.")
    q.add_argument("bag", help="bag directory (or its .mcap file)")
    q.set_defaults(func=cmd_bag_info)
    q = bag_sub.add_parser("recover", help="rewrite an unfinished (killed) bag as a complete one",
                           description="Read an unfinished bag linearly (every complete record "
                                       "up to a torn tail), write it again with MCAP summary "
                                       "and footer, and metadata.yaml with the true counts, "
                                       "so that seeking readers (rosbags, ros2 bag) open it. "
                                       "Run it only once the writer is gone; a finished bag "
                                       "is left as it is.")
    q.add_argument("bag", help="bag directory")
    q.set_defaults(func=cmd_bag_recover)
    q = bag_sub.add_parser("play", help="republish the recorded topics with their timing",
                           description="Republish every recorded message on its topic, with "
                                       "its recorded type and QoS (transient local stays "
                                       "transient local) and the recorded spacing in time.")
    q.add_argument("bag", help="bag directory (or its .mcap file)")
    q.add_argument("--rate", type=float, default=1.0,
                   help="playback speed factor (2 = twice as fast; default 1)")
    q.add_argument("--loop", action="store_true", help="start again at the end until Ctrl-C")
    q.add_argument("--topics", nargs="+", metavar="TOPIC", help="play only these topics")
    q.add_argument("--delay", type=float, default=1.0,
                   help="seconds to wait after creating the publishers for subscribers to be "
                        "discovered; playing starts earlier once every topic has one (default 1)")
    q.set_defaults(func=cmd_bag_play)

    p = sub.add_parser("report", help="PNG: force per evaluation, best so far, best grip",
                       description="Write a PNG with F_max of every recorded evaluation, the "
                                   "best-so-far curve and a render of the best grip.")
    p.add_argument("bag", help="bag directory (or its .mcap file)")
    p.add_argument("-o", "--output", help="PNG path (default: report.png inside the bag)")
    p.set_defaults(func=cmd_report)

    from .demo import add_arguments as add_demo_arguments
    p = sub.add_parser("demo", help="start the node, run one goal, print and report, stop",
                       description="Start hand-grip-node with config/hand_grip_node.yaml, send "
                                   "one FindMaxForce goal for the default pull-down grip with a "
                                   "progress bar, print max force, grip and bag path, write the "
                                   "report PNG and stop the node. Exit 0 on success.")
    add_demo_arguments(p)
    p.set_defaults(func=cmd_demo)

    from ..studies import reproduce
    from ..studies.atlas import sweep
    reproduce.add_parser(sub)   # issue 4
    sweep.add_parser(sub)       # issue 6
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
