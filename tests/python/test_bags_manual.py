"""The manual run: teleop_node replaying a key script drives the magnet over DDS (sim_node in real time,
magnet_actuator_node, recorder_node; loopback only), and the shipped manual bag is a sweep of the
whole stomach made with the shipped key script.

Regression: the first shipped manual bag covered 4 % of the stomach because teleop_node started at
0.01 m/s, a tenth of the magnet's top speed, so the key script's 1.2 s strokes moved the magnet 12 mm.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from rosbags.highlevel import AnyReader

from magscan_project import REPO, binary, domain, facts

TOP_SPEED = facts()["actuator"]["max_speed_mps"]  # m/s, the default actuator's
DT = facts()["control_dt_s"]  # s, control step
FOOTPRINT = tuple(facts()["stomach"]["builtin_size_m"][:2])  # m, the built-in stomach's x and y extent


def stamp(h) -> float:
    return h.stamp.sec + h.stamp.nanosec * 1e-9


def magnet_track(bag: Path) -> dict[int, tuple[float, float]]:
    """Control step -> magnet (x, y), m, from /magnet/pose."""
    track = {}
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic == "/magnet/pose"]
        for conn, _t, raw in reader.messages(connections=conns):
            m = reader.deserialize(raw, conn.msgtype)
            track[round(stamp(m.header) / DT)] = (m.pose.position.x, m.pose.position.y)
    return track


def run_manual(tmp_path: Path, keys: str, steps: int, rate: float, domain: int) -> Path:
    """sim_node (real time x rate) + actuator + teleop_node --keys, recorded; returns the bag."""
    script = tmp_path / "session.keys"
    script.write_text(keys)
    bag = tmp_path / "manual"
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    env.pop("ROS_AUTOMATIC_DISCOVERY_RANGE", None)  # our default: localhost only
    logs = {}

    def start(name, *args):
        logs[name] = open(tmp_path / f"{name}.log", "w")
        return subprocess.Popen([binary(name), *args], env=env, stdout=logs[name], stderr=subprocess.STDOUT)

    recorder = start("recorder_node", "--ros-args", "-p", f"bag:={bag}")
    procs = [recorder]
    try:
        time.sleep(1.0)
        procs.append(start("magnet_actuator_node", "--ros-args", "-p", "mode:=realtime"))
        sim = start("sim_node", "--ros-args", "-p", "mode:=realtime", "-p", f"rate:={rate}", "-p", f"steps:={steps}",
                    "-p", "seed:=4242", "-p", "publish_mesh:=false", "-p", "coverage_map_period_s:=0.0")
        procs.append(sim)
        procs.append(start("teleop_node", "--keys", str(script)))
        assert sim.wait(timeout=60 + steps * DT / rate) == 0, (tmp_path / "sim_node.log").read_text()
        time.sleep(0.5)
        recorder.send_signal(signal.SIGINT)
        assert recorder.wait(timeout=20) == 0, (tmp_path / "recorder_node.log").read_text()
    finally:
        for p in procs:
            if p.poll() is None:
                p.terminate()
        for p in procs:
            p.wait(timeout=10)
    return bag


def test_regression_a_held_key_moves_the_magnet_at_its_top_speed(tmp_path):
    # J (+y) held for 15 control steps, then k. Key times 30 ms before a step starts, as the
    # shipped script's, so each lands in a known step (under heavy load one may land a step late).
    # The actuator ramps up and down at 0.5 m/s^2 (5 mm in the first step, 5 mm in the step after
    # k): the displacement is 15 steps at top speed, 150 mm (15 mm at the old 0.01 m/s).
    bag = run_manual(tmp_path, "# held key\n2.47 J\n3.97 k\n", steps=60, rate=2.0, domain=domain("PY_BAGS_MANUAL"))
    track = magnet_track(bag)
    ks = sorted(track)
    assert ks[0] == 0 and len(ks) >= 55, f"{len(ks)} poses"
    y = [track[k][1] for k in ks]
    x = [track[k][0] for k in ks]
    moved = y[-1] - y[0]
    assert abs(moved - 15 * DT * TOP_SPEED) < DT * TOP_SPEED + 1e-9, f"magnet moved {moved * 1e3:.1f} mm"
    steps = [(b - a) / DT for a, b in zip(y, y[1:])]
    assert max(steps) == pytest.approx(TOP_SPEED, abs=1e-9)
    assert sum(1 for v in steps if abs(v - TOP_SPEED) < 1e-9) >= 13  # 14, and two half-speed ramp steps
    assert max(x) - min(x) < 1e-9  # a pure +y strafe
    assert track[ks[-1]] == track[ks[-5]]  # stopped after k


def test_shipped_manual_bag_sweeps_the_whole_stomach():
    track = magnet_track(REPO / "bags" / "manual_person")
    xs = [p[0] for p in track.values()]
    ys = [p[1] for p in track.values()]
    # The magnet's excursion spans the stomach's footprint (the 4 % bag's spanned 16 x 13 mm).
    assert max(xs) - min(xs) > FOOTPRINT[0] and max(ys) - min(ys) > FOOTPRINT[1], (max(xs) - min(xs), max(ys) - min(ys))
    path = [track[k] for k in sorted(track)]
    speeds = [((b[0] - a[0]) ** 2 + (b[1] - a[1]) ** 2) ** 0.5 / DT for a, b in zip(path, path[1:])]
    assert max(speeds) == pytest.approx(TOP_SPEED, abs=1e-6)


def test_shipped_key_script_is_the_generators_output():
    out = subprocess.run([sys.executable, str(REPO / "bags" / "manual_person_keys.py")], check=True, capture_output=True, text=True).stdout
    assert out == (REPO / "bags" / "manual_person.keys").read_text()
