"""Parameter services for an rmw_cyclonedds client (issue 12 item 2: `ros2 param` with Cyclone DDS).

rmw_cyclonedds maps a service request onto DDS differently from rmw_fastrtps: no related_sample_identity,
instead a header in front of the request (the low 8 bytes of the client's GUID and a 64-bit sequence number)
that the reply must carry back; a server that answers only Fast DDS' way makes `ros2 param` time out. Here a
Cyclone DDS peer (the C library in the `cyclonedds` wheel) speaks exactly that format to our sim_node:
list, get, describe and set, each reply matched by its header as rmw_cyclonedds matches it.
(The Fast DDS mapping is tested in nodes/common/src/node.rs with ros2-client's own client.)

Loopback only (cyclone_types points Cyclone at the localhost config); domain from magscan_ros::test_domains.
"""

import os
import subprocess
import time
from dataclasses import dataclass, field

from magscan_project import binary, domain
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


def test_ros2_param_over_rmw_cyclonedds_mapping_lists_gets_describes_and_refuses_set(tmp_path):
    domain_id = domain("PY_PARAMS_CYCLONE")
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    env.pop("ROS_AUTOMATIC_DISCOVERY_RANGE", None)
    log = open(tmp_path / "sim_node.log", "w")
    sim = subprocess.Popen([binary("sim_node"), "--ros-args", "-p", "mode:=realtime", "-p", "rate:=2.0", "-p", "steps:=100000",
                            "-p", "publish_mesh:=false", "-p", "coverage_map_period_s:=0.0"], env=env, stdout=log, stderr=subprocess.STDOUT)
    try:
        dp = DomainParticipant(domain_id)
        listed = CycloneClient(dp, "sim_node", "list_parameters", ListParametersRequest, ListParametersResponse).call(ListParametersRequest())
        assert {"rate", "seed", "mode", "steps"} <= set(listed.names), listed.names

        got = CycloneClient(dp, "sim_node", "get_parameters", GetParametersRequest, GetParametersResponse).call(GetParametersRequest(names=["rate", "mode"]))
        assert len(got.values) == 2
        assert got.values[0].type == PARAMETER_DOUBLE and got.values[0].double_value == 2.0
        assert got.values[1].string_value == "realtime"

        described = CycloneClient(dp, "sim_node", "describe_parameters", DescribeParametersRequest, DescribeParametersResponse).call(
            DescribeParametersRequest(names=["rate"]))
        assert [d.name for d in described.descriptors] == ["rate"]
        assert described.descriptors[0].type == PARAMETER_DOUBLE

        setter = CycloneClient(dp, "sim_node", "set_parameters", SetParametersRequest, SetParametersResponse)
        result = setter.call(SetParametersRequest(parameters=[Parameter(name="rate", value=ParameterValue(type=PARAMETER_DOUBLE, double_value=4.0))]))
        assert len(result.results) == 1 and not result.results[0].successful
        assert "read-only" in result.results[0].reason, result.results[0].reason
        # Refused means unchanged.
        again = CycloneClient(dp, "sim_node", "get_parameters", GetParametersRequest, GetParametersResponse).call(GetParametersRequest(names=["rate"]))
        assert again.values[0].double_value == 2.0
        assert sim.poll() is None, "sim_node ended"
    finally:
        sim.terminate()
        sim.wait(timeout=10)
