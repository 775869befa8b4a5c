"""Interop with a real DDS peer: Cyclone DDS (the `cyclonedds` wheel bundles the C library) subscribes
to /capsule/odom, /coverage and /magnet/pose from our sim_node + magnet_actuator_node and publishes
/magnet/cmd_vel that moves our actuator. Values are asserted, not just arrival. Both start orders.

Loopback only: our nodes default to 127.0.0.1; Cyclone gets CYCLONEDDS_URI = shared/peers/cyclone_localhost.xml.
Binaries and constants: magscan_project (binary() and `magscan facts --json`).
"""


import math
import os
import subprocess
import time
from pathlib import Path

import pytest

from magscan_project import binary, domain, facts
from cyclone_types import Coverage, Header, Odometry, PoseStamped, Twist, Vector3

from cyclonedds.core import Qos, Policy  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402


MAX_SPEED = facts()["actuator"]["max_speed_mps"]  # m/s, the default actuator's top speed
WORKSPACE_MAX_X = facts()["actuator"]["workspace_max_m"][0]  # m, where the actuator stops
DT_NS = round(facts()["control_dt_s"] * 1e9)  # the control step, ns
STOMACH_VERTICES = facts()["stomach"]["builtin_vertices"]
RELIABLE = Qos(Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100)), Policy.History.KeepLast(10), Policy.Durability.Volatile)


def start_ours(domain_id, log_dir):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    env.pop("ROS_AUTOMATIC_DISCOVERY_RANGE", None)  # our default: localhost only
    procs = []
    for name, args in [
        ("magnet_actuator_node", ["-p", "mode:=realtime"]),
        ("sim_node", ["-p", "mode:=realtime", "-p", "rate:=2.0", "-p", "steps:=400", "-p", "publish_mesh:=false", "-p", "coverage_map_period_s:=0.0",
                      # The peer drives the magnet straight out of the env's bounds (0.15 m): keep the episode going.
                      "-p", "end_on_bounds:=false"]),
    ]:
        out = open(log_dir / f"{name}.log", "w")
        procs.append(subprocess.Popen([binary(name), "--ros-args", *args], env=env, stdout=out, stderr=subprocess.STDOUT))
    return procs


def run_peer(domain_id, seconds):
    dp = DomainParticipant(domain_id)
    odom_r = DataReader(dp, Topic(dp, "rt/capsule/odom", Odometry, qos=RELIABLE), qos=RELIABLE)
    cov_r = DataReader(dp, Topic(dp, "rt/coverage", Coverage, qos=RELIABLE), qos=RELIABLE)
    pose_r = DataReader(dp, Topic(dp, "rt/magnet/pose", PoseStamped, qos=RELIABLE), qos=RELIABLE)
    cmd_w = DataWriter(dp, Topic(dp, "rt/magnet/cmd_vel", Twist, qos=RELIABLE), qos=RELIABLE)
    got = {"odom": [], "cov": [], "pose": []}
    t0 = time.monotonic()
    while time.monotonic() - t0 < seconds:
        # +x at the speed limit and a bit more: the actuator must clamp it.
        cmd_w.write(Twist(linear=Vector3(x=2 * MAX_SPEED, y=0.0, z=0.0)))
        got["odom"] += odom_r.take(N=100)
        got["cov"] += cov_r.take(N=100)
        got["pose"] += pose_r.take(N=100)
        time.sleep(0.02)
    return got


def stamp(h: Header) -> float:
    return h.stamp.sec + h.stamp.nanosec * 1e-9


def check(got: dict) -> None:
    odom, cov, pose = got["odom"], got["cov"], got["pose"]
    assert len(odom) >= 20 and len(cov) >= 20 and len(pose) >= 20, {k: len(v) for k, v in got.items()}
    for o in odom:
        assert o.header.frame_id == "world" and o.child_frame_id == "capsule"
        q = o.pose.pose.orientation
        assert abs(math.sqrt(q.x**2 + q.y**2 + q.z**2 + q.w**2) - 1.0) < 1e-6
        p = o.pose.pose.position
        assert all(math.isfinite(v) and abs(v) < 0.2 for v in (p.x, p.y, p.z))
        # Control-step stamps: multiples of the control step.
        assert o.header.stamp.nanosec % DT_NS == 0
    ts = [stamp(o.header) for o in odom]
    assert ts == sorted(ts)
    for c in cov:
        assert c.total == STOMACH_VERTICES  # the built-in stomach's vertex count
        assert c.ratio == c.seen / c.total
        assert 0.0 < c.ratio <= 1.0
    ratios = [c.ratio for c in cov]
    assert ratios == sorted(ratios), "coverage never decreases within an episode"
    # Our Twist moved the actuator: +x at the clamped speed once accelerated (0.5 m/s^2: 10 mm to reach
    # 0.1 m/s), until the workspace edge (0.2 m) stops it.
    xs = [(stamp(p.header), p.pose.position.x) for p in pose]
    cruise = [(t, x) for t, x in xs if xs[0][1] + 0.02 < x < WORKSPACE_MAX_X - 0.01]
    x_b = xs[-1][1]
    if len(cruise) >= 2:
        (t_a, x_a), (t_c, x_c) = cruise[0], cruise[-1]
        v = (x_c - x_a) / (t_c - t_a)
        assert abs(v - MAX_SPEED) < 1e-6, f"magnet x velocity {v} m/s"
    else:
        assert x_b >= WORKSPACE_MAX_X - 1e-12, "no cruise samples, so the magnet must be at the workspace edge"
    assert x_b > xs[0][1]


@pytest.mark.parametrize("peer_first", [False, True], ids=["ours_first", "cyclone_first"])
def test_cyclone_peer_reads_our_sim_and_drives_our_actuator(tmp_path, peer_first):
    dom = domain("PY_INTEROP_CYCLONE", 1 if peer_first else 0)
    procs = []
    try:
        if peer_first:
            import threading

            result = {}
            t = threading.Thread(target=lambda: result.update(run_peer(dom, 12.0)))
            t.start()
            time.sleep(1.0)
            procs = start_ours(dom, tmp_path)
            t.join()
            got = result
        else:
            procs = start_ours(dom, tmp_path)
            time.sleep(1.0)
            got = run_peer(dom, 12.0)
        for p in procs:
            assert p.poll() is None, f"{p.args[0]} died: {(tmp_path / (Path(p.args[0]).name + '.log')).read_text()}"
        check(got)
    finally:
        for p in procs:
            p.terminate()
        for p in procs:
            p.wait(timeout=10)
