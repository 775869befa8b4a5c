"""Our nodes' ROS graph information (`ros_discovery_info`, rmw_dds_common/ParticipantEntitiesInfo) as a real
Cyclone DDS peer reads it: Jazzy's layout, 16-byte GIDs (issue 12, item 5).

This is the documented limitation: ros2-client's `jazzy` feature fixes the GID size at build time, so
Humble's graph tools (24-byte GIDs) cannot parse it and `ros2 node list` on Humble does not list our nodes;
topics, messages and QoS work with Humble peers all the same. A node started with ROS_DISTRO=humble says so
in one warning line. DDS stays on loopback (CYCLONEDDS_URI from cyclone_types; run_all.sh's private namespace).
"""

import os
import subprocess
import time
from dataclasses import dataclass

from cyclone_types import REPO  # sets CYCLONEDDS_URI first
from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import array, sequence, uint8
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

from magscan_project import binary, domain

JAZZY_GID_BYTES = 16  # rmw_dds_common/msg/Gid.msg in Jazzy: uint8[16] data (Humble: uint8[24])


@dataclass
class Gid(IdlStruct, typename="rmw_dds_common::msg::dds_::Gid_"):
    data: array[uint8, JAZZY_GID_BYTES]


@dataclass
class NodeEntitiesInfo(IdlStruct, typename="rmw_dds_common::msg::dds_::NodeEntitiesInfo_"):
    node_namespace: str
    node_name: str
    reader_gid_seq: sequence[Gid]
    writer_gid_seq: sequence[Gid]


@dataclass
class ParticipantEntitiesInfo(IdlStruct, typename="rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_"):
    gid: Gid
    node_entities_info_seq: sequence[NodeEntitiesInfo]


def read_graph(domain: int, seconds: float) -> list:
    dp = DomainParticipant(domain)
    # rmw's graph QoS: reliable, transient local, keep last 1.
    qos = Qos(Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100)), Policy.Durability.TransientLocal, Policy.History.KeepLast(1))
    reader = DataReader(dp, Topic(dp, "ros_discovery_info", ParticipantEntitiesInfo, qos=qos), qos=qos)
    got, t0 = [], time.monotonic()
    while time.monotonic() - t0 < seconds and not any(n.node_name == "magnet_actuator_node" for s in got for n in s.node_entities_info_seq):
        got += reader.take(N=50)
        time.sleep(0.05)
    return got


def test_graph_information_is_jazzys_16_byte_gid_layout_and_humble_is_warned(tmp_path):
    dom = domain("PY_GRAPH_GIDS")
    env = dict(os.environ, ROS_DOMAIN_ID=str(dom), ROS_DISTRO="humble")
    env.pop("ROS_AUTOMATIC_DISCOVERY_RANGE", None)
    log = tmp_path / "actuator.log"
    proc = subprocess.Popen([binary("magnet_actuator_node"), "--ros-args", "-p", "mode:=realtime"], env=env, stdout=open(log, "w"), stderr=subprocess.STDOUT)
    try:
        samples = read_graph(dom, 20.0)
    finally:
        proc.terminate()
        proc.wait(timeout=10)
    ours = [(s, n) for s in samples for n in s.node_entities_info_seq if n.node_name == "magnet_actuator_node"]
    assert ours, f"no graph information of our node decoded with Jazzy's layout: {samples}"
    sample, node = ours[-1]
    assert node.node_namespace == "/"
    assert len(node.writer_gid_seq) >= 3 and len(node.reader_gid_seq) >= 3, node  # /magnet/pose, /tf, rosout...
    for gid in [sample.gid, *node.writer_gid_seq, *node.reader_gid_seq]:
        assert len(gid.data) == JAZZY_GID_BYTES and any(gid.data), gid
    text = log.read_text()
    assert "ROS_DISTRO=humble" in text and "24-byte" in text, text
