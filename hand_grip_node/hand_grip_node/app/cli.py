"""``hand-grip``: the project's command line (ros2cli is not installable here).

  hand-grip evaluate ...        call /hand_grip/evaluate_grip, print the answer as YAML
  hand-grip optimise ...        send a FindMaxForce goal, progress bar; Ctrl-C cancels it
  hand-grip bag info BAG        topics, counts, duration, best force (also unfinished bags)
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
import time

import yaml

SERVICE = "/hand_grip/evaluate_grip"
ACTION = "/hand_grip/find_max_force"
# wait_for_service/-server see only the request side; a reply sent before the server has
# matched this client's reply reader is dropped. Measured in this repo's tests: ~1 in 100
# fresh clients. Estimate: 0.3 s covers the endpoint matching that follows discovery.
DISCOVERY_SETTLE = 0.3
RESEND_AFTER = 10.0   # s; an evaluation takes 15-40 ms (simcore), so 10 s means a lost reply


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
                       help="16 target finger angles [rad], DESIGN.md joint order")
        g.add_argument("--degrees", action="store_true", help="--angles are in degrees")
        g.add_argument("--synergy", nargs="+", type=float, metavar="C",
                       help="up to 7 posture-synergy coefficients instead of --angles")
    g.add_argument("--gravity", action="store_true", help="simulate with gravity (-9.81 m/s^2 along y)")
    g.add_argument("--handle", metavar="PRESET", default="",
                   help="handle preset of config/handles.yaml (default: the node's default handle)")
    g.add_argument("--handle-size", nargs="+", type=float, metavar="V",
                   help="custom handle: WIDTH HEIGHT DEPTH [m] [INCLINATION rad]")
    p.add_argument("--timeout", type=float, default=60.0,
                   help="seconds to wait for the node and for the answer (default 60)")


def _reference():
    import simcore
    return simcore.reference_request()


def _fill_common(msg, args) -> None:
    ref = _reference()
    q = args.orientation or ref.hand_orientation
    msg.hand_orientation.x, msg.hand_orientation.y, msg.hand_orientation.z, msg.hand_orientation.w = \
        (float(v) for v in q)
    e = args.force_direction if args.force_direction is not None else ref.force_direction
    msg.force_direction.x, msg.force_direction.y, msg.force_direction.z = (float(v) for v in e)
    msg.gravity = bool(args.gravity)
    msg.handle.preset = args.handle
    if args.handle_size:
        sizes = list(args.handle_size) + [0.0] * (4 - len(args.handle_size))
        if len(args.handle_size) not in (3, 4):
            raise SystemExit("--handle-size needs WIDTH HEIGHT DEPTH [INCLINATION]")
        msg.handle.width, msg.handle.height, msg.handle.depth, msg.handle.inclination = sizes
    elif not args.handle and isinstance(ref.handle, str):
        msg.handle.preset = ref.handle


class _Ros:
    """rclpy context + one client node; Ctrl-C stays a KeyboardInterrupt (no rclpy handler)."""

    def __init__(self, name: str):
        import rclpy
        from rclpy.signals import SignalHandlerOptions
        self.rclpy = rclpy
        rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(name)

    def wait(self, future, timeout: float):
        self.rclpy.spin_until_future_complete(self.node, future, timeout_sec=timeout)
        if not future.done():
            raise TimeoutError(f"no answer within {timeout:g} s")
        return future.result()

    def close(self):
        self.node.destroy_node()
        if self.rclpy.ok():
            self.rclpy.shutdown()


def _print_yaml(data) -> None:
    print(yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=100), end="")


# ---------------------------------------------------------------- evaluate

def cmd_evaluate(args) -> int:
    from hand_grip_msgs.srv import EvaluateGrip
    req = EvaluateGrip.Request()
    _fill_common(req, args)
    ref = _reference()
    req.palm_position_init.x, req.palm_position_init.y, req.palm_position_init.z = \
        (float(v) for v in (args.palm_position or ref.palm_position_init))
    if args.synergy:
        req.synergy_coefficients = [float(c) for c in args.synergy]
    else:
        angles = args.angles or ref.finger_angles_target
        req.finger_angles_target = [math.radians(a) if args.degrees else float(a) for a in angles]
    return _with_ros("hand_grip_cli_evaluate", lambda ros: _call_service(ros, req, args.timeout))


def _call_service(ros, req, timeout: float) -> int:
    from hand_grip_msgs.srv import EvaluateGrip

    from .messages import to_plain
    from .render import force_label
    client = ros.node.create_client(EvaluateGrip, SERVICE)
    if not client.wait_for_service(timeout_sec=timeout):
        raise TimeoutError(f"service {SERVICE} not available (is hand-grip-node running on this "
                           "ROS_DOMAIN_ID?)")
    time.sleep(DISCOVERY_SETTLE)
    t0 = time.monotonic()
    response = None
    while response is None:  # resend: DDS drops a reply to a not-yet-matched client
        future = client.call_async(req)
        try:
            response = ros.wait(future, min(RESEND_AFTER, timeout))
        except TimeoutError:
            client.remove_pending_request(future)
            if time.monotonic() - t0 >= timeout:
                raise
    data = to_plain(response)
    data["latency_s"] = round(time.monotonic() - t0, 4)
    if response.evaluation.status == 0:
        data["summary"] = force_label(response.evaluation.max_force, response.evaluation.static_force)
    _print_yaml(data)
    return 0 if response.success else 1


def _with_ros(name: str, body) -> int:
    """body(ros) with an rclpy session; a timeout becomes exit code 2 with the reason."""
    ros = _Ros(name)
    try:
        return body(ros)
    except TimeoutError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    finally:
        ros.close()


# ---------------------------------------------------------------- optimise

class ProgressBar:
    def __init__(self, total: int, stream=sys.stderr, width: int = 30):
        self.total, self.stream, self.width = max(int(total), 1), stream, width
        self.tty = stream.isatty()
        self.t0 = time.monotonic()

    def update(self, fb) -> None:
        self.total = max(int(fb.max_evaluations), 1)
        done = min(int(fb.evaluations), self.total)
        filled = int(self.width * done / self.total)
        line = (f"[{'#' * filled}{'.' * (self.width - filled)}] {done}/{self.total} evaluations, "
                f"restart {getattr(fb, 'restart', 0)}, generation {fb.generation}, "
                f"best {fb.best_force:.1f} N, "
                f"{time.monotonic() - self.t0:.1f} s")
        self.stream.write(("\r" + line) if self.tty else (line + "\n"))
        self.stream.flush()

    def close(self) -> None:
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()


def run_goal(ros, goal, timeout: float, progress: bool = True, log=None):
    """Send a FindMaxForce goal, show feedback, cancel on Ctrl-C. Returns (status, result, n_feedback)."""
    from rclpy.action import ActionClient

    from hand_grip_msgs.action import FindMaxForce
    log = log or (lambda text: print(text, file=sys.stderr))
    client = ActionClient(ros.node, FindMaxForce, ACTION)
    if not client.wait_for_server(timeout_sec=timeout):
        raise TimeoutError(f"action {ACTION} not available (is hand-grip-node running on this "
                           "ROS_DOMAIN_ID?)")
    time.sleep(DISCOVERY_SETTLE)
    bar = ProgressBar(goal.max_evaluations or 1)
    feedback = []

    def on_feedback(msg):
        feedback.append(msg.feedback)
        if progress:
            bar.update(msg.feedback)

    # Ctrl-C (and SIGTERM) cancel the goal, even where the shell started us with SIGINT ignored
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    handle = ros.wait(client.send_goal_async(goal, feedback_callback=on_feedback), timeout)
    if not handle.accepted:
        raise RuntimeError("goal rejected by the node")
    result_future = handle.get_result_async()
    try:
        while not result_future.done():
            ros.rclpy.spin_until_future_complete(ros.node, result_future, timeout_sec=0.1)
    except KeyboardInterrupt:
        if progress:
            bar.close()
        log("Ctrl-C: canceling the goal (the result keeps the best grip so far)")
        ros.wait(handle.cancel_goal_async(), 10.0)
        ros.wait(result_future, 30.0)
    if progress:
        bar.close()
    answer = result_future.result()
    return answer.status, answer.result, len(feedback)


def grip_summary(result) -> dict:
    """Max force, grip and bag of a FindMaxForce result, as plain data."""
    from .render import force_label
    from .synergies import JOINT_NAMES
    best = result.best
    return {
        "success": bool(result.success),
        "message": result.message,
        "max_force_N": round(float(result.max_force), 3),
        "summary": force_label(best.max_force, best.static_force) if result.success else result.message,
        "evaluations": int(result.evaluations),
        "failed_evaluations": int(result.failed_evaluations),
        # the answer's own uncertainty: independent CMA-ES runs that reached it, and their spread
        "uncertainty": {
            "restarts": int(result.restarts),
            "restarts_agreeing": int(result.restarts_agreeing),
            "agreement_tolerance": round(float(result.agreement_tolerance), 4),
            "restart_spread": (round(float(result.restart_spread), 4)
                               if math.isfinite(result.restart_spread) else None),
            "restart_forces_N": [round(float(f), 2) for f in result.restart_forces],
        },
        "grip": {
            "palm_position_m": [round(v, 5) for v in (best.palm_position.x, best.palm_position.y,
                                                      best.palm_position.z)],
            "fingertips_in_contact": int(best.fingertips_in_contact),
            "finger_angles_deg": {n: round(math.degrees(a), 1)
                                  for n, a in zip(JOINT_NAMES, best.finger_angles)},
        },
        "bag": result.bag_path,
    }


def _goal_from_args(args):
    from hand_grip_msgs.action import FindMaxForce
    goal = FindMaxForce.Goal()
    _fill_common(goal, args)
    goal.max_evaluations = int(args.max_evaluations)
    goal.population_size = int(args.population)
    goal.seed = int(args.seed)
    return goal


def cmd_optimise(args) -> int:
    return _with_ros("hand_grip_cli_optimise", lambda ros: _optimise(ros, args))


def _optimise(ros, args) -> int:
    from action_msgs.msg import GoalStatus
    status, result, _ = run_goal(ros, _goal_from_args(args), args.timeout, progress=not args.quiet)
    data = grip_summary(result)
    data["status"] = {GoalStatus.STATUS_SUCCEEDED: "succeeded", GoalStatus.STATUS_CANCELED:
                      "canceled", GoalStatus.STATUS_ABORTED: "aborted"}.get(status, str(status))
    _print_yaml(data)
    return 0 if result.success else 1


# ---------------------------------------------------------------- bag, report, demo

def cmd_bag_info(args) -> int:
    from .bag import info
    _print_yaml(info(args.bag))
    return 0


def cmd_bag_recover(args) -> int:
    from .recover import recover
    _print_yaml(recover(args.bag))
    return 0


def cmd_bag_play(args) -> int:
    from .bag import play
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
    q = bag_sub.add_parser("info", help="topics, counts, duration, best force",
                           description="Print topics (type, count, durability), duration, the "
                                       "number of evaluations and the best force as YAML.")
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

    from . import atlas, reproduce
    reproduce.add_parser(sub)   # issue 4
    atlas.add_parser(sub)       # issue 6
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
