#!/usr/bin/env python3
"""The lawnmower under several actuator settings, on the tall outside meshes and the built-in stomach.

Reproduces the grid in docs/RESULTS.md ("Tall stomachs"). Each setting is GAIN,DEADBAND,AXIS: the actuator's
`lift_gain_s` (s), `lift_deadband_mps` (m/s) and `max_vertical_speed_mps` (m/s); every other value is the
default actuator's. Writes nothing but temporary world configs.

    python3 launch_scripts/tall_stomach_grid.py 0,0,0.05 4,0.03,0.2
    python3 launch_scripts/tall_stomach_grid.py --set family 4,0.03,0.2   # family:100-108, 2 episodes, seed 3000000
"""
import argparse, json, os, subprocess, sys, tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MAGSCAN = os.environ.get("MAGSCAN", os.path.join(ROOT, "target/release/magscan"))
TALL = [f"{ROOT}/tests/data/{m}.obj 0.001" for m in ("bean_900ml", "cascade_600ml", "bean_300ml")]
FAMILY = [f"family:{s}" for s in range(100, 109)]


def world_yaml(gain, deadband, axis):
    # The default actuator (sim_core::world::default_actuator) with the three values replaced.
    return f"""actuator:
  max_speed_mps: 0.1
  max_accel_mps2: 0.5
  height_mode: gap
  gap_m: 0.07
  fixed_z_m: 0.15
  max_vertical_speed_mps: {axis}
  workspace_min: [-0.2, -0.2, 0.03]
  workspace_max: [0.2, 0.2, 0.43]
  lift_gain_s: {gain}
  lift_deadband_mps: {deadband}
"""


def evaluate(args):
    out = subprocess.run([MAGSCAN, "eval", "--policy", "lawnmower", "--json"] + args, capture_output=True, text=True)
    if out.returncode:
        sys.exit(out.stderr.strip())
    return json.loads(out.stdout)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", choices=["tall", "family"], default="tall")
    ap.add_argument("settings", nargs="+", help="GAIN,DEADBAND,AXIS")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        set_file = os.path.join(tmp, "set.txt")
        with open(set_file, "w") as f:
            f.write("\n".join(TALL if a.set == "tall" else FAMILY) + "\n")
        for setting in a.settings:
            gain, deadband, axis = (float(x) for x in setting.split(","))
            world = os.path.join(tmp, "world.yaml")
            with open(world, "w") as f:
                f.write(world_yaml(gain, deadband, axis))
            episodes, seed = ("3", "1000000") if a.set == "tall" else ("2", "3000000")
            per_set = evaluate(["--stomach-set", set_file, "--world-config", world, "--episodes", episodes, "--seed", seed])
            rows = []
            for s in per_set["stomachs"]:
                runs = sum(e["reason"] == "time_limit" for e in s["episodes"])
                name = os.path.basename(s["stomach"]).removesuffix(".obj")
                rows.append(f"{name} {s['mean_coverage_at']['150']:.1f}, {runs} of {len(s['episodes'])}")
            m = per_set["mean_coverage_at"]
            line = f"{setting}: set mean {m['60']:.2f} / {m['120']:.2f} / {m['150']:.2f} | " + " | ".join(rows)
            if a.set == "tall":
                b = evaluate(["--world-config", world, "--episodes", "20", "--seed", "1000000"])["mean_coverage_at"]
                line = f"{setting}: built-in {b['60']:.2f} / {b['120']:.2f} / {b['150']:.2f} | " + line.split(": ", 1)[1]
            print(line, flush=True)


if __name__ == "__main__":
    main()
