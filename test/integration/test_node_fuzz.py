"""Seeded fuzz of the node from another process (issue 12): 1000 malformed EvaluateGrip
requests and 100 malformed FindMaxForce goals, each with one field broken. Every one is answered
success=false with that field named first; the node stays alive, its log holds no forged
line, and valid calls succeed afterwards."""
import copy
import math
import random

import pytest
from action_msgs.msg import GoalStatus
from rclpy.action import ActionClient

from hand_grip_msgs.action import FindMaxForce
from hand_grip_msgs.msg import GripEvaluation
from hand_grip_msgs.srv import EvaluateGrip

pytestmark = pytest.mark.integration
SEED = 12
REQUESTS = 1000
GOALS = 100
EXTREME = [0.0, 5e-324, 1e-300, 1e-170, 1e-12, 0.5, 2.0, 1e200, 1e308, -1e308]
NON_FINITE = [math.nan, math.inf, -math.inf]


def _hostile_text(rng: random.Random) -> str:
    # no NUL: a ROS string ends at it on the wire, so "\r\x00..." arrives as "\r"; and never
    # whitespace only: the node strips the name, and "" is the default handle (a valid request)
    pieces = ["jug\n[ERROR] [1700000000.0] [hand_grip]: forged", "\x1b[31mred\x1b[0m",
              "\r\t\x07", "x" * rng.choice([65, 1000, 100_000]), "edge_20\x1b", "\u2028",
              "ünïcödé", "../../etc"]
    text = "".join(rng.sample(pieces, rng.randint(1, 3)))
    return text if text.strip() else text + "?"


def _break_pose(msg, rng: random.Random) -> str:
    """Break theta_hand (a request's hand_pose_init.orientation, a goal's hand_orientation) or
    force_direction of msg; returns the field."""
    if rng.random() < 0.5:
        pose = hasattr(msg, "hand_pose_init")
        q = msg.hand_pose_init.orientation if pose else msg.hand_orientation
        if rng.random() < 0.3:
            setattr(q, rng.choice("xyzw"), rng.choice(NON_FINITE))
        else:   # all components scaled away from unit length (0 = the zero quaternion)
            scale = rng.choice([0.0, 1e-300, 1e-170, 1e-3, 0.5, 1.5, 1e200, 1e308])
            q.x, q.y, q.z, q.w = (scale * v for v in (0.5, -0.5, 0.5, 0.5))
        return "hand_pose_init.orientation" if pose else "hand_orientation"
    e = msg.force_direction
    if rng.random() < 0.3:
        setattr(e, rng.choice("xyz"), rng.choice(NON_FINITE))
    else:       # non-zero but far too short, whatever the exponent
        e.x, e.y, e.z = (rng.choice([0.0, 1.0, -1.0]) * 10.0 ** rng.uniform(-323, -10)
                         for _ in range(3))
        if (e.x, e.y, e.z) == (0.0, 0.0, 0.0):
            e.y = -1e-300
    return "force_direction"


def _break_handle(handle, rng: random.Random) -> str:
    kind = rng.randrange(5)
    if kind == 0:
        handle.preset = _hostile_text(rng)
        return "handle.preset"
    if kind == 1:                               # a preset and sizes at once
        handle.preset, handle.width, handle.height, handle.depth = "jug", 0.1, 0.05, 0.03
        return "handle.preset"
    handle.preset = ""
    handle.width, handle.height, handle.depth = 0.1, 0.05, 0.03
    if kind == 2:
        setattr(handle, rng.choice(["width", "height", "depth", "inclination"]),
                rng.choice(NON_FINITE))
        return "handle"
    if kind == 3:
        key = rng.choice(["width", "height", "depth"])
        setattr(handle, key, rng.choice([1e-300, 1e-4, -0.05, 2.0, 1e308]))
        return f"handle.{key}"
    handle.inclination = rng.choice([-1, 1]) * rng.choice([1.6, 3.0, 1e300])
    return "handle.inclination"


