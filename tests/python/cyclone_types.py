"""ROS 2 message types as Cyclone DDS sees them, for the tests that use a real Cyclone DDS peer.

Importing this module points Cyclone at the loopback-only configuration (shared/peers/cyclone_localhost.xml, or
the repo's copy tests/python/cyclone_localhost.xml when shared/ is not beside the checkout) unless CYCLONEDDS_URI is already set, before any participant exists.
"""

import os
from dataclasses import dataclass, field
from pathlib import Path

from magscan_project import REPO
PEERS = REPO.parent / "shared" / "peers" / "cyclone_localhost.xml"
if not PEERS.exists():  # a checkout without shared/ beside it: the repo's copy of the same file
    PEERS = Path(__file__).resolve().parent / "cyclone_localhost.xml"
os.environ.setdefault("CYCLONEDDS_URI", PEERS.resolve().as_uri())

from cyclonedds.idl import IdlStruct  # noqa: E402
from cyclonedds.idl.types import array, float64, int32, uint32  # noqa: E402

# ROS 2 types as DDS sees them (rosidl's `pkg::msg::dds_::Type_` names, final structs, plain CDR).


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32 = 0
    nanosec: uint32 = 0


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0
    w: float64 = 1.0


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


@dataclass
class PoseStamped(IdlStruct, typename="geometry_msgs::msg::dds_::PoseStamped_"):
    header: Header = field(default_factory=Header)
    pose: Pose = field(default_factory=Pose)


@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


@dataclass
class PoseWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovariance_"):
    pose: Pose = field(default_factory=Pose)
    covariance: array[float64, 36] = field(default_factory=lambda: [0.0] * 36)


@dataclass
class TwistWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::TwistWithCovariance_"):
    twist: Twist = field(default_factory=Twist)
    covariance: array[float64, 36] = field(default_factory=lambda: [0.0] * 36)


@dataclass
class Odometry(IdlStruct, typename="nav_msgs::msg::dds_::Odometry_"):
    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    pose: PoseWithCovariance = field(default_factory=PoseWithCovariance)
    twist: TwistWithCovariance = field(default_factory=TwistWithCovariance)


@dataclass
class Coverage(IdlStruct, typename="magscan_msgs::msg::dds_::Coverage_"):
    header: Header = field(default_factory=Header)
    ratio: float64 = 0.0
    seen: uint32 = 0
    total: uint32 = 0
    step_gain: float64 = 0.0


@dataclass
class Clock(IdlStruct, typename="rosgraph_msgs::msg::dds_::Clock_"):
    clock: Time = field(default_factory=Time)
