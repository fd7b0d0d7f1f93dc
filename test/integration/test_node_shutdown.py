"""SIGINT/SIGTERM while a goal runs (issue 12): the goal ends ABORTED saying the node is shutting
down, the client gets that result, the bag is closed as finished and the node exits 0."""
import signal

import pytest
from action_msgs.msg import GoalStatus
from rclpy.action import ActionClient

from hand_grip_msgs.action import FindMaxForce
from hand_grip_msgs.msg import GripEvaluation
from hand_grip_node.ros.recorder import read_bag

pytestmark = pytest.mark.integration


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_signal_during_goal_aborts_it_and_exits_cleanly(h, ros, tmp_path, sig):
    node = h.NodeProcess(tmp_path / "bags")
    try:
        client_node = ros.node(f"shutdown_client_{sig.name}")
        seen = []
        client_node.create_subscription(GripEvaluation, "/hand_grip/evaluations",
                                        lambda m: seen.append(m.id), 1000)
        action = ActionClient(client_node, FindMaxForce, "/hand_grip/find_max_force")
        assert action.wait_for_server(timeout_sec=20)
        handle = h.wait_for(ros.run(action.send_goal_async,
                                    h.reference_goal(max_evaluations=2000, population_size=6)), 20)
        assert handle.accepted
        result_future = ros.run(handle.get_result_async)
        assert h.wait_until(lambda: len(seen) >= 6, 60)
        node.proc.send_signal(sig)
        answer = h.wait_for(result_future, 30)
        code = node.proc.wait(30)
    finally:
        node.stop()
    assert answer.status == GoalStatus.STATUS_ABORTED, answer.result.message
    assert not answer.result.success
    assert answer.result.message.startswith(f"shutting down: the node received {sig.name}")
    assert 0 < answer.result.evaluations < 2000
    assert code == 0, node.log()[-3000:]
    log = node.log()
    for bad in ("Traceback", "InvalidHandle", "Failed to send result"):
        assert bad not in log, log[-3000:]
    bags = sorted((tmp_path / "bags").glob("goal_*"))
    assert len(bags) == 1 and str(bags[0]) == answer.result.bag_path
    contents = read_bag(bags[0])
    assert contents.finished and not contents.error
    outcome = contents.decoded("/hand_grip/find_max_force/outcome")
    assert len(outcome) == 1 and outcome[0].message == answer.result.message
    assert outcome[0].error_code == answer.result.error_code == outcome[0].ERROR_SHUTTING_DOWN
    assert len(contents.of("/hand_grip/evaluations")) == answer.result.evaluations
