"""The two hands of one ROS graph (config/launch/two_hands.yaml), for the launch file and the tests.

One source for how a right and a left hand are started: ``hand_grip_node/launch/two_hands.launch.py``
gives :meth:`Hand.parameters` to launch_ros' ``Node(namespace=..., parameters=[...])``, and the
integration test passes :meth:`Hand.ros_arguments` (the same namespace and parameters as
``--ros-args``) to ``hand-grip-node`` processes. Plain Python: no rclpy, no launch.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..core.config import load_yaml

# in a subfolder: the top-level config files decide simulation results (the atlas' config hash)
HANDS_FILE = "launch/two_hands.yaml"


@dataclass(frozen=True)
class Hand:
    name: str            # right | left
    namespace: str       # without slashes, e.g. "right"
    overrides: dict      # node parameters on top of config/hand_grip_node.yaml

    def bag_dir(self, bag_root) -> str:
        """This hand's own bag folder: ``<bag_root>/<namespace>``."""
        return str(Path(bag_root) / self.namespace)

    def parameters(self, bag_root) -> dict:
        """{parameter: value} for this hand, its bag folder included."""
        return {**self.overrides, "recording.bag_dir": self.bag_dir(bag_root)}

    def ros_arguments(self, bag_root) -> list:
        """The same namespace and parameters as ``--ros-args`` arguments (after a params file)."""
        out = ["-r", f"__ns:=/{self.namespace}"]
        for key, value in self.parameters(bag_root).items():
            out += ["-p", f"{key}:={_ros_value(value)}"]
        return out


def _ros_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return value if value else "''"
    return repr(value)


def hands(folder=None) -> list:
    """The hands of config/launch/two_hands.yaml, in file order."""
    data = load_yaml(HANDS_FILE, folder)["hands"]
    return [Hand(name, str(spec["namespace"]).strip("/"), dict(spec["parameters"]))
            for name, spec in data.items()]
