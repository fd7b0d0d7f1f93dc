"""``hand-grip bag recover`` (issue 12): a torn bag rewritten whole; rosbags then opens it."""
import shutil

import pytest
import yaml
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from hand_grip_msgs.msg import GripEvaluation
from hand_grip_node.ros.bag import info
from hand_grip_node.app.cli import main as cli_main
from hand_grip_node.ros.recorder import BagWriter, Qos, find_mcap, read_bag
from hand_grip_node.ros.recover import recover

TOPIC = "/hand_grip/evaluations"


def _torn_bag(tmp_path):
    """A bag as a SIGKILL leaves it: two flushed chunks, the file cut inside a third."""
    bag = BagWriter(tmp_path / "live", flush_period=0)
    bag.add_topic(TOPIC, GripEvaluation, Qos(depth=100))
    for i in range(1, 11):
        bag.write(TOPIC, GripEvaluation(id=i, finger_angles=[0.1] * 16), 1_000 + i)
        if i in (4, 8):
            bag.flush()
    size = find_mcap(tmp_path / "live").stat().st_size
    bag.flush()
    torn = tmp_path / "torn"
    shutil.copytree(tmp_path / "live", torn)
    bag.close()
    mcap = find_mcap(torn)
    mcap.write_bytes(mcap.read_bytes()[: size + 20])
    return torn


def _rosbags_ids(path):
    with AnyReader([path]) as reader:
        return [reader.deserialize(raw, conn.msgtype).id
                for conn, _, raw in reader.messages(connections=reader.connections)]


def test_recover_keeps_what_a_linear_scan_reads(tmp_path):
    torn = _torn_bag(tmp_path)
    before = read_bag(torn)
    assert not before.finished and before.error
    linear = [e.id for e in before.decoded(TOPIC)]
    assert linear == list(range(1, 9))
    with pytest.raises(Exception):
        _rosbags_ids(torn)                    # "File end magic is invalid" or similar
    note = info(torn)["note"]
    assert "unfinished" in note and f"hand-grip bag recover {torn}" in note

    summary = recover(torn)
    assert summary["recovered"] and summary["messages"] == len(linear)
    after = read_bag(torn)
    assert after.finished and not after.error
    assert [e.id for e in after.decoded(TOPIC)] == linear
    assert _rosbags_ids(torn) == linear
    with open(find_mcap(torn), "rb") as f:     # mcap's seeking reader: summary and footer
        reader = make_reader(f)
        assert reader.get_summary().statistics.message_count == len(linear)
        assert sum(1 for _ in reader.iter_messages()) == len(linear)
    meta = yaml.safe_load((torn / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["message_count"] == len(linear) and meta["custom_data"] is None
    assert meta["topics_with_message_count"][0]["message_count"] == len(linear)
    assert "note" not in info(torn)
    assert recover(torn)["recovered"] is False  # a finished bag stays as it is


def test_cli_recover(tmp_path, capsys):
    torn = _torn_bag(tmp_path)
    assert cli_main(["bag", "recover", str(torn)]) == 0
    assert yaml.safe_load(capsys.readouterr().out)["messages"] == 8
