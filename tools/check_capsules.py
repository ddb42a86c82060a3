#!/usr/bin/env python3
"""Check the self-collision capsules of the shipped robot configs against pinocchio FK.

Why: the capsules in config/robots/*.toml are hand-made. A capsule pair that is always closer
than min_distance (two links that touch by construction) makes the self-collision task
unsatisfiable and must be listed in skip_pairs; a start pose q0 that is already in collision is
a bad default. This script finds both, with an independent library (pinocchio).

How: from the repository root,

    pip install pin numpy
    python3 tools/check_capsules.py [config/robots/ur5.toml ...]   # default: every shipped robot

Pairs follow the Rust loader's rule: two capsule-bearing links are adjacent (never checked) when
one is the nearest capsule-bearing ancestor of the other in the URDF tree; every other pair is
checked unless it is in skip_pairs. Distances are surface to surface (segment-segment distance
minus both radii), with both segments in base_link's frame.
  1. At q0, every checked pair's distance is printed and must be >= min_distance + 0.01.
  2. Over N_RANDOM seeded uniform configurations within the URDF limits, the fraction of samples
     with distance < min_distance is printed per pair (skipped pairs too, for reference); a
     checked pair in collision in more than half the samples is flagged (it belongs in skip_pairs).
Exits 1 when a check fails.
"""

from __future__ import annotations

import itertools
import os
import sys
import xml.etree.ElementTree as ET

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from pin_chain import Chain, load_model, load_robot_toml  # noqa: E402

ROBOTS = ["config/robots/ur5.toml", "config/robots/sawyer.toml", "config/robots/panda.toml"]
N_RANDOM = 2000
SEED = 20240601
Q0_MARGIN = 0.01
FLAG_FRACTION = 0.5

TOP_KEYS = {"name", "urdf", "base_link", "ee_links", "q0", "acceleration_limits",
            "self_collision", "capsule"}
SC_KEYS = {"min_distance", "skip_pairs"}
CAPSULE_KEYS = {"link", "start", "end", "radius"}


def segment_distance(p1, q1, p2, q2) -> float:
    """Distance between segments [p1, q1] and [p2, q2] (Ericson, Real-Time Collision Detection 5.1.9)."""
    eps = 1e-15
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = d1 @ d1, d2 @ d2, d2 @ r
    if a <= eps and e <= eps:
        return float(np.linalg.norm(r))
    if a <= eps:
        s, t = 0.0, float(np.clip(f / e, 0.0, 1.0))
    else:
        c = d1 @ r
        if e <= eps:
            t, s = 0.0, float(np.clip(-c / a, 0.0, 1.0))
        else:
            b = d1 @ d2
            denom = a * e - b * b
            s = float(np.clip((b * f - c * e) / denom, 0.0, 1.0)) if denom > eps else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                t, s = 0.0, float(np.clip(-c / a, 0.0, 1.0))
            elif t > 1.0:
                t, s = 1.0, float(np.clip((b - c) / a, 0.0, 1.0))
    return float(np.linalg.norm((p1 + d1 * s) - (p2 + d2 * t)))


def link_parents(urdf_path: str) -> dict[str, str]:
    root = ET.parse(urdf_path).getroot()
    return {j.find("child").get("link"): j.find("parent").get("link") for j in root.findall("joint")}


def check_keys(cfg: dict, path: str) -> list[str]:
    errs = [f"{path}: unknown key {k!r}" for k in cfg if not k.startswith("_") and k not in TOP_KEYS]
    errs += [f"{path}: unknown key self_collision.{k}" for k in cfg.get("self_collision", {})
             if k not in SC_KEYS]
    for i, c in enumerate(cfg.get("capsule", [])):
        errs += [f"{path}: unknown key capsule[{i}].{k}" for k in c if k not in CAPSULE_KEYS]
    return errs


