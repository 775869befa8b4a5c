"""foxglove_node: the node graph live over the Foxglove WebSocket protocol (subprotocol foxglove.sdk.v1), watched
by a real WebSocket client (the `websockets` package) that knows nothing of magscan: it reads the
server's `advertise`, subscribes, and decodes the binary messageData frames with rosbags' type system
built from the advertised ros2msg schema text alone (an empty type store: no type comes from
elsewhere). DDS and the WebSocket stay on loopback (tests/run_all.sh runs this inside `unshare -n`).

Protocol (https://github.com/foxglove/ws-protocol, spec v1): text frames are JSON (`serverInfo`,
`advertise` {channels: [{id, topic, encoding, schemaName, schema, schemaEncoding}]}); the client sends
`subscribe` {subscriptions: [{id, channelId}]}; a messageData frame is binary: opcode 0x01, u32
subscription id, u64 log time (ns), then the message (here CDR with its 4-byte encapsulation header).
"""

from __future__ import annotations

import json
import os
import re
import socket
import struct
import subprocess
import time
from pathlib import Path

import pytest
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from websockets.sync.client import connect

from magscan_project import REPO, binary, domain, facts

# The subprotocol the foxglove crate (0.30) serves; it also offers "foxglove.sdk.v1.1", whose schema table
# is a different message, so the client asks for v1 only.
PROTOCOL = "foxglove.sdk.v1"
DT = facts()["control_dt_s"]
VERTICES = facts()["stomach"]["builtin_vertices"]
URL_LINE = re.compile(r"Foxglove WebSocket server on (ws://\S+)")


class Viewer:
    """A minimal Foxglove WebSocket client: what the Foxglove app does with a connection, in 60 lines."""

    def __init__(self, url: str):
        self.ws = connect(url, subprotocols=[PROTOCOL], max_size=None, open_timeout=10)
        assert self.ws.subprotocol == PROTOCOL
        self.channels: dict[str, dict] = {}  # topic -> advertised channel
        self.subscriptions: dict[int, str] = {}  # subscription id -> topic
        self.typestores: dict[str, object] = {}
        self.server_info = None

    def close(self):
        self.ws.close()

    def _on_text(self, text: str):
        op = json.loads(text)
        if op["op"] == "serverInfo":
            self.server_info = op
        elif op["op"] == "advertise":
            for ch in op["channels"]:
                self.channels[ch["topic"]] = ch

    def wait_advertised(self, topics, timeout=20.0):
        deadline = time.monotonic() + timeout
        while not all(t in self.channels for t in topics):
            left = deadline - time.monotonic()
            assert left > 0, f"not advertised within {timeout} s: {sorted(set(topics) - set(self.channels))}; got {sorted(self.channels)}"
            frame = self.ws.recv(timeout=left)
            if isinstance(frame, str):
                self._on_text(frame)

    def subscribe(self, topics):
        subs = []
        for topic in topics:
            sid = len(self.subscriptions) + 1
            self.subscriptions[sid] = topic
            subs.append({"id": sid, "channelId": self.channels[topic]["id"]})
        self.ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))

    def decode(self, topic: str, payload: bytes):
        """The message, decoded from the channel's advertised schema only."""
        ch = self.channels[topic]
        name = ch["schemaName"]
        if name not in self.typestores:
            store = get_typestore(Stores.EMPTY)
            store.register(get_types_from_msg(ch["schema"], name))
            self.typestores[name] = store
        return self.typestores[name].deserialize_cdr(payload, name)

    def messages(self, timeout: float):
        """(topic, log time ns, payload) of every messageData frame until `timeout` s pass with none."""
        while True:
            try:
                frame = self.ws.recv(timeout=timeout)
            except TimeoutError:
                return
            if isinstance(frame, str):
                self._on_text(frame)
                continue
            assert frame[0] == 0x01, f"unexpected binary opcode {frame[0]}"
            sid, log_time = struct.unpack_from("<IQ", frame, 1)
            yield self.subscriptions[sid], log_time, frame[13:]


def stamp(header) -> float:
    return header.stamp.sec + header.stamp.nanosec * 1e-9


def listening_addresses(port: int) -> set[str]:
    """The local addresses with a TCP socket listening on `port` (from /proc/net/tcp and tcp6)."""
    found = set()
    for table, width in (("/proc/net/tcp", 8), ("/proc/net/tcp6", 32)):
        if not os.path.exists(table):
            continue
        for line in Path(table).read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            addr, p = local.split(":")
            if state == "0A" and int(p, 16) == port:  # 0A = LISTEN
                raw = bytes.fromhex(addr)
                if width == 8:
                    found.add(socket.inet_ntop(socket.AF_INET, raw[::-1]))
                else:
                    words = b"".join(raw[i:i + 4][::-1] for i in range(0, 16, 4))
                    found.add(socket.inet_ntop(socket.AF_INET6, words))
    return found


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def env_for(dom: int) -> dict:
    env = dict(os.environ, ROS_DOMAIN_ID=str(dom))
    env.pop("ROS_AUTOMATIC_DISCOVERY_RANGE", None)  # our default: localhost only
    return env


