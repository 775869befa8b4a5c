"""The project as the Python tests see it: where its built programs are, and its public facts.

Programs: `binary(name)` (a workspace binary: sim_node, magscan, ...) and `example(name)` (a cargo example:
cdr_samples, closed_loop_bag, ...) look, in this order, in
  1. $MAGSCAN_BIN_DIR (binaries in it, examples in it or in its examples/),
  2. the cargo target directory's release/ ($CARGO_TARGET_DIR if set, as cargo does, else the repo's target/),
  3. the same target directory's debug/,
and fail the test naming the program and every place looked in. Nothing is built here: tests/run_all.sh
builds every binary and example first (`cargo build --release --workspace --bins --examples --benches`).

Facts: `facts()` is `magscan facts --json`, run once: the control step, the actuator's limits, the
built-in stomach's size, the episode length, the report times and each test's DDS domain ids, read from
their Rust homes (no Rust constant is copied into Python). `domain(name, i)` is a test's DDS domain id
from magscan_ros::test_domains.
"""

from __future__ import annotations

import functools
import json
import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def _target_dir() -> Path:
    return Path(os.environ["CARGO_TARGET_DIR"]) if os.environ.get("CARGO_TARGET_DIR") else REPO / "target"


def _find(name: str, sub: str) -> str:
    """`sub` is "" for a binary, "examples" for an example."""
    places = []
    if os.environ.get("MAGSCAN_BIN_DIR"):
        bin_dir = Path(os.environ["MAGSCAN_BIN_DIR"])
        places += [bin_dir] if not sub else [bin_dir, bin_dir / sub]
    places += [_target_dir() / profile / sub for profile in ("release", "debug")]
    for d in places:
        if (d / name).is_file():
            return str(d / name)
    what = f"example `{name}`" if sub else f"binary `{name}`"
    looked = ", ".join(str(d) for d in places) + ("" if os.environ.get("MAGSCAN_BIN_DIR") else " ($MAGSCAN_BIN_DIR unset)")
    pytest.fail(f"{what} is not built: looked in {looked}; build it with "
                "`cargo build --release --workspace --bins --examples` (tests/run_all.sh does)", pytrace=False)


def binary(name: str) -> str:
    """Path of the workspace binary `name` (see the module's lookup order)."""
    return _find(name, "")


def example(name: str) -> str:
    """Path of the cargo example `name` (see the module's lookup order)."""
    return _find(name, "examples")


def run_example(name: str, *args: str) -> str:
    """Run a cargo example of the workspace and return its stdout."""
    return subprocess.run([example(name), *args], cwd=REPO, check=True, capture_output=True, text=True).stdout


@functools.cache
def facts() -> dict:
    """`magscan facts --json`: the project's public facts (see nodes/magscan/src/facts_cmds.rs)."""
    out = subprocess.run([binary("magscan"), "facts", "--json"], check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def domain(name: str, i: int = 0) -> int:
    """The `i`-th DDS domain id of test `name` in magscan_ros::test_domains (e.g. "PY_BAGS_MANUAL")."""
    ids = facts()["test_domains"][name]
    assert 0 <= i < len(ids), f"{name} has {len(ids)} domain id(s), not {i + 1}"
    return ids[i]
