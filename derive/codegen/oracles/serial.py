"""Independent oracles for the serial-kinematics functions.

* casadi: an FK built here straight from the DH table or the URDF joints (casadi SX, nothing from
  derive's symbolic chain), differentiated by casadi's AD into J, the tool-frame J, the
  analytical Jacobians (from atan2 Euler angles) and J-dot q-dot;
* central finite differences of the compiled FK (J) and of the compiled J (J-dot q-dot);
* complex-step differences of the emitted Python FK (J).
"""
from __future__ import annotations

import numpy as np
import sympy as sp

from derive.codegen.checks import Caller, Inputs, Oracle
from derive.kinematics.serial import SerialModel
from derive.spec.serial import Pose, SerialSpec

FD_STEP = 6e-6


def _num(e: sp.Expr, params: dict) -> float:
    return float(sp.sympify(e).xreplace(params))


class CasadiChain:
    """FK of a DH table in casadi SX, and its derivatives by AD."""

    def __init__(self, spec: SerialSpec) -> None:
        import casadi as ca
        self.ca = ca
        n = spec.n
        params = spec.parameter_values()
        q = ca.SX.sym("q", n)
        qd = ca.SX.sym("qd", n)
        T = self._pose(spec.base, params)
        axes = []                         # each joint's axis in the base frame (0 if prismatic)
        if spec.convention == "urdf":
            T, axes = self._urdf_chain(spec, q)
        for i, j in enumerate(spec.joints if spec.convention != "urdf" else ()):
            var = _num(j.offset, params) + (-q[i] if j.flip else q[i])
            if j.type == "revolute":
                theta, d = var, _num(j.d, params)
            else:
                theta, d = _num(j.theta, params), var
            a, alpha = _num(j.a, params), _num(j.alpha, params)
            if spec.convention == "standard":
                before, A = T, (self._rz(theta) @ self._tr(0, 0, d) @ self._tr(a, 0, 0)
                                @ self._rx(alpha))
            else:
                before = T @ self._rx(alpha) @ self._tr(a, 0, 0)
                A = self._rx(alpha) @ self._tr(a, 0, 0) @ self._rz(theta) @ self._tr(0, 0, d)
            sign = -1 if j.flip else 1
            axes.append(sign * before[:3, 2] if j.type == "revolute" else ca.SX.zeros(3))
            T = T @ A
        T = T @ self._pose(spec.tool, params)
        R, p = T[:3, :3], T[:3, 3]
        Jv = ca.jacobian(p, q)
        dR = ca.jacobian(ca.vec(R), q)                      # column-major vec(R)
        cols = []
        for k in range(n):
            W = ca.reshape(dR[:, k], 3, 3) @ R.T            # skew(w_k)
            cols.append(ca.vertcat(W[2, 1], W[0, 2], W[1, 0]))
        Jw = ca.horzcat(*cols)
        J = ca.vertcat(Jv, Jw)
        Rt = ca.diagcat(R.T, R.T)
        zyz = ca.vertcat(ca.atan2(R[1, 2], R[0, 2]),
                         ca.atan2(ca.sqrt(R[0, 2] ** 2 + R[1, 2] ** 2), R[2, 2]),
                         ca.atan2(R[2, 1], -R[2, 0]))
        rpy = ca.vertcat(ca.atan2(R[2, 1], R[2, 2]),
                         ca.atan2(-R[2, 0], ca.sqrt(R[0, 0] ** 2 + R[1, 0] ** 2)),
                         ca.atan2(R[1, 0], R[0, 0]))
        self.functions = {
            "fk": ca.Function("fk", [q], [T]),
            "jacobian": ca.Function("J", [q], [J]),
            "jacobian_tool": ca.Function("Jt", [q], [Rt @ J]),
            "analytical_jacobian_zyz": ca.Function("Jz", [q], [ca.vertcat(
                Jv, ca.jacobian(zyz, q))]),
            "analytical_jacobian_rpy": ca.Function("Jr", [q], [ca.vertcat(
                Jv, ca.jacobian(rpy, q))]),
            "jacobian_dot_qdot": ca.Function("Jdqd", [q, qd], [ca.jtimes(J @ qd, q, qd)]),
        }
        # the textbook construction (AD for v, joint axes for w): what a casadi user writes
        self.geometric_jacobian = ca.Function("J", [q], [ca.vertcat(Jv, ca.horzcat(*axes))])
        self.sin_beta = ca.Function("sb", [q], [ca.sqrt(R[0, 2] ** 2 + R[1, 2] ** 2)])
        self.cos_pitch = ca.Function("cp", [q], [ca.sqrt(R[0, 0] ** 2 + R[1, 0] ** 2)])

    def _urdf_chain(self, spec, q):
        """URDF semantics: each joint's <origin> (translation, then R = Rz(y) Ry(p) Rx(r)),
        then a rotation about, or translation along, its unit <axis>."""
        ca = self.ca
        T = ca.SX.eye(4)
        axes = []
        for i, j in enumerate(spec.joints):
            for pose in j.origins:
                T = T @ self._pose(pose, {})
            axis = np.array([float(v) for v in j.axis])
            axis = axis / np.linalg.norm(axis)
            if j.type == "revolute":
                axes.append(T[:3, :3] @ ca.DM(axis))
                K = ca.DM([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]],
                           [-axis[1], axis[0], 0]])
                R = ca.DM.eye(3) + ca.sin(q[i]) * K + (1 - ca.cos(q[i])) * (K @ K)
                M = ca.SX.eye(4)
                M[:3, :3] = R
            else:
                axes.append(ca.SX.zeros(3))
                M = self._tr(*(q[i] * float(a) for a in axis))
            T = T @ M
        for pose in spec.tip_origins:
            T = T @ self._pose(pose, {})
        return T, axes

    def _rz(self, t):
        ca = self.ca
        c, s = ca.cos(t), ca.sin(t)
        return ca.vertcat(ca.horzcat(c, -s, 0, 0), ca.horzcat(s, c, 0, 0),
                          ca.horzcat(0, 0, 1, 0), ca.horzcat(0, 0, 0, 1))

    def _ry(self, t):
        ca = self.ca
        c, s = ca.cos(t), ca.sin(t)
        return ca.vertcat(ca.horzcat(c, 0, s, 0), ca.horzcat(0, 1, 0, 0),
                          ca.horzcat(-s, 0, c, 0), ca.horzcat(0, 0, 0, 1))

    def _rx(self, t):
        ca = self.ca
        c, s = ca.cos(t), ca.sin(t)
        return ca.vertcat(ca.horzcat(1, 0, 0, 0), ca.horzcat(0, c, -s, 0),
                          ca.horzcat(0, s, c, 0), ca.horzcat(0, 0, 0, 1))

    def _tr(self, x, y, z):
        ca = self.ca
        return ca.vertcat(ca.horzcat(1, 0, 0, x), ca.horzcat(0, 1, 0, y),
                          ca.horzcat(0, 0, 1, z), ca.horzcat(0, 0, 0, 1))

    def _pose(self, pose: Pose | None, params: dict):
        if pose is None:
            return self.ca.SX.eye(4)
        x, y, z = (_num(v, params) for v in pose.xyz)
        r, p, yw = (_num(v, params) for v in pose.rpy)
        return self._tr(x, y, z) @ self._rz(yw) @ self._ry(p) @ self._rx(r)

    def evaluate(self, name: str, *args: np.ndarray) -> np.ndarray:
        """Row-major flat values, like the C arrays."""
        return np.array(self.functions[name](*args)).ravel(order="C")


