"""CDR bytes of every magscan_msgs type equal those of an independent serializer, Python
`rosbags`, for the same values (Humble and Jazzy type stores), and rosbags decodes ours back to
the same values. Also checks the full `.msg` definitions parse with rosbags to the same fields."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from rosbags.typesys import Stores, get_types_from_msg

from msgs_helpers import assert_equal, build, rust_samples, typestore

SAMPLES = rust_samples()
STORES = [Stores.ROS2_HUMBLE, Stores.ROS2_JAZZY]


def test_every_type_has_a_sample():
    names = {s["type"] for s in SAMPLES}
    assert len(names) == len(SAMPLES) == 27


@pytest.mark.parametrize("store", STORES, ids=lambda s: s.name)
@pytest.mark.parametrize("sample", SAMPLES, ids=lambda s: s["type"])
def test_cdr_bytes_equal_rosbags(store, sample):
    ts = typestore(store)
    msg = build(ts, sample["type"], sample["value"])
    reference = bytes(ts.serialize_cdr(msg, sample["type"]))
    ours = bytes.fromhex(sample["cdr_hex"])
    assert ours == reference, f"{sample['type']}:\n ours    {ours.hex()}\n rosbags {reference.hex()}"


@pytest.mark.parametrize("sample", SAMPLES, ids=lambda s: s["type"])
def test_rosbags_decodes_ours(sample):
    ts = typestore(Stores.ROS2_JAZZY)
    decoded = ts.deserialize_cdr(bytes.fromhex(sample["cdr_hex"]), sample["type"])
    assert_equal(decoded, sample["value"])


@pytest.mark.parametrize("sample", SAMPLES, ids=lambda s: s["type"])
def test_definition_parses_to_upstream_fields(sample):
    """Our concatenated definition, parsed by rosbags, gives the same field layout as the type
    store's upstream definitions (names, types, array lengths) for the type and its dependencies."""
    parsed = get_types_from_msg(sample["definition"], sample["type"])
    upstream = typestore(Stores.ROS2_HUMBLE).fielddefs
    for typename, (_consts, fields) in parsed.items():
        assert typename in upstream, typename
        assert [(n, repr(t)) for n, t in fields] == [(n, repr(t)) for n, t in upstream[typename][1]], typename


REFERENCE = Path(__file__).resolve().parents[2] / "msgs" / "tests" / "rosbags_cdr.json"


def rosbags_reference() -> dict[str, str]:
    """rosbags' CDR (hex) of every sample, by type name."""
    ts = typestore(Stores.ROS2_JAZZY)
    return {s["type"]: bytes(ts.serialize_cdr(build(ts, s["type"], s["value"]), s["type"])).hex() for s in SAMPLES}


def test_committed_reference_is_current():
    """msgs/tests/rosbags_cdr.json (read by `cargo test -p magscan_msgs`) is rosbags' output."""
    assert json.loads(REFERENCE.read_text()) == rosbags_reference(), \
        "regenerate with: python tests/python/test_msgs_cdr.py --write-reference"


if __name__ == "__main__":
    import sys

    if sys.argv[1:] == ["--write-reference"]:
        REFERENCE.parent.mkdir(parents=True, exist_ok=True)
        REFERENCE.write_text(json.dumps(rosbags_reference(), indent=1, sort_keys=True) + "\n")
        print(f"wrote {REFERENCE}")
