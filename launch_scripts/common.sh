# Shared by the launch scripts: build/locate the node binaries, start nodes in the background, clean
# up on exit or Ctrl-C, and fail loudly when a node dies. Source it; do not run it.
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PROFILE="${MAGSCAN_PROFILE:-release}"
BIN="${CARGO_TARGET_DIR:-$REPO/target}/$PROFILE"
LOG_DIR="${MAGSCAN_LOG_DIR:-$REPO/runs/launch/$(date +%Y%m%d-%H%M%S)}"
mkdir -p "$LOG_DIR"
# Loopback only unless the user opted in (ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET); our nodes default to it.
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"

PIDS=()
NAMES=()

# The whole workspace, as every other script builds it (launch_scripts/build.sh): one build serves all.
# cargo's no-op check of the workspace takes 0.7 s, a fifth of closed_loop.sh's run (issue 11): skip it when
# no file of the checkout (outside target/, runs/ and .git/) changed since the last build through here
# (the stamp). Any change, a git checkout included, builds as before; MAGSCAN_NO_BUILD=1 never builds.
BUILD_STAMP="${CARGO_TARGET_DIR:-$REPO/target}/.launch_build_$PROFILE"
build_nodes() {
    [ "${MAGSCAN_NO_BUILD:-0}" = 1 ] && return
    if [ -f "$BUILD_STAMP" ] && [ -z "$(find "$REPO" \( -path "$REPO/target" -o -path "$REPO/runs" -o -path "$REPO/.git" -o -path "${CARGO_TARGET_DIR:-$REPO/target}" \) -prune -o -newer "$BUILD_STAMP" -print -quit)" ]; then
        return
    fi
    local stamp_next="$BUILD_STAMP.next"
    : >"$stamp_next"  # taken before the build: a file changed during it builds again next time
    MAGSCAN_PROFILE="$PROFILE" bash "$REPO/launch_scripts/build.sh" -q || { echo "launch: build failed" >&2; exit 1; }
    mv "$stamp_next" "$BUILD_STAMP"
}

start_node() { # name, then the command
    local name="$1"; shift
    : >"$LOG_DIR/$name.out" # exists before the node starts, so `tail -f` on it never misses it
    "$@" >"$LOG_DIR/$name.out" 2>"$LOG_DIR/$name.err" &
    PIDS+=("$!")
    NAMES+=("$name")
    echo "launch: started $name (pid $!, logs $LOG_DIR/$name.{out,err})" >&2
}

# --foxglove [PORT] of the launch scripts: sets FOXGLOVE_PORT ("default" without a number) and SHIFT (how
# many arguments it took). Call as `parse_foxglove "$@"` with "$1" = --foxglove.
parse_foxglove() {
    if [[ "${2:-}" =~ ^[0-9]+$ ]]; then FOXGLOVE_PORT="$2"; SHIFT=2; else FOXGLOVE_PORT=default; SHIFT=1; fi
}

# Starts foxglove_node (extra --ros-args after the port) and returns once it listens, echoing the URL to
# open in Foxglove; fails loudly if it dies first (a port in use, a bad host).
start_foxglove() { # port ("default" = the node's, 8765), then extra --ros-args
    local port="$1"; shift
    local args=(--ros-args "$@")
    [ "$port" != default ] && args+=(-p "port:=$port")
    start_node foxglove_node "$BIN/foxglove_node" "${args[@]}"
    local pid="${PIDS[-1]}" i url
    for i in $(seq 100); do
        url=$(grep -o 'ws://[^ ]*' "$LOG_DIR/foxglove_node.err" 2>/dev/null | head -n 1 || true)
        if [ -n "$url" ]; then
            echo "launch: Foxglove: open $url (Open connection → Foxglove WebSocket; layout docs/foxglove/magscan_layout.json)" >&2
            return 0
        fi
        if ! kill -0 "$pid" 2>/dev/null; then
            echo "launch: ERROR: foxglove_node died:" >&2; tail -n 3 "$LOG_DIR/foxglove_node.err" >&2; exit 1
        fi
        sleep 0.1
    done
    echo "launch: ERROR: foxglove_node did not start listening within 10 s" >&2; exit 1
}

cleanup() {
    local rc=$?
    trap - EXIT INT TERM HUP
    for pid in "${PIDS[@]}"; do kill "$pid" 2>/dev/null || true; done
    for pid in "${PIDS[@]}"; do wait "$pid" 2>/dev/null || true; done
    exit "$rc"
}
trap cleanup EXIT
trap 'echo "launch: interrupted" >&2; exit 130' INT TERM HUP

# Returns when the node named $1 exits (its status), or fails loudly as soon as any other node dies.
wait_for() {
    local main="$1" i
    while :; do
        for i in "${!PIDS[@]}"; do
            [ "${NAMES[$i]}" = done ] && continue
            if ! kill -0 "${PIDS[$i]}" 2>/dev/null; then
                local rc=0
                wait "${PIDS[$i]}" || rc=$?
                if [ "${NAMES[$i]}" = "$main" ]; then
                    return "$rc"
                fi
                if [ "$rc" -eq 0 ]; then # finished its work (e.g. a key script)
                    echo "launch: ${NAMES[$i]} finished" >&2
                    NAMES[$i]=done
                    continue
                fi
                echo "launch: ERROR: ${NAMES[$i]} died (exit $rc); last lines of its log:" >&2
                tail -n 5 "$LOG_DIR/${NAMES[$i]}.err" >&2 || true
                exit 1
            fi
        done
        sleep 0.2
    done
}

# A --params-file for a world config file W (configs/world.yaml's keys, top-level keys unindented, nested ones
# by two spaces): sim_node and policy_node get it as `world`, magnet_actuator_node its `actuator` section.
world_params_file() {
    local node
    for node in sim_node policy_node; do
        printf '%s:\n  ros__parameters:\n    world:\n' "$node"
        grep -v -e '^[[:space:]]*#' -e '^[[:space:]]*$' "$1" | sed 's/^/      /'
    done
    printf 'magnet_actuator_node:\n  ros__parameters:\n    actuator:\n'
    awk '/^actuator:/ {on = 1; next} /^[^ #]/ {on = 0} on' "$1" | grep -v -e '^[[:space:]]*#' -e '^[[:space:]]*$' | sed 's/^/    /'
}
