"""A lock-step closed loop over DDS (sim_node, magnet actuator, policy; loopback only) recorded by
recorder_node: Python `rosbags` and `mcap` + `mcap-ros2-support` read every message of the bag,
decoding with the bag's own schemas, and the decoded /coverage trace equals the one the sim
published. `magscan compare` on the bag reports the sim's coverage at the requested times."""

from __future__ import annotations

import json
import subprocess

import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader

from magscan_project import binary, facts, run_example

STEPS = facts()["episode_steps"]  # one full episode (150 s of sim time)
DT = facts()["control_dt_s"]
REPORT_TIMES = facts()["report_times_s"]  # 60, 120, 150 s


@pytest.fixture(scope="module")
def closed_loop(tmp_path_factory):
    bag = tmp_path_factory.mktemp("closed_loop") / "drl_like"
    out = json.loads(run_example("closed_loop_bag", str(bag), str(STEPS), "7").strip().splitlines()[-1])
    return bag, out


def unique_by_stamp(samples):
    """(stamp ns, ratio) once per stamp. While it waits for a magnet pose (the start handshake, a late
    joiner) the sim republishes the current state, and subscribers deduplicate by stamp; a republished
    state must equal the first copy."""
    first = {}
    for stamp, ratio in samples:
        assert first.setdefault(stamp, ratio) == ratio, f"the state stamped {stamp} ns was republished with other values"
    return sorted(first.items())


def test_rosbags_reads_every_message_and_the_coverage_trace(closed_loop):
    bag, out = closed_loop
    trace = out["coverage_trace"]
    assert len(trace) == STEPS + 1
    count = 0
    coverage = []
    with AnyReader([bag]) as reader:  # the bag's schemas only
        topics = {c.topic for c in reader.connections}
        assert {"/coverage", "/capsule/odom", "/magnet/pose", "/magnet/cmd_vel", "/episode", "/tf"} <= topics
        for conn, _t, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)  # every message decodes
            count += 1
            if conn.topic == "/coverage":
                coverage.append((msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec, msg.ratio))
    assert count == out["recorded"]
    coverage = unique_by_stamp(coverage)
    assert [round(t / (DT * 1e9)) for t, _ in coverage] == list(range(len(coverage)))
    assert len(coverage) == len(trace)
    for k, ((_t, ratio), published) in enumerate(zip(coverage, trace)):
        assert abs(100.0 * ratio - published) < 1e-9, f"step {k}: bag {100 * ratio} != sim {published}"


def test_mcap_ros2_reads_every_message(closed_loop):
    bag, out = closed_loop
    trace = out["coverage_trace"]
    count = 0
    ratios = []
    with (bag / f"{bag.name}_0.mcap").open("rb") as f:
        for _schema, channel, _message, decoded in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            count += 1
            if channel.topic == "/coverage":
                ratios.append((decoded.header.stamp.sec * 10**9 + decoded.header.stamp.nanosec, decoded.ratio))
    assert count == out["recorded"]
    assert [round(100 * r, 9) for _t, r in unique_by_stamp(ratios)] == [round(p, 9) for p in trace]


def test_magscan_compare_reports_the_sims_coverage(closed_loop, tmp_path):
    bag, out = closed_loop
    trace = out["coverage_trace"]
    png = tmp_path / "coverage.png"
    res = subprocess.run(
        [binary("magscan"), "compare", str(bag), "--times", ",".join(map(str, REPORT_TIMES)), "--json", "--plot", str(png)],
        check=True, capture_output=True, text=True,
    )
    report = json.loads(res.stdout)
    assert report["times"] == REPORT_TIMES
    (entry,) = report["bags"]
    assert entry["name"] == bag.name
    for t in REPORT_TIMES:
        assert abs(entry["coverage_at"][str(t)] - trace[round(t / DT)]) < 1e-9
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
