#!/usr/bin/env python3
"""The shipped robots' hand-measured capsules against the ones `robot init` fitted, as Markdown.

    tools/capsule_table.py [--rangedik BIN]

For each robot: `rangedik robot check` on config/robots/hand/ROBOT.toml (hand-measured) and on
config/robots/ROBOT.toml (fitted; tools/regenerate_robots.py), both against the published
collision meshes of config/robots/ROBOT.urdf: the capsules' total volume, their volume against the
links' convex hulls, the worst mesh vertex outside, the checked pairs, the clearance at q0. Then,
for the UR5 and the Sawyer, `rangedik track` on the shipped example stream
(config/examples/ROBOT_circle.csv) and `rangedik eval --methods ranged-ik` (10 seeds × 2,000 poses
of the paper's four applications, and the obstacle study) with each config.
"""
import argparse
import json
import os
import re
import subprocess
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def check(binary, config):
    out = subprocess.run([binary, "robot", "check", config], capture_output=True, text=True).stdout
    volume = sum(float(v) for v in re.findall(r"volume ([0-9.e+-]+) m³", out))
    fits = re.findall(r"^\s+\S+\s+(-?[0-9.]+) mm (?:\(all inside\)|OUTSIDE)\s+([0-9.]+)×", out, re.M)
    worst = max(float(f[0]) for f in fits)
    ratios = [float(f[1]) for f in fits]
    mean_ratio = 1.0
    for r in ratios:
        mean_ratio *= r
    mean_ratio **= 1.0 / len(ratios)
    checked = int(re.search(r"^pairs: (\d+) checked", out, re.M).group(1))
    clearance = float(re.search(r"^q0 .* at ([0-9.]+) mm", out, re.M).group(1))
    return volume, mean_ratio, min(ratios), max(ratios), worst, checked, clearance


def track(binary, config, goals):
    with tempfile.TemporaryDirectory() as tmp:
        out = subprocess.run(
            [binary, "track", "--robot", config, "--goals", goals, "--out", os.path.join(tmp, "a.csv"), "--json"],
            capture_output=True, text=True, check=True).stdout
    return json.loads(out)


def evaluate(binary, robot, config):
    """The eval's all-applications row and obstacle row for RangedIK with `config`."""
    scene = open(os.path.join(ROOT, "config", "eval", robot + ".toml")).read()
    scene = re.sub(r'^robot = ".*"$', 'robot = "%s"' % config, scene, flags=re.M)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, robot + ".toml")
        open(path, "w").write(scene)
        subprocess.run([binary, "eval", "--methods", "ranged-ik", "--scene", path, "--out", os.path.join(tmp, "out")],
                       capture_output=True, check=True)
        results = open(os.path.join(tmp, "out", "results.md")).read()
        obstacles = open(os.path.join(tmp, "out", "obstacles.md")).read()
    row = re.search(r"^\| %s \| RangedIK \| (.*)$" % robot, results, re.M).group(1).split(" | ")
    obstacle = re.search(r"^\| %s \| RangedIK \| (.*)$" % robot, obstacles, re.M).group(1).split(" | ")
    return {"position": row[0].split(" ")[0], "jerk": row[4].split(" ")[0], "movement": row[7].split(" ")[0],
            "exceed": row[6], "obstacle_closest": obstacle[1], "obstacle_below": obstacle[2].split(" ")[0]}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--rangedik", default=os.path.join(ROOT, "target", "release", "rangedik"))
    args = parser.parse_args()
    print("| robot | capsules | volume (l) | vs hull, geo. mean (range) | worst vertex outside (mm) "
          "| checked pairs | q0 clearance (mm) | circle: exceed / closest self (mm) "
          "| eval: pos. error / jerk / movement / exceed | obstacle study: closest (mm) / ticks < 2 cm |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for robot in ["ur5", "sawyer", "panda"]:
        for kind, config in [("hand-measured", "config/robots/hand/%s.toml" % robot),
                             ("fitted", "config/robots/%s.toml" % robot)]:
            config = os.path.join(ROOT, config)
            volume, ratio, low, high, worst, checked, clearance = check(args.rangedik, config)
            goals = os.path.join(ROOT, "config", "examples", robot + "_circle.csv")
            circle = ev = "–"
            obstacle = "–"
            if os.path.exists(goals):
                t = track(args.rangedik, config, goals)
                circle = "%d / %.1f" % (t["exceedances"], 1e3 * t["self_distance_min"])
                e = evaluate(args.rangedik, robot, config)
                ev = "%s m / %s / %s rad / %s" % (e["position"], e["jerk"], e["movement"], e["exceed"])
                obstacle = "%s / %s" % (e["obstacle_closest"], e["obstacle_below"])
            print("| %s | %s | %.2f | %.2f× (%.2f–%.2f) | %s | %d | %.1f | %s | %s | %s |" % (
                robot, kind, 1e3 * volume, ratio, low, high,
                "%.1f" % worst if worst > 0 else "0 (all inside)", checked, clearance, circle, ev, obstacle))


if __name__ == "__main__":
    main()
