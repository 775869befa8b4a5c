"""Parameter services for an rmw_cyclonedds client (issue 12 item 2: `ros2 param` with Cyclone DDS).

rmw_cyclonedds maps a service request onto DDS differently from rmw_fastrtps: no related_sample_identity,
instead a header in front of the request (the low 8 bytes of the client's GUID and a 64-bit sequence number)
that the reply must carry back; a server that answers only Fast DDS' way makes `ros2 param` time out. Here a
Cyclone DDS peer (the C library in the `cyclonedds` wheel) speaks exactly that format to our nodes, each reply
matched by its header as rmw_cyclonedds matches it: list, get, describe (doc comments, read-only, enum values),
and set, refused for read-only parameters and bad values, live for the sim's rate (paced from then on), the
policy's action mode, teleop's speed and the recorder's topic selection.
(The Fast DDS mapping is tested in nodes/common/src/node.rs with ros2-client's own client.)

Loopback only (cyclone_types points Cyclone at the localhost config); domains from magscan_ros::test_domains.
"""

import os
import subprocess
import time
from dataclasses import dataclass, field

from magscan_project import REPO, binary, domain
import cyclone_types  # noqa: F401  (loopback configuration before any participant exists)

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.idl import IdlStruct  # noqa: E402
from cyclonedds.idl.types import float64, int64, sequence, uint8, uint64  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402

SERVICE_QOS = Qos(Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100)), Policy.History.KeepLast(10), Policy.Durability.Volatile)
CLIENT_GUID_LOW = 0x0123456789ABCDEF  # the client GUID's low half as rmw_cyclonedds sends it (any value)
PARAMETER_DOUBLE = 3  # rcl_interfaces/ParameterType


# rcl_interfaces types with rmw_cyclonedds' request header (`cdds_request_header_t`: guid, seq) in front.
@dataclass
class ListParametersRequest(IdlStruct, typename="rcl_interfaces::srv::dds_::ListParameters_Request_"):
    guid: uint64 = 0
    seq: int64 = 0
    prefixes: sequence[str] = field(default_factory=list)
    depth: uint64 = 0


@dataclass
class ListParametersResponse(IdlStruct, typename="rcl_interfaces::srv::dds_::ListParameters_Response_"):
    guid: uint64 = 0
    seq: int64 = 0
    names: sequence[str] = field(default_factory=list)
    prefixes: sequence[str] = field(default_factory=list)


@dataclass
class ParameterValue(IdlStruct, typename="rcl_interfaces::msg::dds_::ParameterValue_"):
    type: uint8 = 0
    bool_value: bool = False
    integer_value: int64 = 0
    double_value: float64 = 0.0
    string_value: str = ""
    byte_array_value: sequence[uint8] = field(default_factory=list)
    bool_array_value: sequence[bool] = field(default_factory=list)
    integer_array_value: sequence[int64] = field(default_factory=list)
    double_array_value: sequence[float64] = field(default_factory=list)
    string_array_value: sequence[str] = field(default_factory=list)


@dataclass
class GetParametersRequest(IdlStruct, typename="rcl_interfaces::srv::dds_::GetParameters_Request_"):
    guid: uint64 = 0
    seq: int64 = 0
    names: sequence[str] = field(default_factory=list)


@dataclass
class GetParametersResponse(IdlStruct, typename="rcl_interfaces::srv::dds_::GetParameters_Response_"):
    guid: uint64 = 0
    seq: int64 = 0
    values: sequence[ParameterValue] = field(default_factory=list)


@dataclass
class FloatingPointRange(IdlStruct, typename="rcl_interfaces::msg::dds_::FloatingPointRange_"):
    from_value: float64 = 0.0
    to_value: float64 = 0.0
    step: float64 = 0.0


@dataclass
class IntegerRange(IdlStruct, typename="rcl_interfaces::msg::dds_::IntegerRange_"):
    from_value: int64 = 0
    to_value: int64 = 0
    step: uint64 = 0


@dataclass
class ParameterDescriptor(IdlStruct, typename="rcl_interfaces::msg::dds_::ParameterDescriptor_"):
    name: str = ""
    type: uint8 = 0
    description: str = ""
    additional_constraints: str = ""
    read_only: bool = False
    dynamic_typing: bool = False
    floating_point_range: sequence[FloatingPointRange, 1] = field(default_factory=list)
    integer_range: sequence[IntegerRange, 1] = field(default_factory=list)