def wait_for_url(log: Path, proc, timeout=30.0) -> str:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        m = URL_LINE.search(log.read_text())
        if m:
            return m.group(1)
        assert proc.poll() is None, f"foxglove_node exited ({proc.returncode}): {log.read_text()}"
        time.sleep(0.1)
    pytest.fail(f"no URL line from foxglove_node in {timeout} s: {log.read_text()}")


class Nodes:
    """Processes of one test, each logging to tmp_path/NAME.log; all ended at the end."""

    def __init__(self, tmp_path: Path, env: dict):
        self.tmp, self.env, self.procs = tmp_path, env, {}

    def start(self, name, *args):
        log = open(self.tmp / f"{name}.log", "w")
        self.procs[name] = subprocess.Popen([binary(name), *args], env=self.env, stdout=log, stderr=subprocess.STDOUT)
        return self.procs[name]

    def log(self, name) -> str:
        return (self.tmp / f"{name}.log").read_text()

    def stop(self):
        for p in self.procs.values():
            if p.poll() is None:
                p.terminate()
        for p in self.procs.values():
            p.wait(timeout=20)


def check_channels(viewer: Viewer):
    for topic, schema_name in [("/capsule/odom", "nav_msgs/msg/Odometry"), ("/coverage", "magscan_msgs/msg/Coverage"),
                               ("/coverage/map", "sensor_msgs/msg/PointCloud2"), ("/stomach/mesh", "visualization_msgs/msg/Marker"),
                               ("/tf", "tf2_msgs/msg/TFMessage")]:
        ch = viewer.channels[topic]
        assert (ch["encoding"], ch["schemaEncoding"], ch["schemaName"]) == ("cdr", "ros2msg", schema_name), ch
    # The full concatenated definition, as rosbag2 stores it: nested types follow their users.
    assert "\nMSG: geometry_msgs/PoseWithCovariance\n" in viewer.channels["/capsule/odom"]["schema"]
    assert "\nMSG: std_msgs/Header\n" in viewer.channels["/coverage"]["schema"]


def test_a_websocket_client_decodes_the_live_loop_from_the_advertised_schemas(tmp_path):
    nodes = Nodes(tmp_path, env_for(domain("PY_FOXGLOVE", 0)))
    steps = 300
    try:
        bridge = nodes.start("foxglove_node", "--ros-args", "-p", "port:=0")
        url = wait_for_url(tmp_path / "foxglove_node.log", bridge)
        port = int(url.rsplit(":", 1)[1])
        # The default bind is loopback, and only loopback.
        assert url.startswith("ws://127.0.0.1:"), url
        assert listening_addresses(port) == {"127.0.0.1"}, listening_addresses(port)

        viewer = Viewer(url)
        viewer.wait_advertised(["/capsule/odom", "/coverage", "/coverage/map", "/stomach/mesh", "/tf"])
        assert viewer.server_info is not None and viewer.server_info["name"] == "magscan"
        assert viewer.server_info["capabilities"] == [], "a viewer can only watch"
        check_channels(viewer)
        viewer.subscribe(["/capsule/odom", "/coverage", "/tf"])

        nodes.start("magnet_actuator_node", "--ros-args", "-p", "mode:=lockstep")
        nodes.start("policy_node", "--ros-args", "-p", "mode:=lockstep", "-p", "policy:=lawnmower", "-p", f"steps:={steps}")
        sim = nodes.start("sim_node", "--ros-args", "-p", "mode:=lockstep", "-p", f"steps:={steps}", "-p", "seed:=0")

        coverage, odom, tf_frames, log_times = {}, {}, set(), []
        for topic, log_time, payload in viewer.messages(timeout=15.0):
            m = viewer.decode(topic, payload)
            log_times.append(log_time)
            if topic == "/coverage":
                coverage[round(stamp(m.header) / DT)] = (m.ratio, m.seen, m.total)
            elif topic == "/capsule/odom":
                assert (m.header.frame_id, m.child_frame_id) == ("world", "capsule")
                p = m.pose.pose.position
                odom[round(stamp(m.header) / DT)] = (p.x, p.y, p.z)
            else:
                tf_frames |= {(t.header.frame_id, t.child_frame_id) for t in m.transforms}
            if sim.poll() is not None and len(coverage) > steps:
                break
        assert sim.wait(timeout=120) == 0, nodes.log("sim_node")

        # Every step's state arrived (step 0 to `steps`), decoded to plausible values.
        assert sorted(coverage) == list(range(steps + 1)), f"{len(coverage)} coverage steps"
        assert sorted(odom) == list(range(steps + 1)), f"{len(odom)} odometry steps"
        ratios = [coverage[k][0] for k in sorted(coverage)]
        assert all(0.0 <= r <= 1.0 for r in ratios)
        assert all(b >= a for a, b in zip(ratios, ratios[1:])), "seen stays seen"
        assert ratios[-1] > ratios[0] + 0.05, (ratios[0], ratios[-1])
        assert all(c[2] == VERTICES and c[1] == round(c[0] * VERTICES) for c in coverage.values())
        assert ("world", "capsule") in tf_frames, tf_frames
        assert log_times == sorted(log_times) or max(log_times) - min(log_times) < 600e9
        viewer.close()

        # A viewer that connects after the loop has ended still gets the latched topics (published
        # once, at the start): the stomach mesh and the episode's end. The capsule stayed inside it.
        late = Viewer(url)
        late.wait_advertised(["/stomach/mesh", "/episode"])
        late.subscribe(["/stomach/mesh", "/episode"])
        got = {}
        for topic, _t, payload in late.messages(timeout=10.0):
            got[topic] = late.decode(topic, payload)
            if len(got) == 2:
                break
        assert set(got) == {"/stomach/mesh", "/episode"}, sorted(got)
        assert got["/episode"].reason == "time_limit"
        mesh = got["/stomach/mesh"]
        assert mesh.type == 11 and mesh.header.frame_id == "world"  # TRIANGLE_LIST
        lo = [min(getattr(p, a) for p in mesh.points) for a in "xyz"]
        hi = [max(getattr(p, a) for p in mesh.points) for a in "xyz"]
        for k, pos in odom.items():
            assert all(lo[i] <= pos[i] <= hi[i] for i in range(3)), f"step {k}: capsule at {pos}, mesh box {lo} .. {hi}"
        late.close()
        assert nodes.procs["foxglove_node"].poll() is None
    finally:
        nodes.stop()
    # Ctrl-C / SIGTERM end it cleanly, with its counters.
    assert nodes.procs["foxglove_node"].returncode == 0, nodes.log("foxglove_node")
    assert "stopped after forwarding" in nodes.log("foxglove_node")


