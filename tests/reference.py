"""Independent numeric references for tests: plain numpy DH matrices and finite differences.

Nothing here uses derive's symbolic chain, so agreement is evidence, not an echo.
"""
from __future__ import annotations

import numpy as np
import sympy as sp

from derive.spec.serial import Pose, SerialSpec


def rot(axis: str, t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    if axis == "x":
        R = [[1, 0, 0], [0, c, -s], [0, s, c]]
    elif axis == "y":
        R = [[c, 0, s], [0, 1, 0], [-s, 0, c]]
    else:
        R = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    T = np.eye(4, dtype=np.result_type(t, float))
    T[:3, :3] = R
    return T


def trans(x: float, y: float, z: float) -> np.ndarray:
    T = np.eye(4, dtype=np.result_type(x, y, z, float))
    T[:3, 3] = (x, y, z)
    return T


def num(e: sp.Expr, params: dict) -> float:
    return float(sp.sympify(e).xreplace(params))


def pose_matrix(pose: Pose | None, params: dict) -> np.ndarray:
    if pose is None:
        return np.eye(4)
    x, y, z = (num(v, params) for v in pose.xyz)
    r, p, yw = (num(v, params) for v in pose.rpy)
    return trans(x, y, z) @ rot("z", yw) @ rot("y", p) @ rot("x", r)


def axis_transform(axis, kind: str, value: float) -> np.ndarray:
    """Rotation about (Rodrigues) or translation along the normalised ``axis`` by ``value``."""
    u = np.array([float(c) for c in axis])
    u /= np.linalg.norm(u)
    T = np.eye(4)
    if kind == "prismatic":
        T[:3, 3] = value * u
        return T
    K = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    T[:3, :3] = np.eye(3) + np.sin(value) * K + (1 - np.cos(value)) * K @ K
    return T


def urdf_frames(spec, q: np.ndarray) -> list[np.ndarray]:
    """A URDF chain's frames 0 (base link), child link of each moving joint, tip link: origin
    poses times axis motions, from the spec's raw joint data."""
    T = np.eye(4)
    frames = [T]
    for j, qi in zip(spec.joints, q):
        for pose in j.origins:
            T = T @ pose_matrix(pose, {})
        T = T @ axis_transform(j.axis, j.type, qi)
        frames.append(T)
    for pose in spec.tip_origins:
        T = T @ pose_matrix(pose, {})
    frames.append(T)
    return frames


def dh_frames(spec: SerialSpec, q: np.ndarray) -> list[np.ndarray]:
    """World poses of frames 0..N and the tool, straight from the DH definitions (or from the
    URDF joint data for a URDF chain)."""
    if spec.convention == "urdf":
        return urdf_frames(spec, q)
    params = spec.parameter_values()
    T = pose_matrix(spec.base, params)
    frames = [T]
    for j, qi in zip(spec.joints, q):
        a, alpha = num(j.a, params), num(j.alpha, params)
        off = num(j.offset, params)
        var = off - qi if j.flip else off + qi
        theta, d = (var, num(j.d, params)) if j.type == "revolute" else (num(j.theta, params), var)
        if spec.convention == "standard":
            A = rot("z", theta) @ trans(0, 0, d) @ trans(a, 0, 0) @ rot("x", alpha)
        else:
            A = rot("x", alpha) @ trans(a, 0, 0) @ rot("z", theta) @ trans(0, 0, d)
        T = T @ A
        frames.append(T)
    frames.append(T @ pose_matrix(spec.tool, params))
    return frames


def fk(spec: SerialSpec, q: np.ndarray) -> np.ndarray:
    return dh_frames(spec, q)[-1]


def fd_jacobian(spec: SerialSpec, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Central differences: linear rows from the tool origin, angular from dR R^T."""
    n = len(q)
    J = np.zeros((6, n))
    for k in range(n):
        dq = np.zeros(n)
        dq[k] = h
        Tp, Tm = fk(spec, q + dq), fk(spec, q - dq)
        J[:3, k] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        dR = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h)
        W = dR @ fk(spec, q)[:3, :3].T
        J[3:, k] = (W[2, 1], W[0, 2], W[1, 0])
    return J


def random_q(spec: SerialSpec, rng: np.random.Generator) -> np.ndarray:
    out = []
    for j in spec.joints:
        if j.qlim is not None:
            lo, hi = float(j.qlim[0]), float(j.qlim[1])
        else:
            lo, hi = (-np.pi, np.pi) if j.type == "revolute" else (-1.0, 1.0)
        out.append(rng.uniform(lo, hi))
    return np.array(out)
