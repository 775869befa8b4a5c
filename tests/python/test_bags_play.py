"""`magscan play BAG --rate F` against a real DDS subscriber: a Cyclone DDS peer (the `cyclonedds` wheel;
loopback only, CYCLONEDDS_URI = shared/peers/cyclone_localhost.xml) receives what `magscan play`
republishes from a small bag recorded here in real time (sim_node + actuator + teleop_node + recorder_node)
and checks every reliable message's values against the bag, and the arrival times against the recorded
log times / rate.
"""


import os
import statistics
import subprocess
import threading
import time
from pathlib import Path

import pytest
from rosbags.highlevel import AnyReader

from magscan_project import binary, domain
from test_bags_manual import run_manual, stamp

from cyclone_types import Clock, Coverage, PoseStamped, Time  # sets CYCLONEDDS_URI (loopback) first

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402

RATE = 2.0
DOMAIN_RECORD, DOMAIN_PLAY = domain("PY_BAGS_PLAY", 0), domain("PY_BAGS_PLAY", 1)


RELIABLE = Qos(Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100)), Policy.History.KeepLast(1000), Policy.Durability.Volatile)
BEST_EFFORT = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(1000), Policy.Durability.Volatile)


def sim_s(t: Time) -> float:
    return t.sec + t.nanosec * 1e-9


@pytest.fixture(scope="module")
def recorded(tmp_path_factory) -> Path:
    """3.5 s of a manual run recorded in real time: the magnet strafes +y, then -x, then stops."""
    return run_manual(tmp_path_factory.mktemp("play"), "1.47 J\n2.17 <\n2.87 k\n", steps=35, rate=1.0, domain=DOMAIN_RECORD)


def bag_messages(bag: Path) -> dict[str, list]:
    """topic -> [(log time s, message)] for the topics the peer checks."""
    out: dict[str, list] = {"/coverage": [], "/magnet/pose": [], "/clock": []}
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic in out]
        for conn, t, raw in reader.messages(connections=conns):
            out[conn.topic].append((t * 1e-9, reader.deserialize(raw, conn.msgtype)))
    return out


def listen(stop: threading.Event, got: dict) -> None:
    try:
        _listen(stop, got)
    except BaseException as e:  # reported by the test
        got["error"] = repr(e)
        got["ready"] = True


def _listen(stop: threading.Event, got: dict) -> None:
    dp = DomainParticipant(DOMAIN_PLAY)
    readers = {
        "/coverage": (Coverage, DataReader(dp, Topic(dp, "rt/coverage", Coverage, qos=RELIABLE), qos=RELIABLE)),
        "/magnet/pose": (PoseStamped, DataReader(dp, Topic(dp, "rt/magnet/pose", PoseStamped, qos=RELIABLE), qos=RELIABLE)),
        "/clock": (Clock, DataReader(dp, Topic(dp, "rt/clock", Clock, qos=BEST_EFFORT), qos=BEST_EFFORT)),
    }
    got["ready"] = True
    while not stop.is_set():
        for topic, (cls, r) in readers.items():
            for s in r.take(N=100):
                if isinstance(s, cls):  # not the InvalidSample that tells the writer has gone
                    got[topic].append((time.monotonic(), s))
        time.sleep(0.001)


