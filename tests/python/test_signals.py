"""Nodes and launch scripts end on a lost terminal and on SIGHUP (issue 12, item 12).

A closed terminal (a hang-up: closing a tmux session) left teleop_node orphaned, spinning at 45-70 % CPU
and deaf to SIGTERM (crossterm's key reader looped on the tty's end of file), and the launch scripts did
did not trap SIGHUP. DDS stays on loopback: run_all.sh runs this inside a private network namespace.
"""

import os
import pty
import re
import signal
import subprocess
import time
from pathlib import Path

from magscan_project import REPO, binary, domain


def wait_exit(pid: int, timeout: float):
    """The child's wait status, or None if it is still running after `timeout` s."""
    t0 = time.time()
    while time.time() - t0 < timeout:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            return status
        time.sleep(0.05)
    return None


def teleop_on_a_terminal(domain: int):
    """teleop_node on a fresh pseudo-terminal; returns (pid, master fd) once it has printed its help."""
    exe = binary("teleop_node")
    pid, fd = pty.fork()
    if pid == 0:
        os.environ["ROS_DOMAIN_ID"] = str(domain)
        os.execv(exe, [exe])
    out, t0 = b"", time.time()
    while b"Moving around" not in out and time.time() - t0 < 20:
        try:
            out += os.read(fd, 4096)
        except OSError:
            break
    assert b"Moving around" in out, out
    return pid, fd


def test_regression_teleop_ends_when_its_terminal_hangs_up():
    pid, fd = teleop_on_a_terminal(domain("PY_SIGNALS", 0))
    os.close(fd)  # the terminal goes away
    status = wait_exit(pid, 5.0)
    if status is None:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
    assert status is not None, "teleop_node still runs 5 s after its terminal hung up"


def test_teleop_reads_keys_and_ends_on_ctrl_c():
    pid, fd = teleop_on_a_terminal(domain("PY_SIGNALS", 1))
    try:
        os.write(fd, b"i")
        time.sleep(0.3)
        os.write(fd, b"\x03")  # Ctrl-C in raw mode
        status = wait_exit(pid, 5.0)
    finally:
        if wait_exit(pid, 0.0) is None and status is None:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
        os.close(fd)
    assert status is not None and os.waitstatus_to_exitcode(status) == 0, status


def test_a_launch_script_stops_its_nodes_on_sighup(tmp_path):
    # bash ran the EXIT trap (the clean-up) on SIGHUP already; common.sh now traps HUP explicitly. What
    # failed on a closed terminal was teleop_node ignoring the clean-up's SIGTERM (the test above).
    keys = tmp_path / "keys"
    keys.write_text("# a slow drive\n1.0 i\n50.0 k\n")
    env = dict(os.environ, MAGSCAN_NO_BUILD="1", MAGSCAN_LOG_DIR=str(tmp_path / "logs"), ROS_DOMAIN_ID=str(domain("PY_SIGNALS", 2)))
    script = subprocess.Popen(["bash", str(REPO / "launch_scripts" / "manual.sh"), "--keys", str(keys), "--steps", "600"],
                              env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    started, t0 = {}, time.time()
    while len(started) < 3 and time.time() - t0 < 30:
        line = script.stderr.readline()
        m = re.search(r"started (\w+) \(pid (\d+)", line)
        if m:
            started[m.group(1)] = int(m.group(2))
    assert len(started) == 3, started
    time.sleep(1.0)
    script.send_signal(signal.SIGHUP)
    try:
        script.wait(timeout=15)
    finally:
        if script.poll() is None:
            script.kill()
    time.sleep(0.5)
    alive = {name: pid for name, pid in started.items() if Path(f"/proc/{pid}").exists() and
             "Z" not in Path(f"/proc/{pid}/stat").read_text().split()[2]}
    for pid in alive.values():
        os.kill(pid, signal.SIGKILL)
    assert not alive, f"still running after the script's SIGHUP: {alive}"
