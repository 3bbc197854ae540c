"""Independent references for ``derive verify`` of the inverse-kinematics functions.

Each is computed from the compiled Jacobian (C, gcc, double) with numpy's own linear
algebra: ``solve``, ``pinv`` and ``lstsq`` for the rates, the normal equations
(J^T J + lambda^2 I) qdot = J^T v for damped least squares, the projector I - J^+ J for the
null-space rates, central differences of the objectives for the gradients, and a numpy CLIK
step for ``clik_step`` (quaternions by the eigenvector of Davenport's matrix, not by the
branches of the emitted code).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from derive.analysis.ik import joint_limits_objective, model_tasks
from derive.codegen.checks import Oracle
from derive.kinematics.serial import SerialModel

FD_STEP = 6e-6
COND_MAX = 1e4        # skip configurations this close to a singularity


def _jt(call, inputs, n, rows):
    return call("jacobian", {"q": inputs["q"]})[0].reshape(6, n)[list(rows), :]


def _ok(Jt) -> bool:
    s = np.linalg.svd(Jt, compute_uv=False)
    return s[-1] > 0 and s[0] / s[-1] < COND_MAX


def _quaternion(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (eta, eps) of R: the dominant eigenvector of Davenport's K matrix."""
    Kd = np.array([
        [R[0, 0] + R[1, 1] + R[2, 2], R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]],
        [R[2, 1] - R[1, 2], R[0, 0] - R[1, 1] - R[2, 2], R[0, 1] + R[1, 0], R[0, 2] + R[2, 0]],
        [R[0, 2] - R[2, 0], R[0, 1] + R[1, 0], R[1, 1] - R[0, 0] - R[2, 2], R[1, 2] + R[2, 1]],
        [R[1, 0] - R[0, 1], R[0, 2] + R[2, 0], R[1, 2] + R[2, 1], R[2, 2] - R[0, 0] - R[1, 1]]])
    w, v = np.linalg.eigh(Kd / 3.0)
    return v[:, np.argmax(w)]


def _rotation(Q: np.ndarray) -> np.ndarray:
    eta, eps = Q[0], Q[1:]
    S = np.array([[0, -eps[2], eps[1]], [eps[2], 0, -eps[0]], [-eps[1], eps[0], 0]])
    return (eta * eta - eps @ eps) * np.eye(3) + 2 * np.outer(eps, eps) + 2 * eta * S


def _zyz(R: np.ndarray) -> np.ndarray:
    return np.array([np.arctan2(R[1, 2], R[0, 2]),
                     np.arctan2(np.hypot(R[0, 2], R[1, 2]), R[2, 2]),
                     np.arctan2(R[2, 1], -R[2, 0])])


def _zyz_rate_matrix(phi: np.ndarray) -> np.ndarray:
    a, b = phi[0], phi[1]
    return np.array([[0, -np.sin(a), np.cos(a) * np.sin(b)],
                     [0, np.cos(a), np.sin(a) * np.sin(b)], [1, 0, np.cos(b)]])


def clik_reference(inputs, call, n: int, rows) -> list[np.ndarray] | None:
    """A numpy CLIK step (seed 004) at ``inputs``; None near singularities."""
    q, qd = inputs["q"], inputs["qd"]
    scheme, orient = int(inputs["scheme"][0]), int(inputs["orientation"][0])
    dt = float(inputs["dt"][0])
    K, KD, v_d, a_d = inputs["K"], inputs["KD"], inputs["v_d"], inputs["a_d"]
    T = call("fk", {"q": q})[0].reshape(4, 4)
    J = call("jacobian", {"q": q})[0].reshape(6, n)
    Jt = J[list(rows), :]
    if not _ok(Jt):
        return None
    R = T[:3, :3]
    Qd = inputs["pose_d"][3:] / np.linalg.norm(inputs["pose_d"][3:])
    Rd = _rotation(Qd)
    e = np.zeros(6)
    e[:3] = inputs["pose_d"][:3] - T[:3, 3]
    v = J @ qd
    rate = v_d.copy()          # desired velocity in twist terms (orientation: w)
    acc_d = a_d.copy()
    if orient == 0:
        # angle-axis: r sin(theta) of R_d R^T, from its skew part
        D = Rd @ R.T
        e[3:] = 0.5 * np.array([D[2, 1] - D[1, 2], D[0, 2] - D[2, 0], D[1, 0] - D[0, 1]])
        L = -0.5 * sum(_skew(Rd[:, k]) @ _skew(R[:, k]) for k in range(3))
        if np.linalg.cond(L) > COND_MAX:
            return None
        w_star = np.linalg.solve(L, L.T @ v_d[3:] + K[3:] * e[3:])
    elif orient == 1:
        Q = _quaternion(R)
        Q = Q if Q @ Qd >= 0 else -Q
        e[3:] = Q[0] * Qd[1:] - Qd[0] * Q[1:] - np.cross(Qd[1:], Q[1:])
        w_star = v_d[3:] + K[3:] * e[3:]
    else:
        phi, phi_d = _zyz(R), _zyz(Rd)
        if abs(np.sin(phi[1])) < 1e-3:
            return None
        e[3:] = (phi_d - phi + np.pi) % (2 * np.pi) - np.pi
        Tm = _zyz_rate_matrix(phi)
        w_star = Tm @ (v_d[3:] + K[3:] * e[3:])
    if scheme == 1:
        g = K * e
        if orient == 2:
            g[3:] = np.linalg.solve(_zyz_rate_matrix(_zyz(R)).T, g[3:])
        x = Jt.T @ g[list(rows)]
        return [q + x * dt, x, e]
    if scheme == 0:
        target = np.concatenate([v_d[:3] + K[:3] * e[:3], w_star])
        bias = np.zeros(6)
    else:
        if orient == 2:
            phi = _zyz(R)
            Tm = _zyz_rate_matrix(phi)
            phid = np.linalg.solve(Tm, v[3:])
            # d/dt T(phi) by central differences along phidot (an independent route)
            h = 1e-6
            Tdot = (_zyz_rate_matrix(phi + h * phid) - _zyz_rate_matrix(phi - h * phid)) / (2 * h)
            ang = Tm @ (acc_d[3:] + KD[3:] * (rate[3:] - phid) + K[3:] * e[3:]) + Tdot @ phid
        else:
            ang = acc_d[3:] + KD[3:] * (rate[3:] - v[3:]) + K[3:] * e[3:]
        lin = acc_d[:3] + KD[:3] * (rate[:3] - v[:3]) + K[:3] * e[:3]
        target = np.concatenate([lin, ang])
        bias = call("jacobian_dot_qdot", {"q": q, "qd": qd})[0]
    y = (target - bias)[list(rows)]
    P = np.linalg.pinv(Jt)
    x = P @ y + (np.eye(n) - P @ Jt) @ inputs["qdot_a"]
    if scheme == 2:
        return [q + qd * dt, qd + x * dt, e]
    return [q + x * dt, x, e]


