#!/usr/bin/env python3
"""Writes bags/manual_person.keys, the key script of the shipped manual run:

    python3 bags/manual_person_keys.py > bags/manual_person.keys

It stands in for a person at the keyboard (teleop_twist_keyboard's strafe keys, Shift held) who
watches the capsule camera and a top view of the magnet and sweeps the stomach region by region,
as one would at a first attempt:

1. up the greater curvature to the fundus, left-right strokes down the fundus and the body, the
   antrum in longer strokes, the pylorus in short head-foot strokes, slower (z z z);
2. the back wall is still dark (the camera looks up while the capsule lies on it): head-foot
   strokes pushed 2-3 cm past the walls, so the capsule climbs them and looks back (q q q first);
3. a tour along the walls, 2-3 cm outside them;
4. left-right strokes between the first ones, pushed past the walls too;
5. head-foot strokes between those of 2; 6. the fundus again until the time is up.

What makes it a person's session rather than a scripted lawnmower: a plan by region that changes
when the picture shows what is missing; strokes 12-15 mm apart (the lawnmower's are 8 mm, over the
whole footprint box); pauses of 0.3-1.5 s at the ends of strokes and between regions
to look at the picture; reaction-time jitter on every stroke (a normal 60 ms, i.e. a few mm long or
short); now and then an overshoot followed by a short tap back.

The person sees where the magnet is, so every stroke is planned from the magnet's actual position:
the script simulates the actuator (0.1 m/s, 0.5 m/s^2, one command per 0.1 s control step, the
model of sim_core::actuator) to know it. Key times are sim time, placed 70 ms after a control step
starts: the actuator takes the newest command once per step (at most 50 ms after the step starts),
so each key then lands in the same step on every replay and a re-recorded bag repeats the run.
Planned for the default stomach (105 x 140 mm footprint; x left-right, y head-foot, fundus at +y)
and the start of seed 4242 (magnet at (-24.5, -10) mm).
"""

from __future__ import annotations

import math
import random
import sys

DT = 0.1  # s, control step
KEY_PHASE = 0.07  # s after the step start
TOP_SPEED = 0.1  # m/s, teleop_node's initial speed (= the magnet's top speed)
MAX_ACCEL = 0.5  # m/s^2, default actuator
STRAFE = {  # teleop_twist_keyboard's holonomic keys: (x, y) direction
    "I": (1, 0), "<": (-1, 0), "J": (0, 1), "L": (0, -1),
    "U": (1, 1), "O": (1, -1), "M": (-1, 1), ">": (-1, -1),
}
KEY_OF = {d: k for k, d in STRAFE.items()}


def sign(v: float) -> int:
    return 0 if abs(v) < 1e-12 else (1 if v > 0 else -1)