def fd_jacobian(call: Caller, q: np.ndarray) -> np.ndarray:
    n = len(q)
    J = np.zeros((6, n))
    R = call("fk", {"q": q})[0].reshape(4, 4)[:3, :3]
    for k in range(n):
        h = FD_STEP * max(1.0, abs(q[k]))
        dq = np.zeros(n)
        dq[k] = h
        Tp = call("fk", {"q": q + dq})[0].reshape(4, 4)
        Tm = call("fk", {"q": q - dq})[0].reshape(4, 4)
        J[:3, k] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        W = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ R.T
        J[3:, k] = (W[2, 1], W[0, 2], W[1, 0])
    return J


def _complex_step_jacobian(python_fk, q: np.ndarray) -> np.ndarray:
    n = len(q)
    h = 1e-30
    J = np.zeros((6, n))
    R = np.real(python_fk(q.astype(complex)))[:3, :3]
    for k in range(n):
        z = q.astype(complex)
        z[k] += 1j * h
        dT = np.imag(python_fk(z)) / h
        J[:3, k] = dT[:3, 3]
        W = dT[:3, :3] @ R.T
        J[3:, k] = (W[2, 1], W[0, 2], W[1, 0])
    return J


_CHAINS: list = [None, None]          # [spec, its CasadiChain]: the verification in progress


def casadi_chain(spec: SerialSpec) -> CasadiChain:
    """``CasadiChain(spec)``, built once per spec (the kinematics and the statics oracles
    both take it); only the last spec is kept."""
    if _CHAINS[0] is not spec:
        _CHAINS[:] = [spec, CasadiChain(spec)]
    return _CHAINS[1]


def oracles(model: SerialModel, python_module: dict | None = None) -> list[Oracle]:
    chain = casadi_chain(model.spec)
    names = set(chain.functions)
    out: list[Oracle] = []

    def ad(name: str):
        def ref(inputs: Inputs, call: Caller):
            args = [inputs["q"]] + ([inputs["qd"]] if name == "jacobian_dot_qdot" else [])
            if name == "analytical_jacobian_zyz" and float(chain.sin_beta(inputs["q"])) < 0.05:
                return None
            if name == "analytical_jacobian_rpy" and float(chain.cos_pitch(inputs["q"])) < 0.05:
                return None
            return [chain.evaluate(name, *args)]
        return ref

    for name in sorted(names):
        out.append(Oracle(name, "casadi AD of an FK built from the spec", ad(name),
                          atol=1e-10, rtol=1e-9))

    def fd_j(inputs: Inputs, call: Caller):
        return [fd_jacobian(call, inputs["q"]).ravel()]

    def fd_jdqd(inputs: Inputs, call: Caller):
        q, qd = inputs["q"], inputs["qd"]
        h = FD_STEP
        Jp = call("jacobian", {"q": q + h * qd})[0].reshape(6, -1)
        Jm = call("jacobian", {"q": q - h * qd})[0].reshape(6, -1)
        return [((Jp - Jm) / (2 * h)) @ qd]

    out.append(Oracle("jacobian", "central FD of C fk", fd_j, atol=1e-7, rtol=1e-6))
    out.append(Oracle("jacobian_dot_qdot", "central FD of C jacobian", fd_jdqd,
                      atol=1e-7, rtol=1e-6))
    if python_module is not None and "fk" in python_module:
        fk = python_module["fk"]

        def cs_j(inputs: Inputs, call: Caller):
            return [_complex_step_jacobian(fk, inputs["q"]).ravel()]
        out.append(Oracle("jacobian", "complex step of Python fk", cs_j, atol=1e-12,
                          rtol=1e-10))
    return out
