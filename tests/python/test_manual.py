"""Manual control as a person expects it (issue 12, item 12).

A person driving the magnet past the workspace saw the episode end on `magnet_bounds` 27.8 s in, the teleop
screen go blank and the coverage only in a log file. Now manual.sh runs the sim without the RL bounds rules
(`end_on_bounds:=false`; they stay for training and evaluation), so the actuator holds the magnet at its
workspace edge; teleop shows the time and coverage as they change, ends with the episode and prints a
summary. DDS stays on loopback: run_all.sh runs this inside a private network namespace.
"""

import json
import os
import pty
import re
import subprocess
import time

from magscan_project import REPO, binary, domain

# Shift+I drives the magnet along +x at its top speed (0.1 m/s), held for the whole run: past the RL
# bounds (0.15 m from the stomach's centre) within about 2 s, then against the workspace edge.
DRIVE_TO_THE_EDGE = "0.2 I\n1000.0 k\n"


def summary(sim_out: str) -> dict:
    """The sim's JSON summary line of its (only) episode."""
    lines = [l for l in sim_out.splitlines() if l.startswith("{")]
    assert len(lines) == 1, sim_out
    return json.loads(lines[0])


def test_manual_run_holds_the_magnet_at_the_workspace_edge_instead_of_ending(tmp_path):
    keys = tmp_path / "keys"
    keys.write_text(DRIVE_TO_THE_EDGE)
    env = dict(os.environ, MAGSCAN_NO_BUILD="1", MAGSCAN_LOG_DIR=str(tmp_path / "logs"), ROS_DOMAIN_ID=str(domain("PY_MANUAL", 0)))
    run = subprocess.run(["bash", str(REPO / "launch_scripts" / "manual.sh"), "--keys", str(keys), "--rate", "10", "--steps", "300"],
                         env=env, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    s = summary((tmp_path / "logs" / "sim_node.out").read_text())
    assert s["reason"] == "time_limit", s


def test_the_same_drive_ends_on_the_rl_bounds_outside_manual_mode(tmp_path):
    """The contrast: the sim's default (the RL rules) ends this drive on magnet_bounds."""
    keys = tmp_path / "keys"
    keys.write_text(DRIVE_TO_THE_EDGE)
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain("PY_MANUAL", 1)))
    procs = [subprocess.Popen([binary("magnet_actuator_node"), "--ros-args", "-p", "mode:=realtime"], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        sim = subprocess.Popen([binary("sim_node"), "--ros-args", "-p", "mode:=realtime", "-p", "rate:=10", "-p", "steps:=300"],
                               env=env, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        procs.append(sim)
        procs.append(subprocess.Popen([binary("teleop_node"), "--keys", str(keys)], env=env,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        out, _ = sim.communicate(timeout=120)
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait()
    assert summary(out)["reason"] == "magnet_bounds", out


def test_teleop_screen_shows_time_and_coverage_and_ends_with_the_episode():
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain("PY_MANUAL", 2)))
    others = [subprocess.Popen([binary("magnet_actuator_node"), "--ros-args", "-p", "mode:=realtime"], env=env,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    exe = binary("teleop_node")
    pid, fd = pty.fork()
    if pid == 0:
        os.environ["ROS_DOMAIN_ID"] = env["ROS_DOMAIN_ID"]
        os.execv(exe, [exe])
    screen, status = b"", None
    try:
        t0 = time.time()
        while b"Moving around" not in screen and time.time() - t0 < 20:
            screen += os.read(fd, 4096)
        # 20 s of sim time at 10x: 2 s.
        others.append(subprocess.Popen([binary("sim_node"), "--ros-args", "-p", "mode:=realtime", "-p", "rate:=10", "-p", "steps:=200",
                                        "-p", "end_on_bounds:=false"],
                                       env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        os.write(fd, b"I")
        t0 = time.time()
        while time.time() - t0 < 60:
            try:
                chunk = os.read(fd, 4096)
            except OSError:  # the node ended and closed its terminal
                break
            if not chunk:
                break
            screen += chunk
        done, status = os.waitpid(pid, 0 if time.time() - t0 < 60 else os.WNOHANG)
    finally:
        if status is None or not done:
            os.kill(pid, 9)
            os.waitpid(pid, 0)
        for p in others:
            if p.poll() is None:
                p.kill()
                p.wait()
        os.close(fd)
    text = screen.decode(errors="replace")
    progress = [l for l in text.replace("\x1b[2K", "\n").replace("\r", "\n").splitlines() if l.startswith("t =")]
    assert len(progress) >= 5, text[-2000:]
    assert "coverage" in progress[-1], progress[-1]
    # The summary carries the newest /coverage: the last step's (20.0 s), or one step before it if /episode
    # overtook the last /coverage (two writers, no order between them).
    m = re.search(r"episode ended \(time_limit\) at ([0-9.]+) s: coverage ([0-9.]+) %", text)
    assert m and 19.9 <= float(m.group(1)) <= 20.0 and float(m.group(2)) > 0, text[-2000:]
    assert os.waitstatus_to_exitcode(status) == 0, status