@dataclass
class DescribeParametersRequest(IdlStruct, typename="rcl_interfaces::srv::dds_::DescribeParameters_Request_"):
    guid: uint64 = 0
    seq: int64 = 0
    names: sequence[str] = field(default_factory=list)


@dataclass
class DescribeParametersResponse(IdlStruct, typename="rcl_interfaces::srv::dds_::DescribeParameters_Response_"):
    guid: uint64 = 0
    seq: int64 = 0
    descriptors: sequence[ParameterDescriptor] = field(default_factory=list)


@dataclass
class Parameter(IdlStruct, typename="rcl_interfaces::msg::dds_::Parameter_"):
    name: str = ""
    value: ParameterValue = field(default_factory=ParameterValue)


@dataclass
class SetParametersResult(IdlStruct, typename="rcl_interfaces::msg::dds_::SetParametersResult_"):
    successful: bool = False
    reason: str = ""


@dataclass
class SetParametersRequest(IdlStruct, typename="rcl_interfaces::srv::dds_::SetParameters_Request_"):
    guid: uint64 = 0
    seq: int64 = 0
    parameters: sequence[Parameter] = field(default_factory=list)


@dataclass
class SetParametersResponse(IdlStruct, typename="rcl_interfaces::srv::dds_::SetParameters_Response_"):
    guid: uint64 = 0
    seq: int64 = 0
    results: sequence[SetParametersResult] = field(default_factory=list)


class CycloneClient:
    """One service client as rmw_cyclonedds makes it: a request writer and a reply reader per service."""

    def __init__(self, dp, node: str, service: str, req_type, resp_type):
        self.w = DataWriter(dp, Topic(dp, f"rq/{node}/{service}Request", req_type, qos=SERVICE_QOS), qos=SERVICE_QOS)
        self.r = DataReader(dp, Topic(dp, f"rr/{node}/{service}Reply", resp_type, qos=SERVICE_QOS), qos=SERVICE_QOS)
        self.seq = 0

    def call(self, request, timeout_s=10.0):
        """Sends `request` until the reply with its header arrives (discovery takes a moment)."""
        self.seq += 1
        request.guid, request.seq = CLIENT_GUID_LOW, self.seq
        t0 = time.monotonic()
        last_sent = -1.0
        while time.monotonic() - t0 < timeout_s:
            if time.monotonic() - last_sent > 0.5:
                self.w.write(request)
                last_sent = time.monotonic()
            for reply in self.r.take(N=10):
                if reply.guid == CLIENT_GUID_LOW and reply.seq == self.seq:
                    return reply
            time.sleep(0.02)
        raise AssertionError(f"no reply with header (guid {CLIENT_GUID_LOW:#x}, seq {self.seq}) in {timeout_s} s")


def start(name, args, domain_id, log_dir, extra=()):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    env.pop("ROS_AUTOMATIC_DISCOVERY_RANGE", None)
    log = open(log_dir / f"{name}.log", "w")
    return subprocess.Popen([binary(name), *extra, "--ros-args", *args], env=env, stdout=log, stderr=subprocess.STDOUT)


def stop(procs):
    for p in procs:
        p.terminate()
    for p in procs:
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            p.kill()


def double(v: float) -> ParameterValue:
    return ParameterValue(type=PARAMETER_DOUBLE, double_value=v)


class Params:
    """`ros2 param` against one node, as rmw_cyclonedds' clients do it."""

    def __init__(self, dp, node):
        self.list_ = CycloneClient(dp, node, "list_parameters", ListParametersRequest, ListParametersResponse)
        self.get_ = CycloneClient(dp, node, "get_parameters", GetParametersRequest, GetParametersResponse)
        self.describe_ = CycloneClient(dp, node, "describe_parameters", DescribeParametersRequest, DescribeParametersResponse)
        self.set_ = CycloneClient(dp, node, "set_parameters", SetParametersRequest, SetParametersResponse)

    def list(self):
        return self.list_.call(ListParametersRequest()).names

    def get(self, *names):
        return self.get_.call(GetParametersRequest(names=list(names))).values

    def describe(self, *names):
        return self.describe_.call(DescribeParametersRequest(names=list(names))).descriptors

    def set(self, name, value):
        r = self.set_.call(SetParametersRequest(parameters=[Parameter(name=name, value=value)])).results
        assert len(r) == 1
        return r[0]


