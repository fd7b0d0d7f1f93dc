"""`hand-grip bag play` republishes a recorded bag to a subscriber in another process (issue 5)."""
import subprocess
import sys
import time

import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from hand_grip_msgs.msg import GripEvaluation
from hand_grip_node.ros.recorder import BagWriter, Qos

pytestmark = pytest.mark.integration


def _write_bag(path, n=10):
    with BagWriter(path) as bag:
        bag.add_topic("/robot_description", String, Qos(depth=1, transient_local=True))
        bag.add_topic("/hand_grip/evaluations", GripEvaluation, Qos(depth=100))
        t0 = time.time_ns()
        bag.write("/robot_description", String(data="<robot name='x'/>"), t0)
        for i in range(n):
            bag.write("/hand_grip/evaluations", GripEvaluation(id=i + 1, max_force=10.0 * i),
                      t0 + (i + 1) * 50_000_000)   # 50 ms apart: 0.5 s of recording
    return path


def test_bag_play_republishes(h, ros, tmp_path):
    bag = _write_bag(tmp_path / "bag")
    sub = ros.node("play_listener")
    evaluations, descriptions = [], []
    sub.create_subscription(GripEvaluation, "/hand_grip/evaluations", evaluations.append, 100)
    sub.create_subscription(String, "/robot_description", descriptions.append, QoSProfile(
        depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE))
    # --delay: wait (up to 20 s) until the subscribers above are discovered
    proc = subprocess.run([sys.executable, "-m", "hand_grip_node.app.cli", "bag", "play", str(bag),
                           "--rate", "2", "--delay", "20"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert h.wait_until(lambda: len(evaluations) == 10, 10), len(evaluations)
    assert [e.id for e in evaluations] == list(range(1, 11))
    assert descriptions and descriptions[0].data == "<robot name='x'/>"
    assert "played 11 messages" in proc.stderr
    # how closely the arrivals keep the recorded spacing is a figure of `make bench`
    # (bench_node.py), not a pass/fail bound of a test on shared cores