def _skew(a):
    return np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])


def oracles(model: SerialModel) -> list[Oracle]:
    n = model.n
    out: list[Oracle] = []
    w = joint_limits_objective(model)
    if w is not None:
        import sympy as sp
        f = sp.lambdify([model.q], w, modules="numpy")

        def jl(inputs, call):
            q = inputs["q"]
            return [np.array([(f(q + FD_STEP * d) - f(q - FD_STEP * d)) / (2 * FD_STEP)
                              for d in np.eye(n)])]
        out.append(Oracle("joint_limits_gradient", "central differences of w(q)", jl,
                          1e-8, 1e-6))
    for k, (name, rows, _) in enumerate(model_tasks(model)):
        sfx = "" if k == 0 else f"_{name}"
        m = len(rows)

        def task(inputs, call, rows=rows):
            Jt = _jt(call, inputs, n, rows)
            return Jt, inputs["twist"][list(rows)]

        def inverse(inputs, call, task=task):
            Jt, v = task(inputs, call)
            return [np.linalg.solve(Jt, v)] if _ok(Jt) else None

        def pinv(inputs, call, task=task):
            Jt, v = task(inputs, call)
            return [np.linalg.pinv(Jt) @ v] if _ok(Jt) else None

        def lstsq(inputs, call, task=task):
            Jt, v = task(inputs, call)
            return [np.linalg.lstsq(Jt, v, rcond=None)[0]] if _ok(Jt) else None

        def dls(inputs, call, task=task):
            Jt, v = task(inputs, call)
            lam = float(inputs["lambda"][0])
            return [np.linalg.solve(Jt.T @ Jt + lam * lam * np.eye(n), Jt.T @ v)]

        def nullspace(inputs, call, task=task):
            Jt, v = task(inputs, call)
            if not _ok(Jt):
                return None
            P = np.linalg.pinv(Jt)
            return [P @ v + (np.eye(n) - P @ Jt) @ inputs["qdot_a"]]

        def manip(inputs, call, rows=rows):
            q = inputs["q"]
            if not _ok(_jt(call, inputs, n, rows)):
                return None

            def w(x):
                Jt = _jt(call, {"q": x}, n, rows)
                return np.sqrt(np.linalg.det(Jt @ Jt.T))
            return [np.array([(w(q + FD_STEP * d) - w(q - FD_STEP * d)) / (2 * FD_STEP)
                              for d in np.eye(n)])]

        def clik(inputs, call, rows=rows):
            return clik_reference(inputs, call, n, rows)

        if m == n:
            out.append(Oracle("rates_inverse" + sfx, "numpy solve of the C Jacobian", inverse,
                              1e-9, 1e-9))
        if m <= n:
            out.append(Oracle("rates_pinv" + sfx, "numpy pinv of the C Jacobian", pinv,
                              1e-9, 1e-9))
            out.append(Oracle("rates_pinv" + sfx, "numpy lstsq of the C Jacobian", lstsq,
                              1e-9, 1e-9))
            out.append(Oracle("rates_nullspace" + sfx, "J+ v + (I - J+ J) qdot_a (numpy pinv)",
                              nullspace, 1e-9, 1e-9))
            out.append(Oracle("manipulability_gradient" + sfx,
                              "central differences of sqrt(det(J_t J_t^T))", manip, 1e-7, 1e-6))
            out.append(Oracle("clik_step" + sfx, "numpy CLIK step", clik, 1e-8, 1e-8))
        out.append(Oracle("rates_dls" + sfx, "normal equations (J^T J + lambda^2 I) qdot = "
                          "J^T v", dls, 1e-9, 1e-9))
    # the *_tol twins compute the same result where their tol passes the configuration
    # (verify draws tol below the rank ratio of every configuration it compares)
    twins = [dataclasses.replace(o, function=o.function + "_tol") for o in out
             for sfx in [_suffix(o.function, model)]
             if o.function[:len(o.function) - len(sfx)] in TWINNED]
    return out + twins


TWINNED = ("rates_inverse", "rates_pinv", "rates_dls", "rates_nullspace",
           "manipulability_gradient")


def _suffix(function: str, model: SerialModel) -> str:
    for k, (name, _, _) in enumerate(model_tasks(model)):
        sfx = "" if k == 0 else f"_{name}"
        if sfx and function.endswith(sfx):
            return sfx
    return ""