def test_ros2_param_over_rmw_cyclonedds_mapping_lists_gets_describes_and_sets_live(tmp_path):
    domain_id = domain("PY_PARAMS_CYCLONE")
    actuator = start("magnet_actuator_node", ["-p", "mode:=realtime"], domain_id, tmp_path)
    sim = start("sim_node", ["-p", "mode:=realtime", "-p", "rate:=2.0", "-p", "steps:=100000", "-p", "publish_mesh:=false",
                             "-p", "coverage_map_period_s:=0.0"], domain_id, tmp_path)
    try:
        dp = DomainParticipant(domain_id)
        p = Params(dp, "sim_node")
        assert {"rate", "seed", "mode", "steps", "world.actuator.max_speed_mps"} <= set(p.list())

        got = p.get("rate", "mode")
        assert len(got) == 2
        assert got[0].type == PARAMETER_DOUBLE and got[0].double_value == 2.0
        assert got[1].string_value == "realtime"

        # describe: the config struct's doc comment, the type, read-only with the reason, enum values.
        rate, seed, mode = p.describe("rate", "seed", "mode")
        assert rate.name == "rate" and rate.type == PARAMETER_DOUBLE and not rate.read_only
        assert rate.description.startswith("Real-time factor"), rate.description
        assert seed.read_only and "read-only" in seed.additional_constraints and seed.description.startswith("Seed of the first episode")
        assert "one of: realtime, lockstep" in mode.additional_constraints or "one of: lockstep, realtime" in mode.additional_constraints, mode.additional_constraints

        # set: a read-only parameter is refused with the reason and stays; a bad live value is refused by the
        # node's own check; a good one is accepted, read back, and paces the sim from then on.
        r = p.set("seed", ParameterValue(type=2, integer_value=7))
        assert not r.successful and "read-only" in r.reason, r.reason
        r = p.set("rate", double(-1.0))
        assert not r.successful and "rate must be a positive real-time factor" in r.reason, r.reason
        assert p.get("rate")[0].double_value == 2.0
        assert p.set("rate", double(4.0)).successful
        assert p.get("rate")[0].double_value == 4.0
        deadline = time.monotonic() + 10
        while "rate is now 4" not in (tmp_path / "sim_node.log").read_text():
            assert time.monotonic() < deadline, (tmp_path / "sim_node.log").read_text()
            time.sleep(0.05)
        rates = sim_rate(dp, 2.0)
        assert 3.2 < rates < 4.8, f"sim seconds per wall second after set rate 4: {rates}"
        assert sim.poll() is None, "sim_node ended"
    finally:
        stop([sim, actuator])