def malformed_request(base, rng: random.Random):
    """A copy of the valid request ``base`` with one field broken, and that field's name."""
    req = copy.deepcopy(base)
    kind = rng.randrange(5)
    if kind == 0:
        return req, _break_pose(req, rng)
    if kind == 1:
        p = req.hand_pose_init.position
        setattr(p, rng.choice("xyz"), rng.choice(NON_FINITE + [1.5, -3.0, 1e300]))
        return req, "hand_pose_init.position"
    if kind == 2:
        choice = rng.randrange(3)
        if choice == 0:
            req.finger_angles_target = [0.1] * rng.choice([1, 7, 15, 17, 40])
        elif choice == 1:
            angles = [0.1] * 16
            angles[rng.randrange(16)] = rng.choice(NON_FINITE + [3.2, -10.0, 1e308])
            req.finger_angles_target = angles
        else:
            req.synergy_coefficients = [0.5]           # angles and coefficients both
            return req, "synergy_coefficients"
        return req, "finger_angles_target"
    if kind == 3:
        req.finger_angles_target = []
        choice = rng.randrange(3)
        if choice == 0:
            req.synergy_coefficients = [0.1] * rng.randint(8, 30)
        else:
            coefficients = [0.0] * rng.randint(1, 7)
            coefficients[rng.randrange(len(coefficients))] = rng.choice(
                NON_FINITE + [100.5, -1e6, 1e308] if choice == 1 else NON_FINITE)
            req.synergy_coefficients = coefficients
        return req, "synergy_coefficients"
    return req, _break_handle(req.handle, rng)


def malformed_goal(base, rng: random.Random):
    goal = FindMaxForce.Goal(max_evaluations=6, population_size=6, seed=rng.randrange(1 << 31))
    goal.hand_orientation = copy.deepcopy(base.hand_orientation)
    goal.force_direction = copy.deepcopy(base.force_direction)
    kind = rng.randrange(4)
    if kind == 0:
        goal.max_evaluations = rng.choice([2001, 100_000, 2 ** 32 - 1])
        return goal, "max_evaluations"
    if kind == 1:
        goal.population_size = rng.choice([1, 201, 2 ** 32 - 1])
        return goal, "population_size"
    if kind == 2:
        return goal, _break_pose(goal, rng)
    return goal, _break_handle(goal.handle, rng)


def test_fuzz_requests_and_goals(h, ros, tmp_path):
    node = h.NodeProcess(tmp_path / "bags")
    try:
        client_node = ros.node("fuzz_client")
        service = client_node.create_client(EvaluateGrip, "/hand_grip/evaluate_grip")
        assert service.wait_for_service(timeout_sec=20)
        action = ActionClient(client_node, FindMaxForce, "/hand_grip/find_max_force")
        assert action.wait_for_server(timeout_sec=20)
        valid = h.reference_service_request()
        assert h.call(service, valid, 60).success            # matched, and the baseline holds
        rng = random.Random(SEED)
        wrong = []
        fields = {}
        for i in range(REQUESTS):
            request, field = malformed_request(valid, rng)
            fields[field] = fields.get(field, 0) + 1
            response = h.call(service, request, 30)
            if (response.success or not response.message.startswith(field)
                    or response.evaluation.status != GripEvaluation.STATUS_INVALID_INPUT
                    or not response.message.isprintable() or len(response.message) > 600):
                wrong.append((i, field, response.success, response.message[:200]))
        assert not wrong, f"{len(wrong)} of {REQUESTS} requests: {wrong[:5]}"
        assert len(fields) >= 10, fields                       # every kind of field was hit

        goal_base = h.reference_goal()
        goal_fields = {}
        for i in range(GOALS):
            goal, field = malformed_goal(goal_base, rng)
            goal_fields[field] = goal_fields.get(field, 0) + 1
            handle = h.wait_for(ros.run(action.send_goal_async, goal), 20)
            answer = h.wait_for(ros.run(handle.get_result_async), 30)
            if (answer.status != GoalStatus.STATUS_ABORTED or answer.result.success
                    or not answer.result.message.startswith(field)):
                wrong.append((i, field, answer.status, answer.result.message[:200]))
        assert not wrong, f"{len(wrong)} of {GOALS} goals: {wrong[:5]}"
        assert len(goal_fields) >= 6, goal_fields

        assert node.alive()
        assert h.call(service, valid, 60).success
        # a search large enough to find a grip that holds at the measurement's placements
        handle = h.wait_for(ros.run(action.send_goal_async,
                                    h.reference_goal(max_evaluations=60, population_size=10)), 20)
        answer = h.wait_for(ros.run(handle.get_result_async), 120)
        assert answer.status == GoalStatus.STATUS_SUCCEEDED, answer.result.message
    finally:
        assert node.stop() == 0, node.log()[-3000:]
    # no request wrote a line of its own into the node's log
    for line in node.log().splitlines():
        assert "forged" not in line or "refused" in line or "aborted" in line, line[:300]
    assert max(len(line) for line in node.log().splitlines()) < 1000
