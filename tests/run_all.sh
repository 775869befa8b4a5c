#!/usr/bin/env bash
# Runs every test of the project: Rust unit/integration/end-to-end tests and the external-peer tests
# (Python rosbags / mcap readers, Cyclone DDS). Installs what the tests need (a Python venv in .venv).
#
# DDS stays on loopback: when possible the whole run happens inside a private network namespace that has
# only `lo` (unshare -n), so no discovery packet can leave the machine even by mistake.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)

if [ -z "${MAGSCAN_IN_NETNS:-}" ]; then
  # Set-up needs the package registries, so it runs before entering the private namespace.
  echo "== Python venv for the external-peer tests"
  [ -x .venv/bin/python ] || python3 -m venv .venv
  .venv/bin/python -m pip install -q --disable-pip-version-check -r tests/python/requirements.txt pytest==8.3.4
  echo "== cargo fetch"
  cargo fetch
  if command -v unshare >/dev/null && unshare -n true 2>/dev/null; then
    exec unshare -n env MAGSCAN_IN_NETNS=1 CARGO_NET_OFFLINE=true bash -c 'ip link set lo up 2>/dev/null || true; exec bash "$0" "$@"' "$0" "$@"
  fi
  export MAGSCAN_IN_NETNS=outside
fi

# Cyclone DDS peers: localhost-only config from shared/ (beside the checkout), else the repo's copy of it.
CYCLONE_XML="$ROOT/../shared/peers/cyclone_localhost.xml"
[ -f "$CYCLONE_XML" ] || CYCLONE_XML="$ROOT/tests/python/cyclone_localhost.xml"
export CYCLONEDDS_URI="file://$(realpath "$CYCLONE_XML")"
export ROS_LOCALHOST_ONLY=1
unset ROS_AUTOMATIC_DISCOVERY_RANGE

echo "== cargo build (release)"
# The one build the launch scripts also use (--benches compile-checks the criterion benches, run by
# hand with `cargo bench -p ...`).
bash launch_scripts/build.sh

echo "== cargo test (release)"
cargo test --release --workspace --no-fail-fast

# gemm dispatches AVX-512 kernels where the CPU has them and AVX2 + FMA kernels elsewhere; they round
# differently, so training outcomes differ between the two. The learning tests again without the
# `x86-v4` feature: on an AVX-512 machine this is the AVX2 path; on an AVX2 machine it is the same path
# once more and checks that the feature-off build still builds and passes.
echo "== cargo test (release) of magscan_policy without x86-v4 (the AVX2 + FMA path on any CPU)"
cargo test --release -p magscan_policy --no-default-features --no-fail-fast

echo "== one build: the launch scripts' build after all of the above compiles nothing"
if rebuilt=$(bash launch_scripts/build.sh 2>&1 | grep -E '^ *Compiling '); then
    echo "FAIL: launch_scripts/build.sh recompiled after the tests (the README's two commands would each build):" >&2
    echo "$rebuilt" >&2
    exit 1
fi

echo "== Python external-peer tests"
set +e
.venv/bin/python -m pytest -q tests/python
status=$?
set -e
# pytest exits 5 when it collected no test: that is a failure here, the suite is not empty.
exit $status
