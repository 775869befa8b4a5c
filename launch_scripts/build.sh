#!/usr/bin/env bash
# The one build of the workspace: every binary, example and bench, with the feature set `cargo test
# --workspace` also uses (dev-dependencies unified in). tests/run_all.sh, the launch scripts,
# bags/record.sh and nodes/policy/trained/evaluate.sh all build through this file, so switching between
# them rebuilds nothing (building a subset with `-p` would pick other features of shared dependencies,
# burn and rustdds among them, and compile them again).
# Usage: bash launch_scripts/build.sh [cargo flags, e.g. -q]   (MAGSCAN_PROFILE=debug for a debug build)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
profile=()
[ "${MAGSCAN_PROFILE:-release}" = release ] && profile=(--release)
exec cargo build "${profile[@]}" --workspace --bins --examples --benches "$@"
