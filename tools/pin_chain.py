"""Shared pinocchio helpers for rangedik's dev scripts (not used at run time).

The Rust server computes kinematics itself; these helpers exist so that the fixtures, the example
goal streams and the capsule check are all computed by an independent library (pinocchio, PyPI
package `pin`) from the very same URDF files the server loads.

A *chain* is the path base_link -> ee_link in the URDF's kinematic tree. Its joints are the
actuated (non-fixed) joints on that path, in base -> tip order; joints on other branches are
not part of it and never appear in its q vectors or Jacobian columns.

Install: pip install pin numpy
"""

from __future__ import annotations

import math
import os
import sys

import numpy as np

try:
    import pinocchio as pin
except ImportError:  # pragma: no cover - message for humans
    sys.exit("pinocchio not found: pip install pin numpy")

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def repo_path(rel: str) -> str:
    return os.path.join(REPO, rel)


def load_model(urdf_path: str) -> "pin.Model":
    """Kinematic model only (no meshes are loaded)."""
    return pin.buildModelFromUrdf(urdf_path)


def body_frame_id(model: "pin.Model", link: str) -> int:
    """Frame id of a URDF link (pinocchio turns every link into a BODY frame)."""
    if not model.existFrame(link, pin.BODY):
        raise KeyError(f"link {link!r} not in model {model.name!r}")
    return model.getFrameId(link, pin.BODY)


def _ancestors(model: "pin.Model", jid: int) -> list[int]:
    """Joint ids from the universe (0) down to jid, inclusive."""
    out = []
    while jid != 0:
        out.append(jid)
        jid = model.parents[jid]
    out.append(0)
    return out[::-1]


class Chain:
    """The actuated joints between base_link and ee_link, base -> tip."""

    def __init__(self, model: "pin.Model", base_link: str, ee_link: str):
        self.model = model
        self.data = model.createData()
        self.base_link = base_link
        self.ee_link = ee_link
        self.base_fid = body_frame_id(model, base_link)
        self.ee_fid = body_frame_id(model, ee_link)
        base_j = model.frames[self.base_fid].parentJoint
        ee_path = _ancestors(model, model.frames[self.ee_fid].parentJoint)
        if base_j not in ee_path:
            raise ValueError(f"{base_link!r} is not an ancestor of {ee_link!r}")
        self.joint_ids = ee_path[ee_path.index(base_j) + 1:]
        self.joint_names = [model.names[j] for j in self.joint_ids]
        self.kinds = []
        for j in self.joint_ids:
            jm = model.joints[j]
            if jm.nv != 1:
                raise ValueError(f"joint {model.names[j]!r}: only 1-DoF joints are supported")
            short = jm.shortname()
            if jm.nq == 2:
                kind = "continuous"  # RUB*: q = (cos, sin)
            elif short.startswith("JointModelP"):
                kind = "prismatic"
            elif short.startswith("JointModelR"):
                kind = "revolute"
            else:
                raise ValueError(f"joint {model.names[j]!r}: unsupported {short}")
            self.kinds.append(kind)

    @property
    def n(self) -> int:
        return len(self.joint_ids)

    def limits(self) -> tuple[np.ndarray, np.ndarray]:
        """Position limits per chain joint; continuous joints get [-pi, pi]."""
        lo, hi = [], []
        for j, kind in zip(self.joint_ids, self.kinds):
            if kind == "continuous":
                lo.append(-math.pi)
                hi.append(math.pi)
            else:
                iq = self.model.joints[j].idx_q
                lo.append(float(self.model.lowerPositionLimit[iq]))
                hi.append(float(self.model.upperPositionLimit[iq]))
        return np.array(lo), np.array(hi)

    def full_q(self, q_chain) -> np.ndarray:
        """Pinocchio configuration vector: chain values set, every other joint at neutral."""
        q_chain = np.asarray(q_chain, dtype=float)
        assert q_chain.shape == (self.n,), (q_chain.shape, self.n)
        q = pin.neutral(self.model)
        for v, j, kind in zip(q_chain, self.joint_ids, self.kinds):
            iq = self.model.joints[j].idx_q
            if kind == "continuous":
                q[iq] = math.cos(v)
                q[iq + 1] = math.sin(v)
            else:
                q[iq] = v
        return q

    def _update(self, q_chain) -> np.ndarray:
        q = self.full_q(q_chain)
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        return q

    def oMbase(self) -> "pin.SE3":
        return self.data.oMf[self.base_fid]

    def link_pose(self, q_chain, link: str) -> "pin.SE3":
        """Pose of any link in base_link's frame (after setting q_chain)."""
        self._update(q_chain)
        return self.oMbase().actInv(self.data.oMf[body_frame_id(self.model, link)])

    def fk(self, q_chain) -> "pin.SE3":
        """Pose of ee_link in base_link's frame: oMbase^-1 * oMee."""
        self._update(q_chain)
        return self.oMbase().actInv(self.data.oMf[self.ee_fid])

    def jacobian(self, q_chain) -> np.ndarray:
        """6 x n geometric Jacobian at the ee_link origin, axes of base_link, linear rows first.

        Columns follow self.joint_names. Chain joints never move base_link, so rotating pinocchio's
        LOCAL_WORLD_ALIGNED frame Jacobian by R_base^T gives the Jacobian in base_link's frame.
        """
        q = self._update(q_chain)
        pin.computeJointJacobians(self.model, self.data, q)
        j_world = pin.getFrameJacobian(self.model, self.data, self.ee_fid,
                                       pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        rt = self.oMbase().rotation.T
        cols = [self.model.joints[j].idx_v for j in self.joint_ids]
        jb = j_world[:, cols]
        return np.vstack([rt @ jb[:3], rt @ jb[3:]])


def manipulability(jac: np.ndarray) -> tuple[float, str]:
    """Yoshikawa measure: sqrt(det(J J^T)) for n >= 6, else sqrt(det(J^T J)) ("JtJ")."""
    if jac.shape[1] >= 6:
        return math.sqrt(max(np.linalg.det(jac @ jac.T), 0.0)), "JJt"
    return math.sqrt(max(np.linalg.det(jac.T @ jac), 0.0)), "JtJ"


def quat_xyzw(rot: np.ndarray) -> list[float]:
    """Unit quaternion (x, y, z, w) of a rotation matrix, sign chosen so that w >= 0."""
    qv = pin.Quaternion(rot)
    qv.normalize()
    x, y, z, w = float(qv.x), float(qv.y), float(qv.z), float(qv.w)
    if w < 0.0:
        x, y, z, w = -x, -y, -z, -w
    return [x, y, z, w]


def load_robot_toml(rel_toml: str) -> dict:
    """Parse a config/robots/*.toml file (Python >= 3.11 ships tomllib)."""
    import tomllib

    path = repo_path(rel_toml)
    with open(path, "rb") as fh:
        cfg = tomllib.load(fh)
    cfg["_dir"] = os.path.dirname(path)
    cfg["_urdf_path"] = os.path.normpath(os.path.join(cfg["_dir"], cfg["urdf"]))
    return cfg
