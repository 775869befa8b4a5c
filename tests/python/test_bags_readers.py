"""Bags written by our recorder library open in external readers — Python `rosbags` (AnyReader)
and `mcap` + `mcap-ros2-support` — which decode every message with the schemas stored in the bag
alone, to the values we wrote. Also: a SIGKILLed recording opens and keeps all but the last
flush interval."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader

from magscan_project import example, run_example
from msgs_helpers import assert_equal, rust_samples

SAMPLES = {s["type"]: s for s in rust_samples()}


def topic_of(typename: str) -> str:
    return "/sample/" + typename.replace("/msg/", "/")


@pytest.fixture(scope="module")
def sample_bag(tmp_path_factory) -> Path:
    bag = tmp_path_factory.mktemp("bags") / "every_type"
    assert run_example("write_sample_bag", str(bag)).strip() == str(3 * len(SAMPLES))
    return bag


def test_rosbags_anyreader_decodes_every_message(sample_bag):
    seen: dict[str, int] = {}
    with AnyReader([sample_bag]) as reader:  # no typestore given: the bag's schemas only
        assert reader.message_count == 3 * len(SAMPLES)
        assert {c.topic for c in reader.connections} == {topic_of(t) for t in SAMPLES}
        for conn in reader.connections:
            assert conn.ext.serialization_format == "cdr"
            qos = conn.ext.offered_qos_profiles[0]
            assert (qos.history.name, qos.depth, qos.reliability.name, qos.durability.name) == \
                ("KEEP_LAST", 10, "RELIABLE", "VOLATILE")
        last_time = 0
        for conn, timestamp, raw in reader.messages():
            assert timestamp > last_time
            last_time = timestamp
            msg = reader.deserialize(raw, conn.msgtype)
            assert_equal(msg, SAMPLES[conn.msgtype]["value"], conn.msgtype)
            assert bytes(raw) == bytes.fromhex(SAMPLES[conn.msgtype]["cdr_hex"])
            seen[conn.msgtype] = seen.get(conn.msgtype, 0) + 1
    assert seen == {t: 3 for t in SAMPLES}


def test_mcap_ros2_decodes_every_message(sample_bag):
    mcap_file = sample_bag / "every_type_0.mcap"
    seen: dict[str, int] = {}
    with mcap_file.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        assert header.profile == "ros2"
        summary = reader.get_summary()
        assert summary.statistics.message_count == 3 * len(SAMPLES)
        assert all(s.encoding == "ros2msg" for s in summary.schemas.values())
        assert all(c.message_encoding == "cdr" for c in summary.channels.values())
        assert all(ch.compression == "zstd" for ch in summary.chunk_indexes)
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            assert message.publish_time == message.log_time - 500_000
            assert "offered_qos_profiles" in channel.metadata
            assert_equal(decoded, SAMPLES[schema.name]["value"], schema.name)
            seen[schema.name] = seen.get(schema.name, 0) + 1
    assert seen == {t: 3 for t in SAMPLES}


def test_sigkill_leaves_a_readable_bag(tmp_path):
    """Kill a writer that streams 1000 msg/s, flushing every 200 ms: the bag opens in both
    readers and holds, in order, at least every message flushed before the kill."""
    bag = tmp_path / "killed"
    proc = subprocess.Popen([example("crash_writer"), str(bag), "1000", "200"], stdout=subprocess.PIPE, text=True)
    flushed = 0
    deadline = time.monotonic() + 30
    while flushed < 1000 and time.monotonic() < deadline:
        line = proc.stdout.readline()
        if line.startswith("flushed "):
            flushed = int(line.split()[1])
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert flushed >= 1000

    with AnyReader([bag]) as reader:
        seen = [reader.deserialize(raw, conn.msgtype).seen for conn, _t, raw in reader.messages()]
    assert len(seen) >= flushed
    assert seen == list(range(len(seen)))

    with (bag / "killed_0.mcap").open("rb") as f:
        decoded = [m.seen for _s, _c, _m, m in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages()]
    assert decoded == seen
