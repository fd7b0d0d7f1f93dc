"""A ROS 2 client session of the command line and the demo: one rclpy node, the grip inputs of a
request, calling the service, running a goal with feedback, and printing answers.

The CLI (:mod:`.cli`) and the demo (:mod:`.demo`) both build on this module, so neither imports
the other's internals.
"""
from __future__ import annotations

import math
import signal
import sys
import time

import yaml

from ..ros.names import ACTION, SERVICE

# wait_for_service/-server see only the request side; a reply sent before the server has
# matched this client's reply reader is dropped. Measured in this repo's tests: ~1 in 100
# fresh clients. Estimate: 0.3 s covers the endpoint matching that follows discovery.
DISCOVERY_SETTLE = 0.3
# s a canceled goal gets to send its result (the best grip so far). Estimate: the node stops a
# search before its next evaluation (15-40 ms) and a generation in flight takes at most ~1 s.
CANCEL_GRACE = 10.0
RESEND_AFTER = 10.0   # s; an evaluation takes 15-40 ms (simcore), so 10 s means a lost reply



def reference():
    import simcore
    return simcore.reference_request()


def fill_common(msg, args) -> None:
    ref = reference()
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


class RosSession:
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


def print_yaml(data) -> None:
    print(yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=100), end="")


def call(ros, client, request, timeout: float):
    """``client``'s answer to ``request``, sent again after RESEND_AFTER without one (DDS drops
    a reply to a client whose reply reader the server has not matched yet; evaluations and
    lookups are idempotent); ``timeout`` bounds it all."""
    deadline = time.monotonic() + timeout
    while True:
        future = client.call_async(request)
        try:
            return ros.wait(future, max(min(RESEND_AFTER, deadline - time.monotonic()), 0.1))
        except TimeoutError:
            client.remove_pending_request(future)
            if time.monotonic() >= deadline:
                raise


def call_service(ros, req, timeout: float) -> int:
    """One EvaluateGrip call; ``timeout`` bounds the whole call, discovery included."""
    from hand_grip_msgs.srv import EvaluateGrip

    from ..core.text import force_label
    from ..ros.messages import to_plain
    deadline = time.monotonic() + timeout
    client = ros.node.create_client(EvaluateGrip, SERVICE)
    if not client.wait_for_service(timeout_sec=timeout):
        raise TimeoutError(f"service {SERVICE} not available (is hand-grip-node running on this "
                           "ROS_DOMAIN_ID?)")
    time.sleep(DISCOVERY_SETTLE)
    t0 = time.monotonic()
    response = call(ros, client, req, deadline - time.monotonic())
    data = to_plain(response)
    data["latency_s"] = round(time.monotonic() - t0, 4)
    if response.evaluation.status == 0:
        data["summary"] = force_label(response.evaluation.max_force, response.evaluation.static_force)
    print_yaml(data)
    return 0 if response.success else 1


def with_ros(name: str, body) -> int:
    """body(ros) with an rclpy session; a timeout becomes exit code 2 with the reason."""
    ros = RosSession(name)
    try:
        return body(ros)
    except TimeoutError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    finally:
        ros.close()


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
    """Send a FindMaxForce goal, show feedback, cancel on Ctrl-C. Returns (status, result, n_feedback).

    ``timeout`` bounds the whole goal: finding the server, its acceptance and the result. At the
    deadline (as on Ctrl-C) the goal is canceled and the canceled goal's result, the best grip so
    far, is awaited at most CANCEL_GRACE seconds more; TimeoutError if it does not come."""
    from rclpy.action import ActionClient

    from hand_grip_msgs.action import FindMaxForce
    log = log or (lambda text: print(text, file=sys.stderr))
    deadline = time.monotonic() + timeout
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
    handle = ros.wait(client.send_goal_async(goal, feedback_callback=on_feedback),
                      max(deadline - time.monotonic(), 0.1))
    if not handle.accepted:
        raise RuntimeError("goal rejected by the node")
    result_future = handle.get_result_async()
    why = None
    try:
        while not result_future.done() and time.monotonic() < deadline:
            ros.rclpy.spin_until_future_complete(ros.node, result_future, timeout_sec=0.1)
        if not result_future.done():
            why = f"no result within {timeout:g} s"
    except KeyboardInterrupt:
        why = "Ctrl-C"
    if why is not None:
        if progress:
            bar.close()
        log(f"{why}: canceling the goal (the result keeps the best grip so far)")
        grace = time.monotonic() + CANCEL_GRACE
        ros.wait(handle.cancel_goal_async(), CANCEL_GRACE)
        ros.wait(result_future, max(grace - time.monotonic(), 0.1))
    if progress:
        bar.close()
    answer = result_future.result()
    return answer.status, answer.result, len(feedback)


def grip_summary(result) -> dict:
    """Max force, grip and bag of a FindMaxForce result, as plain data."""
    from simcore import JOINT_NAMES

    from ..core.text import force_label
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