def test_bad_parameters_are_one_line_errors(tmp_path):
    for args, word in [(["-p", "host:=example.com"], "host"), (["-p", "port:=70000"], "port"), (["-p", "topics:=/image"], "topics")]:
        r = subprocess.run([binary("foxglove_node"), "--ros-args", *args], env=env_for(domain("PY_FOXGLOVE", 0)),
                           capture_output=True, text=True, timeout=30)
        assert r.returncode == 1, r
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("foxglove_node: error: ") and word in lines[0], r.stderr


def run_script(script: str, args: list[str], tmp_path: Path, dom: int, port: int, watch: list[str], need: int):
    """Run a launch script with --foxglove PORT; a viewer connects while it runs and decodes `watch`.
    Returns (the script's result, topic -> decoded messages)."""
    env = env_for(dom)
    env.update(MAGSCAN_NO_BUILD="1", MAGSCAN_LOG_DIR=str(tmp_path / "logs"))
    proc = subprocess.Popen(["bash", str(REPO / "launch_scripts" / script), *args, "--foxglove", str(port)], env=env,
                            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    got: dict[str, list] = {t: [] for t in watch}
    try:
        deadline = time.monotonic() + 60
        viewer = None
        while viewer is None:
            try:
                viewer = Viewer(f"ws://127.0.0.1:{port}")
            except OSError:
                assert proc.poll() is None and time.monotonic() < deadline, proc.communicate(timeout=30)
                time.sleep(0.2)
        assert listening_addresses(port) == {"127.0.0.1"}
        viewer.wait_advertised(watch)
        viewer.subscribe(watch)
        for topic, _t, payload in viewer.messages(timeout=10.0):
            got[topic].append(viewer.decode(topic, payload))
            if all(len(v) >= need for v in got.values()):
                break
        viewer.close()
        out, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.terminate()
            proc.wait(timeout=30)
    return proc.returncode, out, err, got


def test_closed_loop_sh_foxglove_serves_the_loop(tmp_path):
    port = free_port()
    rc, out, err, got = run_script("closed_loop.sh", ["--policy", "lawnmower", "--steps", "100", "--rate", "4"], tmp_path,
                                   domain("PY_FOXGLOVE", 1), port, ["/coverage", "/capsule/odom"], need=20)
    assert rc == 0, err
    assert "Foxglove" in err and f"ws://127.0.0.1:{port}" in err, err
    ratios = [m.ratio for m in got["/coverage"]]
    assert len(ratios) >= 20 and all(0 <= r <= 1 for r in ratios) and ratios[-1] >= ratios[0]


def test_manual_sh_foxglove_serves_the_manual_run(tmp_path):
    keys = tmp_path / "drive.keys"
    keys.write_text("0.5 J\n2.0 k\n")
    port = free_port()
    rc, out, err, got = run_script("manual.sh", ["--keys", str(keys), "--steps", "60", "--rate", "2"], tmp_path,
                                   domain("PY_FOXGLOVE", 2), port, ["/coverage", "/magnet/pose"], need=10)
    assert rc == 0, err
    assert f"ws://127.0.0.1:{port}" in err, err
    assert len(got["/magnet/pose"]) >= 10 and all(m.header.frame_id == "world" for m in got["/magnet/pose"])