def check_robot(rel_toml: str) -> bool:
    cfg = load_robot_toml(rel_toml)
    ok = True
    print(f"== {cfg['name']} ({rel_toml})")
    for err in check_keys(cfg, rel_toml):
        print("  FAIL", err)
        ok = False
    if len(cfg["ee_links"]) != 1:
        raise SystemExit("check_capsules.py handles one end effector per robot")
    model = load_model(cfg["_urdf_path"])
    chain = Chain(model, cfg["base_link"], cfg["ee_links"][0])
    lo, hi = chain.limits()
    q0 = np.array(cfg["q0"], float)
    n = chain.n
    if q0.shape != (n,) or len(cfg["acceleration_limits"]) != n:
        print(f"  FAIL q0 / acceleration_limits must have {n} entries")
        return False
    if np.any(q0 < lo) or np.any(q0 > hi):
        print(f"  FAIL q0 outside the joint limits: {q0}")
        ok = False

    min_d = float(cfg["self_collision"]["min_distance"])
    skips = {frozenset(p) for p in cfg["self_collision"]["skip_pairs"]}
    caps = cfg["capsule"]
    cap_links = {c["link"] for c in caps}
    parents = link_parents(cfg["_urdf_path"])
    for p in skips:
        for link in p:
            if link not in cap_links:
                print(f"  FAIL skip pair names {link!r}, which has no capsule")
                ok = False

    def nearest_capsule_ancestor(link):
        link = parents.get(link)
        while link is not None and link not in cap_links:
            link = parents.get(link)
        return link

    adjacent = set()
    for link in cap_links:
        anc = nearest_capsule_ancestor(link)
        if anc is not None:
            adjacent.add(frozenset((link, anc)))
    pairs = []  # (capsule index a, capsule index b, kind)
    for i, j in itertools.combinations(range(len(caps)), 2):
        la, lb = caps[i]["link"], caps[j]["link"]
        key = frozenset((la, lb))
        if la == lb or key in adjacent:
            continue
        pairs.append((i, j, "skip" if key in skips else "check"))
    print(f"  {len(caps)} capsules, {len(adjacent)} adjacent pairs auto-skipped: "
          + ", ".join("/".join(sorted(p)) for p in sorted(adjacent, key=sorted)))

    def world_segments(q):
        segs = []
        for c in caps:
            pose = chain.link_pose(q, c["link"])
            segs.append((pose.act(np.array(c["start"], float)), pose.act(np.array(c["end"], float))))
        return segs

    def distances(q):
        segs = world_segments(q)
        return [segment_distance(*segs[i], *segs[j]) - caps[i]["radius"] - caps[j]["radius"]
                for i, j, _ in pairs]

    d0 = distances(q0)
    print(f"  at q0 = {[float(v) for v in q0]} (need >= {min_d + Q0_MARGIN:.3f} on checked pairs):")
    for (i, j, kind), d in sorted(zip(pairs, d0), key=lambda x: x[1]):
        bad = kind == "check" and d < min_d + Q0_MARGIN
        ok &= not bad
        print(f"    {'FAIL ' if bad else '     '}{caps[i]['link']:>16} / {caps[j]['link']:<16} "
              f"{d:8.4f}{'  (skipped)' if kind == 'skip' else ''}")

    rng = np.random.default_rng(SEED)
    hits = np.zeros(len(pairs))
    for _ in range(N_RANDOM):
        hits += np.array(distances(rng.uniform(lo, hi))) < min_d
    frac = hits / N_RANDOM
    print(f"  over {N_RANDOM} random configurations, fraction with distance < {min_d}:")
    for (i, j, kind), f in sorted(zip(pairs, frac), key=lambda x: -x[1]):
        flag = kind == "check" and f > FLAG_FRACTION
        ok &= not flag
        print(f"    {'FLAG ' if flag else '     '}{caps[i]['link']:>16} / {caps[j]['link']:<16} "
              f"{f:7.3f}{'  (skipped)' if kind == 'skip' else ''}")
    print(f"  {'OK' if ok else 'FAILED'}")
    return ok


def main(argv):
    results = [check_robot(p) for p in (argv or ROBOTS)]
    sys.exit(0 if all(results) else 1)


if __name__ == "__main__":
    main(sys.argv[1:])
