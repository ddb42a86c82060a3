#!/usr/bin/env python3
"""Exact-DoF accuracy against smoothness: `rangedik eval` over pose-task tunings.

Runs the full evaluation (both robots, four applications, 10 seeds, Newton) once per tuning of
the pose tasks, with the tuning appended to copies of the shipped robot configs, and writes

  docs/tuning/tradeoff.csv   one row per tuning
  docs/tuning/tradeoff.svg   worst exact-DoF position error against the largest jerk change

The reference row ("authors") is the authors' pose Groove (c = 0.1, a2 = 10, weights 50 / 10);
jerk and movement are given relative to it, per application and robot, and the table keeps the
worst (largest) change. Usage, from the repository root after `cargo build --release`:

    python3 tools/accuracy_tradeoff.py [--binary target/release/rangedik] [--solver newton]

Needs matplotlib (tools/requirements.txt).
"""

import argparse
import collections
import csv
import math
import pathlib
import shutil
import subprocess
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent
ROBOTS = ["ur5", "sawyer"]


def pose(c, a2, wp=50.0, wr=10.0):
    return (
        f"[tasks.weights]\nposition = {wp}\nrotation = {wr}\n"
        f"[tasks.losses.position]\nc = {c}\na2 = {a2}\n"
        f"[tasks.losses.rotation]\nc = {c}\na2 = {a2}\n"
    )


# (label, family, appended TOML)
TUNINGS = [("authors", "reference", pose(0.1, 10.0))]
TUNINGS += [(f"weights ×{k}", "pose weights ×k", pose(0.1, 10.0, 50.0 * k, 10.0 * k))
            for k in (5, 10, 20, 40)]
TUNINGS += [(f"c {c}", "Groove spread c", pose(c, 10.0)) for c in (0.05, 0.02, 0.01, 0.005)]
TUNINGS += [(f"c 0.01, a2 {a2}", "c 0.01, polynomial a2", pose(0.01, float(a2)))
            for a2 in (30, 100, 300)]
CHOSEN = "c 0.01, a2 30"


def run(binary, solver, extra, out):
    with tempfile.TemporaryDirectory() as tmp:
        config = pathlib.Path(tmp) / "config"
        shutil.copytree(ROOT / "config", config)
        for robot in ROBOTS:
            with open(config / "robots" / f"{robot}.toml", "a") as f:
                f.write("\n" + extra)
        scenes = []
        for robot in ROBOTS:
            scenes += ["--scene", str(config / "eval" / f"{robot}.toml")]
        subprocess.run([binary, "eval", "--out", str(out), "--solver", solver, *scenes],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    runs = collections.defaultdict(list)
    with open(out / "runs.csv") as f:
        for r in csv.DictReader(f):
            if r["method"] == "rangedik":
                runs[(r["robot"], r["app"])].append(r)
    return runs


def mean(rows, key):
    values = [float(r[key]) for r in rows if r[key] != "NaN"]
    return sum(values) / len(values) if values else math.nan


def summary(runs, reference):
    worst = lambda key: max((m for m in (mean(rs, key) for rs in runs.values())
                             if not math.isnan(m)), default=math.nan)
    change = lambda key: max(mean(rs, key) / mean(reference[k], key) - 1.0
                             for k, rs in runs.items())
    every = [r for rs in runs.values() for r in rs]
    return {
        "worst_position_error_mm": 1e3 * worst("position_error"),
        "worst_rotation_error_mrad": 1e3 * worst("rotation_error"),
        "mean_jerk": mean(every, "jerk"),
        "worst_jerk_change_percent": 100.0 * change("jerk"),
        "worst_movement_change_percent": 100.0 * change("movement"),
        "exceeded": sum(int(r["exceeded"]) for r in every),
        "solve_p99_us": mean(every, "solve_us_p99"),
    }


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    families = collections.OrderedDict()
    for r in rows:
        families.setdefault(r["family"], []).append(r)
    for family, rs in families.items():
        x = [r["worst_jerk_change_percent"] for r in rs]
        y = [r["worst_position_error_mm"] for r in rs]
        ax.plot(x, y, marker="o", linestyle="-" if len(rs) > 1 else "", label=family)
        for r in rs:
            label = r["tuning"] + ("\n(default)" if r["tuning"] == CHOSEN else "")
            ax.annotate(label, (r["worst_jerk_change_percent"], r["worst_position_error_mm"]),
                        textcoords="offset points", xytext=(5, 3), fontsize=7)
    ax.axhline(0.02, color="grey", linestyle=":", linewidth=1)
    ax.text(ax.get_xlim()[0], 0.021, " target: 0.02 mm, jerk +10 %", fontsize=7, color="grey")
    ax.set_yscale("log")
    ax.axvline(10.0, color="grey", linestyle=":", linewidth=1)
    ax.set_xlabel("largest change of mean joint jerk against the authors' tuning,\n"
                  "over applications and robots (%)")
    ax.set_ylabel("worst per-application mean\nexact-DoF position error (mm)")
    ax.set_title("Pose-task tuning: accuracy against smoothness (rangedik eval, Newton)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--binary", default=str(ROOT / "target" / "release" / "rangedik"))
    parser.add_argument("--solver", default="newton")
    parser.add_argument("--out", default=str(ROOT / "docs" / "tuning"))
    args = parser.parse_args()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows, reference = [], None
    with tempfile.TemporaryDirectory() as tmp:
        for i, (label, family, extra) in enumerate(TUNINGS):
            runs = run(args.binary, args.solver, extra, pathlib.Path(tmp) / str(i))
            reference = reference or runs
            row = {"tuning": label, "family": family, **summary(runs, reference)}
            rows.append(row)
            print(", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}"
                            for k, v in row.items()), flush=True)
    with open(out / "tradeoff.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        for r in rows:
            writer.writerow({k: f"{v:.6g}" if isinstance(v, float) else v for k, v in r.items()})
    plot(rows, out / "tradeoff.svg")
    print(f"wrote {out / 'tradeoff.csv'} and {out / 'tradeoff.svg'}")


if __name__ == "__main__":
    main()
