"""Shared helpers for the magscan_msgs / bag tests: run our Rust sample printers, build `rosbags`
messages from JSON values, and compare decoded messages with JSON values."""

from __future__ import annotations

import json
import math

import numpy as np
from rosbags.interfaces import Nodetype
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from magscan_project import REPO, run_example

NUMPY_DTYPES = {
    "bool": np.bool_, "byte": np.uint8, "char": np.uint8, "int8": np.int8, "uint8": np.uint8,
    "int16": np.int16, "uint16": np.uint16, "int32": np.int32, "uint32": np.uint32,
    "int64": np.int64, "uint64": np.uint64, "float32": np.float32, "float64": np.float64,
}


def rust_samples() -> list[dict]:
    """Every sample message of magscan_msgs: type, definition, JSON value, CDR hex."""
    return [json.loads(line) for line in run_example("cdr_samples").splitlines() if line]


def typestore(store: Stores):
    """A rosbags typestore of that ROS distribution plus magscan_msgs, read from msgs/msg/*.msg."""
    ts = get_typestore(store)
    types = {}
    for path in sorted((REPO / "msgs" / "msg").glob("*.msg")):
        types.update(get_types_from_msg(path.read_text(), f"magscan_msgs/msg/{path.stem}"))
    ts.register(types)
    return ts


def build(ts, typename: str, value: dict):
    """A rosbags message object of `typename` from its JSON value."""
    cls = ts.types[typename]
    _consts, fields = ts.fielddefs[typename]
    kwargs = {}
    for name, (kind, detail) in fields:
        kwargs[name] = _build_field(ts, kind, detail, value[name])
    return cls(**kwargs)


def _build_field(ts, kind, detail, value):
    if kind == Nodetype.BASE:
        return value
    if kind == Nodetype.NAME:
        return build(ts, detail, value)
    (inner_kind, inner_detail), _length = detail
    if inner_kind == Nodetype.BASE:
        return np.array(value, dtype=NUMPY_DTYPES[inner_detail[0]])
    return [_build_field(ts, inner_kind, inner_detail, v) for v in value]


def assert_equal(decoded, expected, path: str = "msg") -> None:
    """Assert a decoded message (rosbags dataclass, mcap_ros2 object, numpy array, list, scalar)
    equals a JSON value, field by field, with float32 fields compared at float32 precision."""
    if isinstance(expected, dict):
        for key, sub in expected.items():
            assert_equal(getattr(decoded, key), sub, f"{path}.{key}")
    elif isinstance(expected, list):
        items = list(decoded) if not isinstance(decoded, (bytes, bytearray)) else list(decoded)
        assert len(items) == len(expected), f"{path}: length {len(items)} != {len(expected)}"
        for i, (d, e) in enumerate(zip(items, expected)):
            assert_equal(d, e, f"{path}[{i}]")
    elif isinstance(expected, float):
        got = float(decoded)
        assert math.isclose(got, expected, rel_tol=1e-7, abs_tol=1e-12) if isinstance(decoded, np.float32) \
            else got == expected, f"{path}: {got!r} != {expected!r}"
    elif isinstance(expected, bool):
        assert bool(decoded) == expected, f"{path}: {decoded!r} != {expected!r}"
    elif isinstance(expected, int):
        assert int(decoded) == expected, f"{path}: {decoded!r} != {expected!r}"
    else:
        assert decoded == expected, f"{path}: {decoded!r} != {expected!r}"
