"""The Fast DDS profile every hand-grip process applies (config/fastdds_profile.xml, NODE.md
"Discovery") keeps the ROS discovery settings: with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST a
client session opens no multicast discovery port, with SUBNET it does (so the check can fail),
and the domain decides the ports (RTPS port mapping: 7400 + 250 * domain, unicast + 10)."""
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.integration

HOLD = """
import os, sys, time
from hand_grip_node.app.client import RosSession
session = RosSession("discovery_probe")
print(os.environ.get("FASTRTPS_DEFAULT_PROFILES_FILE", ""), flush=True)
sys.stdin.readline()
session.close()
"""


def _udp_ports(pid: int) -> set:
    """Local UDP ports of process ``pid``'s sockets (/proc/net/udp: hex port after ':', the
    socket inode in column 10; the process' fds link to socket:[inode]), so another process on
    the machine using the same domain cannot change the answer."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[len("socket:["):-1])
    ports = set()
    for line in Path("/proc/net/udp").read_text().splitlines()[1:]:
        columns = line.split()
        if columns[9] in inodes:
            ports.add(int(columns[1].split(":")[1], 16))
    return ports


def _ports_of_a_session(domain: int, discovery_range: str):
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": discovery_range}
    env.pop("FASTRTPS_DEFAULT_PROFILES_FILE", None)
    env.pop("FASTDDS_DEFAULT_PROFILES_FILE", None)
    proc = subprocess.Popen([sys.executable, "-c", HOLD], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True, env=env)
    try:
        profile = proc.stdout.readline().strip()
        time.sleep(0.2)
        return profile, _udp_ports(proc.pid)
    finally:
        proc.communicate("\n", timeout=20)


@pytest.mark.skipif(not Path("/proc/net/udp").exists(), reason="needs Linux /proc/net/udp")
def test_the_profile_keeps_the_domain_and_the_discovery_range():
    from hand_grip_node.core.config import resolve_config_dir
    domain = int(os.environ["ROS_DOMAIN_ID"])     # conftest's random domain, 1..101
    multicast, unicast = 7400 + 250 * domain, 7410 + 250 * domain
    profile, ports = _ports_of_a_session(domain, "LOCALHOST")
    assert profile == str(resolve_config_dir() / "fastdds_profile.xml")
    assert multicast not in ports
    assert any(unicast <= p < unicast + 250 - 10 for p in ports)      # this domain's unicast
    _, ports = _ports_of_a_session(domain, "SUBNET")
    assert multicast in ports
