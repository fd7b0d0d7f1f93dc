"""SIGKILL mid-goal: every evaluation older than 1 s before the kill is in the bag (issue 5);
``hand-grip bag recover`` then makes it a bag rosbags opens, nothing lost (issue 12)."""
import signal
import time

import pytest
from rclpy.action import ActionClient

from hand_grip_msgs.action import FindMaxForce
from hand_grip_msgs.msg import GripEvaluation
from hand_grip_node.ros.bag import info
from hand_grip_node.ros.recorder import read_bag
from hand_grip_node.ros.recover import recover

pytestmark = pytest.mark.integration


def test_sigkill_mid_goal_then_read_back(h, ros, tmp_path):
    node = h.NodeProcess(tmp_path / "bags")
    try:
        client_node = ros.node("sigkill_client")
        seen = []  # (receive time, id) of every published evaluation
        client_node.create_subscription(GripEvaluation, "/hand_grip/evaluations",
                                        lambda m: seen.append((time.monotonic(), m.id)), 1000)
        action = ActionClient(client_node, FindMaxForce, "/hand_grip/find_max_force")
        assert action.wait_for_server(timeout_sec=20)
        assert h.wait_until(lambda: client_node.count_publishers("/hand_grip/evaluations") >= 1, 20)
        handle = h.wait_for(ros.run(action.send_goal_async,
                                    h.reference_goal(max_evaluations=2000, population_size=6)), 20)
        assert handle.accepted
        assert h.wait_until(lambda: len(seen) >= 12, 60)
        time.sleep(1.5)
        t_kill = time.monotonic()
        node.proc.send_signal(signal.SIGKILL)
        node.proc.wait(10)
    finally:
        node.stop()
    old = [i for t, i in seen if t < t_kill - 1.0]
    assert old, "no evaluation older than 1 s before the kill"
    bags = sorted((tmp_path / "bags").glob("goal_*"))
    assert len(bags) == 1
    contents = read_bag(bags[0])
    assert not contents.finished           # no footer: the writer never closed
    recorded = [e.id for e in contents.decoded("/hand_grip/evaluations")]
    missing = sorted(set(old) - set(recorded))
    assert not missing, f"{len(missing)} evaluations older than 1 s lost: {missing[:10]}"
    assert recorded == sorted(recorded)
    summary = info(bags[0])                # the CLI's reader copes with the unfinished file
    assert summary["finished"] is False and summary["evaluations"] == len(recorded)
    assert "unfinished" in summary["note"]
    assert f"hand-grip bag recover {bags[0]}" in summary["note"]

    assert recover(bags[0])["messages"] == len(contents.messages)
    counts = h.rosbags_counts(bags[0])     # seeking reader: needs summary and footer
    assert counts["/hand_grip/evaluations"] == len(recorded)
    assert sum(counts.values()) == len(contents.messages)
    assert info(bags[0])["finished"] is True
