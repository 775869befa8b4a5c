"""Discovery as ROS 2 users have it (issue 12 item 6), on a host that has a network interface.

Each case runs in a fresh private network namespace (`unshare -n`) holding `lo` and a veth pair with RFC 5737
test addresses (tests/python/discovery_hosts.sh); nothing is attached to the machine's interfaces. There,
DDS implementations prefer the veth interface to loopback, which is what broke a stock peer before. A Cyclone
DDS peer (the C library in the `cyclonedds` wheel) is configured exactly as rmw_cyclonedds configures itself
for each ROS setting (rmw_node.cpp, `check_create_domain`, Jazzy; Humble's `ROS_LOCALHOST_ONLY=1` branch),
and counts /capsule/odom messages from our sim_node.

Our default stays localhost-only (a safety choice); the README's one line for ROS users is what these cases
establish: LOCALHOST (Jazzy) or ROS_LOCALHOST_ONLY=1 (Humble) on their side finds our default nodes; with the
ROS default (SUBNET) on their side, start ours with ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET.
"""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from magscan_project import binary, domain

HERE = Path(__file__).resolve().parent
SECONDS = 5.0  # how long the peer listens; the sim publishes /capsule/odom at 20 Hz (rate 2 × 10 Hz)
MIN_RECEIVED = 20  # messages: discovery within about 4 s, then a steady stream

# rmw_cyclonedds (Jazzy) for ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, no static peers; Jazzy maps the deprecated
# ROS_LOCALHOST_ONLY=1 to the same range.
JAZZY_LOCALHOST = ("<CycloneDDS><Domain><General><AllowMulticast>false</AllowMulticast></General>"
                   "<Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>"
                   "<Peers><Peer address=\"localhost\"/></Peers></Discovery></Domain></CycloneDDS>,")
# rmw_cyclonedds (Humble) for ROS_LOCALHOST_ONLY=1: loopback as the interface, multicast left to Cyclone.
HUMBLE_LOCALHOST_ONLY = "<CycloneDDS><Domain><General><Interfaces><NetworkInterface address=\"127.0.0.1\"/></Interfaces></General></Domain></CycloneDDS>,"
# rmw_cyclonedds for SUBNET without static peers (the ROS default) adds nothing: Cyclone's own defaults.
ROS_DEFAULT = ""


def received(ours: str, peer_uri: str, where: str) -> int:
    if shutil.which("unshare") is None:
        pytest.fail("unshare is needed to give each case its own network namespace", pytrace=False)
    bin_dir = str(Path(binary("sim_node")).parent)
    cmd = ["unshare", "-n", "bash", str(HERE / "discovery_hosts.sh"), bin_dir, str(domain("PY_DISCOVERY_VETH")), ours, peer_uri, where, str(SECONDS)]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=60, env={"MAGSCAN_PYTHON": sys.executable, "PATH": "/usr/sbin:/usr/bin:/sbin:/bin"})
    assert out.returncode == 0, out.stderr
    return int(out.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("peer_uri", [JAZZY_LOCALHOST, HUMBLE_LOCALHOST_ONLY], ids=["jazzy_localhost", "humble_localhost_only"])
def test_a_localhost_ros_peer_finds_our_default_nodes_on_a_host_with_a_network_interface(peer_uri):
    n = received("default", peer_uri, "same_host")
    assert n >= MIN_RECEIVED, f"{n} /capsule/odom messages in {SECONDS} s"


def test_subnet_on_both_sides_works_on_one_host_and_across_hosts():
    for where in ["same_host", "other_host"]:
        n = received("SUBNET", ROS_DEFAULT, where)
        assert n >= MIN_RECEIVED, f"{where}: {n} /capsule/odom messages in {SECONDS} s"


def test_our_default_stays_on_loopback_a_default_peer_gets_nothing_here_or_from_another_host():
    # The safety half: without an opt-in our nodes are invisible off loopback (and to a peer bound to the veth).
    for where in ["same_host", "other_host"]:
        assert received("default", ROS_DEFAULT, where) == 0, where