def sim_rate(dp, seconds):
    """Sim seconds per wall second, from /capsule/odom stamps over `seconds` of wall time."""
    from cyclone_types import Odometry
    reader = DataReader(dp, Topic(dp, "rt/capsule/odom", Odometry, qos=SERVICE_QOS), qos=SERVICE_QOS)
    samples = []
    t0 = time.monotonic()
    while time.monotonic() - t0 < seconds:
        for o in reader.take(N=100):
            samples.append((time.monotonic(), o.header.stamp.sec + o.header.stamp.nanosec * 1e-9))
        time.sleep(0.01)
    assert len(samples) > 10, samples
    (w0, s0), (w1, s1) = samples[len(samples) // 10], samples[-1]
    return (s1 - s0) / (w1 - w0)


def test_a_policy_nodes_action_mode_and_teleops_speed_change_live(tmp_path):
    domain_id = domain("PY_PARAMS_CYCLONE", 1)
    keys = tmp_path / "keys.txt"
    keys.write_text("0.0 I\n600.0 k\n")  # +x held; the sim's /clock moves the script on
    procs = [
        start("magnet_actuator_node", ["-p", "mode:=realtime"], domain_id, tmp_path),
        start("sim_node", ["-p", "mode:=realtime", "-p", "steps:=100000", "-p", "publish_mesh:=false", "-p", "end_on_bounds:=false"], domain_id, tmp_path),
        start("teleop_node", [], domain_id, tmp_path, extra=["--keys", str(keys)]),
        start("policy_node", ["-p", f"policy:={REPO / 'nodes/policy/trained/ppo/policy.safetensors'}", "-p", "mode:=lockstep"], domain_id, tmp_path),
    ]
    try:
        dp = DomainParticipant(domain_id)
        policy = Params(dp, "policy_node")
        assert not policy.describe("action_mode")[0].read_only
        r = policy.set("action_mode", ParameterValue(type=4, string_value="bogus"))
        assert not r.successful and "bogus" in r.reason, r.reason
        assert policy.set("action_mode", ParameterValue(type=4, string_value="sample:3")).successful
        assert policy.get("action_mode")[0].string_value == "sample:3"
        deadline = time.monotonic() + 10
        while "from the next step on" not in (tmp_path / "policy_node.log").read_text():
            assert time.monotonic() < deadline, (tmp_path / "policy_node.log").read_text()
            time.sleep(0.05)
        assert procs[-1].poll() is None, "policy_node ended"
        stop([procs.pop()])  # its commands share /magnet/cmd_vel with teleop's

        from cyclone_types import Twist
        cmd = DataReader(dp, Topic(dp, "rt/magnet/cmd_vel", Twist, qos=SERVICE_QOS), qos=SERVICE_QOS)

        def held_speed():
            deadline = time.monotonic() + 10
            while time.monotonic() < deadline:
                got = [t.linear.x for t in cmd.take(N=100)]
                if got:
                    return got[-1]
                time.sleep(0.05)
            raise AssertionError("no /magnet/cmd_vel from teleop_node")

        teleop = Params(dp, "teleop_node")
        first = held_speed()
        assert first > 0.0
        assert not teleop.set("speed", double(-0.01)).successful
        assert teleop.set("speed", double(first / 4)).successful
        time.sleep(0.5)  # the next repeats (10 Hz) go at the new speed
        cmd.take(N=1000)
        assert abs(held_speed() - first / 4) < 1e-12
        for proc in procs:
            assert proc.poll() is None, "a node ended"
    finally:
        stop(procs)


def test_the_recorders_topic_selection_changes_live(tmp_path):
    from mcap.reader import make_reader
    domain_id = domain("PY_PARAMS_CYCLONE", 2)
    bag = tmp_path / "bag"
    procs = [
        start("recorder_node", ["-p", f"bag:={bag}", "-p", "topics:=/coverage"], domain_id, tmp_path),
        start("magnet_actuator_node", ["-p", "mode:=realtime"], domain_id, tmp_path),
        start("sim_node", ["-p", "mode:=realtime", "-p", "rate:=2.0", "-p", "steps:=100000", "-p", "publish_mesh:=false",
                           "-p", "coverage_map_period_s:=0.0"], domain_id, tmp_path),
    ]
    try:
        dp = DomainParticipant(domain_id)
        recorder = Params(dp, "recorder_node")
        assert not recorder.describe("topics")[0].read_only and recorder.describe("bag")[0].read_only
        depth = recorder.describe("depth")[0]  # an integer with its range (the node's check limits)
        assert len(depth.integer_range) == 1 and not depth.floating_point_range
        assert 1 <= depth.integer_range[0].from_value < depth.integer_range[0].to_value
        r = recorder.set("regex", ParameterValue(type=4, string_value="(unclosed"))
        assert not r.successful and "(unclosed" in r.reason, r.reason
        time.sleep(2.0)
        assert recorder.set("topics", ParameterValue(type=4, string_value="/capsule/odom")).successful
        deadline = time.monotonic() + 10
        while "topic selection changed" not in (tmp_path / "recorder_node.log").read_text():
            assert time.monotonic() < deadline, (tmp_path / "recorder_node.log").read_text()
            time.sleep(0.05)
        time.sleep(2.0)
    finally:
        stop(procs)
    times = {}
    for f in sorted(bag.glob("*.mcap")):
        with open(f, "rb") as fh:
            for _schema, channel, message in make_reader(fh).iter_messages():
                times.setdefault(channel.topic, []).append(message.log_time)
    assert set(times) == {"/coverage", "/capsule/odom"}, sorted(times)
    assert len(times["/coverage"]) > 10 and len(times["/capsule/odom"]) > 10, {k: len(v) for k, v in times.items()}
    # One selection, then the other: no /coverage recorded after the first /capsule/odom (one step of slack).
    assert max(times["/coverage"]) <= min(times["/capsule/odom"]) + 100_000_000