def test_play_republishes_the_bag_at_its_timing_to_a_cyclone_subscriber(recorded, tmp_path):
    bag = bag_messages(recorded)
    assert len(bag["/coverage"]) >= 30 and len(bag["/magnet/pose"]) >= 30 and len(bag["/clock"]) >= 200, {k: len(v) for k, v in bag.items()}

    got: dict = {"/coverage": [], "/magnet/pose": [], "/clock": []}
    stop = threading.Event()
    peer = threading.Thread(target=listen, args=(stop, got), daemon=True)
    peer.start()
    deadline = time.monotonic() + 30
    while not got.get("ready") and time.monotonic() < deadline:
        time.sleep(0.01)
    assert got.get("ready") and "error" not in got, got.get("error", "the Cyclone peer did not start")
    env = dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN_PLAY))
    env.pop("ROS_AUTOMATIC_DISCOVERY_RANGE", None)
    res = subprocess.run([binary("magscan"), "play", str(recorded), "--rate", str(RATE), "--delay", "1.5"],
                         env=env, capture_output=True, text=True, timeout=60)
    time.sleep(0.3)
    stop.set()
    peer.join(timeout=5)
    assert "error" not in got, got["error"]
    assert res.returncode == 0, res.stderr
    assert "played" in res.stderr

    # Reliable topics: every message, in order, with the recorded values.
    for topic in ("/coverage", "/magnet/pose"):
        sent = [m for _t, m in bag[topic]]
        recv = [m for _t, m in got[topic]]
        assert len(recv) == len(sent), f"{topic}: received {len(recv)} of {len(sent)}: {[stamp(m.header) for m in recv]} vs {[stamp(m.header) for m in sent]}"
        for a, b in zip(sent, recv):
            assert (a.header.stamp.sec, a.header.stamp.nanosec, a.header.frame_id) == (b.header.stamp.sec, b.header.stamp.nanosec, b.header.frame_id)
            if topic == "/coverage":
                assert (a.ratio, a.seen, a.total, a.step_gain) == (b.ratio, b.seen, b.total, b.step_gain)
            else:
                pa, pb = a.pose.position, b.pose.position
                assert (pa.x, pa.y, pa.z) == (pb.x, pb.y, pb.z)
    # The replayed run moved the magnet as recorded: +y, then -x.
    poses = [m.pose.position for _t, m in got["/magnet/pose"]]
    assert poses[-1].y - poses[0].y > 0.05 and poses[-1].x - poses[0].x < -0.05
    # Best effort /clock: what arrives is the recorded sequence (most of it, on loopback).
    clocks = [sim_s(m.clock) for _t, m in got["/clock"]]
    recorded_clocks = [sim_s(m.clock) for _t, m in bag["/clock"]]
    assert len(clocks) >= 0.9 * len(recorded_clocks)
    assert set(clocks) <= set(recorded_clocks) and clocks == sorted(clocks)

    # Timing: arrival = recorded log time / RATE + a constant offset (median of the differences).
    clock_log = {sim_s(m.clock): t for t, m in bag["/clock"]}
    for topic in ("/coverage", "/magnet/pose", "/clock"):
        if topic == "/clock":  # best effort: matched by value
            pairs = [(arrival, clock_log[sim_s(m.clock)]) for arrival, m in got[topic]]
        else:  # reliable: all of them, in order
            pairs = [(arrival, t) for (arrival, _m), (t, _b) in zip(got[topic], bag[topic])]
        offset = statistics.median(a - log / RATE for a, log in pairs)
        errors = sorted(abs(a - log / RATE - offset) for a, log in pairs)
        assert errors[len(errors) // 2] < 0.010, f"{topic}: median timing error {errors[len(errors) // 2] * 1e3:.1f} ms"
        assert errors[int(0.95 * (len(errors) - 1))] < 0.050, f"{topic}: p95 timing error {errors[int(0.95 * (len(errors) - 1))] * 1e3:.1f} ms"
        span_bag = (pairs[-1][1] - pairs[0][1]) / RATE
        span_got = pairs[-1][0] - pairs[0][0]
        print(f"{topic}: {len(pairs)} messages, timing error median {errors[len(errors) // 2] * 1e3:.2f} ms, "
              f"max {errors[-1] * 1e3:.2f} ms; replay span {span_got:.3f} s for {span_bag:.3f} s expected")
        assert abs(span_got - span_bag) < 0.05, f"{topic}: replay took {span_got:.3f} s for {span_bag:.3f} s of bag / {RATE}"