class Person:
    def __init__(self, seed: int, start_mm: tuple[float, float]):
        self.rng = random.Random(seed)
        self.step = 0  # keys pressed now apply from this control step on
        self.speed = TOP_SPEED
        self.dir = (0, 0)
        self.cmd = (0.0, 0.0)  # m/s
        self.end_s = 147.0  # no new stroke after this (the episode is 150 s)
        self.pos = (start_mm[0] * 1e-3, start_mm[1] * 1e-3)  # m
        self.vel = (0.0, 0.0)
        self.lines: list[str] = []
        self.debug = False  # --debug: "#P TIME X_MM Y_MM" comments with the predicted magnet position

    # --- the keyboard and the magnet ------------------------------------------------------
    def comment(self, text: str) -> None:
        self.lines.append(f"# {text}")

    def key(self, k: str) -> None:
        self.lines.append(f"{max(0, self.step - 1) * DT + KEY_PHASE:.2f} {k}")
        if k in STRAFE:
            # teleop_twist_keyboard: direction x speed per axis (a diagonal is sqrt(2) x speed,
            # which the actuator clamps to its top speed).
            d = STRAFE[k]
            self.dir = d
            self.cmd = (d[0] * self.speed, d[1] * self.speed)
        elif k in "zq":
            self.speed *= 0.9 if k == "z" else 1.1
            self.cmd = (self.dir[0] * self.speed, self.dir[1] * self.speed)
        else:
            self.dir = (0, 0)
            self.cmd = (0.0, 0.0)

    def wait(self, steps: int) -> None:
        """Let `steps` control steps pass with the current command (sim_core::actuator's model)."""
        for _ in range(steps):
            tx, ty = self.cmd
            n = math.hypot(tx, ty)
            if n > TOP_SPEED:
                tx, ty = tx / n * TOP_SPEED, ty / n * TOP_SPEED
            dvx, dvy = tx - self.vel[0], ty - self.vel[1]
            dv = math.hypot(dvx, dvy)
            if dv > MAX_ACCEL * DT:
                dvx, dvy = dvx / dv * MAX_ACCEL * DT, dvy / dv * MAX_ACCEL * DT
            self.vel = (self.vel[0] + dvx, self.vel[1] + dvy)
            self.pos = (self.pos[0] + self.vel[0] * DT, self.pos[1] + self.vel[1] * DT)
            self.step += 1

    def pause(self, lo: float, hi: float) -> None:
        self.wait(max(1, round(self.rng.uniform(lo, hi) / DT)))

    def settle(self) -> None:
        """Stopped: wait until the magnet has come to rest."""
        while math.hypot(*self.vel) > 1e-9:
            self.wait(1)

    # --- strokes --------------------------------------------------------------------------
    def go(self, x_mm: float, y_mm: float, correct: float = 0.12) -> None:
        """Stroke to (x, y) mm: the diagonal part, then the straight part, then stop. Nothing once
        the session is over (`end_s`)."""
        if self.step * DT >= self.end_s:
            return
        self.settle()
        dx, dy = x_mm * 1e-3 - self.pos[0], y_mm * 1e-3 - self.pos[1]
        diag = min(abs(dx), abs(dy))
        legs = []
        if diag > 1.5e-3:
            legs.append(((sign(dx), sign(dy)), diag * math.sqrt(2)))
        for d, rest in (((sign(dx), 0), abs(dx) - diag), ((0, sign(dy)), abs(dy) - diag)):
            if rest > 1.5e-3 and d != (0, 0):
                legs.append((d, rest))
        for d, dist in legs:
            self.key(KEY_OF[d])
            along = min(TOP_SPEED, self.speed * math.hypot(*d))
            held = dist / along + max(-0.15, min(0.15, self.rng.gauss(0.0, 0.06)))
            self.wait(max(1, round(held / DT)))
        if legs:
            self.key("k")
            self.wait(2)
            if self.debug:
                self.lines.append(f"#P {self.step * DT:.2f} {self.pos[0] * 1e3:.1f} {self.pos[1] * 1e3:.1f}")
            if self.rng.random() < correct:  # went visibly long: a short tap back
                d = legs[-1][0]
                self.pause(0.2, 0.5)
                self.key(KEY_OF[(-d[0], -d[1])])
                self.wait(1)
                self.key("k")
                self.wait(2)

    def rows(self, x_lo: float, x_hi: float, y_from: float, y_to: float, step: float) -> None:
        """Left-right strokes between x_lo and x_hi, stepping in y (mm)."""
        y = y_from
        right = abs(self.pos[0] * 1e3 - x_lo) < abs(self.pos[0] * 1e3 - x_hi)
        while (y >= y_to) if step < 0 else (y <= y_to):
            self.go(self.pos[0] * 1e3, y, 0.0)
            self.pause(0.2, 0.6)
            self.go(x_hi if right else x_lo, y)
            self.pause(0.3, 0.9)
            right = not right
            y += step + self.rng.uniform(-2, 2)

    def columns(self, y_lo: float, y_hi: float, x_from: float, x_to: float, step: float) -> None:
        """Head-foot strokes between y_lo and y_hi, stepping in x (mm)."""
        x = x_from
        up = abs(self.pos[1] * 1e3 - y_lo) < abs(self.pos[1] * 1e3 - y_hi)
        while (x >= x_to) if step < 0 else (x <= x_to):
            self.go(x, self.pos[1] * 1e3, 0.0)
            self.pause(0.2, 0.6)
            self.go(x, y_hi if up else y_lo)
            self.pause(0.3, 0.9)
            up = not up
            x += step + self.rng.uniform(-2, 2)

    def tour(self, points: list[tuple[float, float]]) -> None:
        for x, y in points:
            self.go(x, y)
            self.pause(0.3, 0.8)

    def speed_keys(self, k: str, n: int) -> None:
        for _ in range(n):
            self.key(k)
            self.wait(2)


