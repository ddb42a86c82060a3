#!/usr/bin/env python3
"""Generate the forward-kinematics reference fixtures in tests/fixtures/fk_*.json.

Why: rangedik computes FK, the geometric Jacobian and manipulability itself (Rust, nalgebra).
Its tests compare those against numbers from an independent library, pinocchio, computed from
the very URDF files the server ships (config/robots/*.urdf) and a third-party-style test URDF
(tests/data/third_party_arm.urdf, two chains that share their first two joints).

How: from the repository root,

    pip install pin numpy          # pinocchio's PyPI package is `pin`
    python3 tools/gen_fk_fixtures.py

It rewrites every tests/fixtures/fk_<name>.json. The samples are seeded (one fixed seed per file),
so a re-run with the same pinocchio gives the same files; only "generator" names the version.
Before writing, every sample is cross-checked against a small NumPy implementation of the URDF
spec (origins, rpy, normalised axes, default axis) that does not use pinocchio, to 1e-12.

Per file: {"generator", "urdf" (repo-relative), "base_link", "ee_link", "joint_names" (actuated
joints of this chain, base -> tip), ["manipulability_kind": "JtJ" when n < 6], "samples": [{"q",
"position", "quaternion" (x, y, z, w; w >= 0), "rotation" (row-major 3x3), "jacobian" (6 x n,
linear rows first, base_link axes, at the ee_link origin), "manipulability"}]}.
q: radians (revolute, continuous) or metres (prismatic), one per joint_names entry; samples are
uniform within the URDF limits ([-pi, pi] for continuous joints). The first sample of each shipped
robot is the reference configuration of shared/ROBOT_FACTS.md.
"""

from __future__ import annotations

import json
import math
import os
import sys
import xml.etree.ElementTree as ET

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from pin_chain import Chain, load_model, manipulability, pin, quat_xyzw, repo_path  # noqa: E402

N_SAMPLES = 32
PI = math.pi

# name, urdf (repo-relative), base_link, ee_link, seed, first sample (None: none imposed)
FIXTURES = [
    ("ur5", "config/robots/ur5.urdf", "base_link", "tool0", 1001,
     [0.0, -PI / 2, PI / 2, -PI / 2, -PI / 2, 0.0]),
    ("sawyer", "config/robots/sawyer.urdf", "base_link", "right_hand", 1002, [0.0] * 7),
    ("panda", "config/robots/panda.urdf", "panda_link0", "panda_link8", 1003,
     [0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0]),
    ("third_party_left", "tests/data/third_party_arm.urdf", "base_link", "left_tool", 1004, None),
    ("third_party_right", "tests/data/third_party_arm.urdf", "base_link", "right_tool", 1005, None),
]


# ---------------------------------------------------------------- independent URDF check (NumPy)
def _vec(text, default):
    return np.array([float(t) for t in text.split()]) if text is not None else np.array(default, float)


def _rpy(r, p, y):
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def _axis_angle(u, t):
    k = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    return np.eye(3) + math.sin(t) * k + (1 - math.cos(t)) * (k @ k)


def xml_chain(urdf_path, base, ee):
    """Joints (dicts) on the path base -> ee, read straight from the XML."""
    root = ET.parse(urdf_path).getroot()
    by_child = {}
    for j in root.findall("joint"):
        o = j.find("origin")
        a = j.find("axis")
        axis = _vec(a.get("xyz") if a is not None else None, [1, 0, 0])
        by_child[j.find("child").get("link")] = {
            "name": j.get("name"), "type": j.get("type"), "parent": j.find("parent").get("link"),
            "xyz": _vec(o.get("xyz") if o is not None else None, [0, 0, 0]),
            "rpy": _vec(o.get("rpy") if o is not None else None, [0, 0, 0]),
            "axis": axis / np.linalg.norm(axis),
        }
    path, link = [], ee
    while link != base:
        j = by_child[link]
        path.append(j)
        link = j["parent"]
    return path[::-1]


def xml_fk_jac(path, q):
    """Pose of ee in base and the 6 x n geometric Jacobian, from the XML joints alone."""
    rot, pos = np.eye(3), np.zeros(3)
    cols, k = [], 0
    for j in path:
        pos = pos + rot @ j["xyz"]
        rot = rot @ _rpy(*j["rpy"])
        if j["type"] == "fixed":
            continue
        z = rot @ j["axis"]
        cols.append((j["type"], z, pos.copy()))
        if j["type"] == "prismatic":
            pos = pos + z * q[k]
        else:
            rot = rot @ _axis_angle(j["axis"], q[k])
        k += 1
    jac = np.zeros((6, len(cols)))
    for c, (kind, z, p) in enumerate(cols):
        if kind == "prismatic":
            jac[:3, c] = z
        else:
            jac[:3, c] = np.cross(z, pos - p)
            jac[3:, c] = z
    return pos, rot, jac


# ---------------------------------------------------------------------------------- generation
def make_fixture(name, urdf_rel, base, ee, seed, first):
    urdf_path = repo_path(urdf_rel)
    chain = Chain(load_model(urdf_path), base, ee)
    path = xml_chain(urdf_path, base, ee)
    xml_names = [j["name"] for j in path if j["type"] != "fixed"]
    assert xml_names == chain.joint_names, (xml_names, chain.joint_names)

    lo, hi = chain.limits()
    rng = np.random.default_rng(seed)
    qs = [np.array(first, float)] if first is not None else []
    while len(qs) < N_SAMPLES:
        qs.append(rng.uniform(lo, hi))

    samples, kinds = [], set()
    for q in qs:
        assert np.all(q >= lo) and np.all(q <= hi), q
        pose = chain.fk(q)
        jac = chain.jacobian(q)
        m, kind = manipulability(jac)
        kinds.add(kind)
        p_x, r_x, j_x = xml_fk_jac(path, q)
        err = max(np.abs(p_x - pose.translation).max(), np.abs(r_x - pose.rotation).max(),
                  np.abs(j_x - jac).max())
        assert err < 1e-12, f"{name}: pinocchio and the XML check disagree by {err:g} at q={q}"
        samples.append({
            "q": [float(v) for v in q],
            "position": [float(v) for v in pose.translation],
            "quaternion": quat_xyzw(pose.rotation),
            "rotation": [[float(v) for v in row] for row in pose.rotation],
            "jacobian": [[float(v) for v in row] for row in jac],
            "manipulability": float(m),
        })
    out = {
        "generator": f"pinocchio {pin.__version__}",
        "urdf": urdf_rel,
        "base_link": base,
        "ee_link": ee,
        "joint_names": chain.joint_names,
    }
    if kinds == {"JtJ"}:
        out["manipulability_kind"] = "JtJ"
    out["samples"] = samples
    dest = repo_path(f"tests/fixtures/fk_{name}.json")
    os.makedirs(os.path.dirname(dest), exist_ok=True)
    with open(dest, "w") as fh:
        json.dump(out, fh, indent=1)
        fh.write("\n")
    s0 = samples[0]
    print(f"{os.path.relpath(dest, repo_path('.'))}: {len(samples)} samples, n={chain.n} "
          f"{chain.joint_names}, sample 0 position {s0['position']} m={s0['manipulability']:.9g}")


def main():
    for fx in FIXTURES:
        make_fixture(*fx)


if __name__ == "__main__":
    main()
