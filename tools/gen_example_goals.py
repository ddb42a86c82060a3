#!/usr/bin/env python3
"""Generate the example goal streams config/examples/<robot>_circle.csv.

Why: a ready-made, reproducible goal stream to feed the IK server (demos, examples, end-to-end
tests): the end effector traces a circle while its orientation stays fixed, with tolerances that
leave the solver room in z and in rotation.

How: from the repository root,

    pip install pin numpy
    python3 tools/gen_example_goals.py

For each robot (ur5, sawyer) it reads config/robots/<robot>.toml, computes with pinocchio the pose
(p0, R0) of the first ee_link in base_link's frame at the config's q0, and writes 10 s at 30 Hz:
t = k/30 (k = 0..299, printed to 6 decimals), a 0.1 m circle in base_link's y-z plane centred at
p0 - (0, 0.1, 0), so the first goal is exactly p0; theta = 2 pi t / 5 (one turn per 5 s, theta from
the printed t); (y, z) = centre + 0.1 (cos theta, sin theta); x = p0.x; orientation R0 as a unit
quaternion (x, y, z, w) with w >= 0. Columns:
t,x,y,z,qx,qy,qz,qw,tol_x,tol_y,tol_z,tol_rx,tol_ry,tol_rz with tolerances 0.02,0.02,0.05 (m) and
0.2,0.2,0.2 (rad) on every row.
"""

from __future__ import annotations

import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from pin_chain import Chain, load_model, load_robot_toml, quat_xyzw, repo_path  # noqa: E402

ROBOTS = ["ur5", "sawyer"]
RATE_HZ = 30
N_ROWS = 300  # 10 s
RADIUS = 0.1
PERIOD_S = 5.0
TOLERANCES = "0.02,0.02,0.05,0.2,0.2,0.2"
HEADER = "t,x,y,z,qx,qy,qz,qw,tol_x,tol_y,tol_z,tol_rx,tol_ry,tol_rz"


def write_circle(robot: str) -> None:
    cfg = load_robot_toml(f"config/robots/{robot}.toml")
    chain = Chain(load_model(cfg["_urdf_path"]), cfg["base_link"], cfg["ee_links"][0])
    pose = chain.fk(cfg["q0"])
    p0 = np.array(pose.translation)
    # Snap round-off (|v| < 1e-12, e.g. UR5's exact (-0.7071, 0.7071, 0, 0)) to 0 for readability.
    quat = [0.0 if abs(v) < 1e-12 else v for v in quat_xyzw(pose.rotation)]
    centre = p0 - np.array([0.0, RADIUS, 0.0])
    rows = [HEADER]
    for k in range(N_ROWS):
        t = round(k / RATE_HZ, 6)
        theta = 2.0 * math.pi * t / PERIOD_S
        x = float(p0[0])
        y = float(centre[1] + RADIUS * math.cos(theta))
        z = float(centre[2] + RADIUS * math.sin(theta))
        rows.append(",".join([f"{t:.6f}", repr(x), repr(y), repr(z)] + [repr(v) for v in quat])
                    + "," + TOLERANCES)
    dest = repo_path(f"config/examples/{robot}_circle.csv")
    os.makedirs(os.path.dirname(dest), exist_ok=True)
    with open(dest, "w") as fh:
        fh.write("\n".join(rows) + "\n")
    print(f"{os.path.relpath(dest, repo_path('.'))}: {N_ROWS} rows, p0 = {p0.tolist()}, "
          f"quaternion xyzw = {quat}")


def main() -> None:
    for robot in ROBOTS:
        write_circle(robot)


if __name__ == "__main__":
    main()