def main() -> None:
    p = Person(seed=20261216, start_mm=(-24.5, -10.0))
    p.debug = "--debug" in sys.argv[1:]
    p.lines += [
        "# Manual session (150 s of sim time) written by bags/manual_person_keys.py (see there): a person",
        "# sweeping the stomach region by region with teleop_twist_keyboard's strafe keys (Shift: I/< = +x/-x,",
        "# J/L = +y/-y, U/O/M/> diagonals; k = stop; z/q = 10 % slower/faster), watching the camera.",
        "# TIME_S KEY in sim time; teleop_node's initial speed 0.1 m/s (the magnet's top speed).",
        "# Replay: launch_scripts/manual.sh --keys bags/manual_person.keys --seed 4242",
    ]
    p.wait(10)
    p.comment("look around at the start")
    p.pause(0.8, 1.5)
    p.comment("up the greater curvature to the fundus")
    p.go(-45.0, 20.0)
    p.pause(0.3, 0.8)
    p.go(-38.0, 64.0)
    p.pause(0.8, 1.5)
    p.comment("1. fundus and body: left-right strokes, ~1 cm past the walls, stepping down")
    p.rows(-57.0, 22.0, 64.0, 8.0, -13.0)
    p.rows(-57.0, 22.0, -4.0, -30.0, -14.0)
    p.pause(0.8, 1.5)
    p.comment("antrum: longer strokes to the right, stepping down to the greater curvature")
    p.rows(-47.0, 62.0, -40.0, -64.0, -12.0)
    p.pause(0.8, 1.5)
    p.comment("pylorus: slower (z z z), short head-foot strokes at the right")
    p.speed_keys("z", 3)
    p.go(32.0, -45.0)
    p.pause(0.3, 0.8)
    p.columns(-45.0, 8.0, 32.0, 56.0, 12.0)
    p.pause(0.8, 1.5)
    p.speed_keys("q", 3)
    p.comment("2. the back wall is still dark: head-foot strokes pushed 2-3 cm past the walls, so the")
    p.comment("capsule climbs them and looks back across the stomach")
    p.go(12.0, -30.0)
    p.pause(0.5, 1.0)
    p.columns(-92.0, 92.0, 12.0, -52.0, -14.0)
    p.pause(0.5, 1.0)
    p.columns(-92.0, 20.0, 26.0, 52.0, 13.0)
    p.pause(0.8, 1.5)
    p.comment("3. along the walls, 2-3 cm outside them, clockwise from the fundus")
    p.tour([(-35.0, 92.0), (5.0, 88.0), (30.0, 60.0), (38.0, 25.0), (45.0, 22.0), (80.0, -15.0),
            (75.0, -45.0), (55.0, -80.0), (15.0, -95.0), (-20.0, -80.0), (-55.0, -50.0),
            (-70.0, -20.0), (-72.0, 20.0), (-65.0, 55.0), (-35.0, 92.0)])
    p.comment("4. left-right strokes between the first ones, pushed past the walls too")
    p.rows(-82.0, 40.0, 57.0, -22.0, -13.0)
    p.rows(-72.0, 85.0, -34.0, -62.0, -14.0)
    p.comment("5. the back wall of the body and antrum once more, head-foot strokes between the earlier ones")
    p.columns(-92.0, 92.0, -45.0, 19.0, 14.0)
    p.columns(-92.0, 20.0, 33.0, 46.0, 13.0)
    p.comment("6. what time is left: the fundus again, strokes past the walls")
    p.go(-30.0, 60.0)
    p.rows(-85.0, 35.0, 70.0, 20.0, -14.0)
    p.key("k")
    p.lines.append(f"# last key at {p.step * DT:.1f} s")
    print("\n".join(p.lines))


if __name__ == "__main__":
    main()
