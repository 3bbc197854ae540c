"""Symbolic kinematics of a serial chain: frames, forward kinematics, Jacobians, J-dot and the
link velocity recursion.

Every quantity is built from the chain's elementary motions (:mod:`derive.kinematics.chain`)
in the frame where it is simplest, then carried to the frame asked for, so entries come out
in the factored form a person writes (``-s1*(a2*c2 + a3*c23)``) with no call to ``simplify``.

Twists are [v; w]: linear velocity first, then angular velocity. Frames are named ``"base"``
(the world frame, before the spec's base transform), ``0`` .. ``N`` (link frames) and
``"tool"``.

The model needs only a chain of motions with its frame positions, so a DH table
(:func:`dh_chain`) and a URDF chain (:meth:`derive.urdf.UrdfSpec.chain`) share all of it. For a
URDF chain, ``"base"`` and ``0`` are both the base link's frame, ``k`` is the child link of the
k-th moving joint and ``"tool"`` the tip link.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache
from typing import Literal, Protocol, Union

import sympy as sp

from derive.kinematics.chain import (AXES, ZERO, Axis, Motion, Terms, Vec, add, apply, cross,
                                     map_terms, neg, origin_motions, power, root, rotate,
                                     scale, terms_of, total, unit)
from derive.spec.serial import Joint, Pose, SerialSpec

Frame = Union[Literal["base", "tool"], int]
Point = Union[Literal["tool", "wrist"], int]
ROWS = ("vx", "vy", "vz", "wx", "wy", "wz")


def pose_motions(pose: Pose | None) -> list[Motion]:
    """Translation xyz, then R = Rz(yaw) Ry(pitch) Rx(roll) (URDF's fixed-axis rpy)."""
    return [] if pose is None else origin_motions(pose.xyz, pose.rpy)


def joint_motions(joint: Joint, index: int, q: sp.Symbol, convention: str) -> list[Motion]:
    """The DH row as motions; the one carrying the joint variable is tagged with its index."""
    if joint.type == "revolute":
        theta = Motion("rot", "z", joint.variable_value(q), index)
        dz = Motion("trans", "z", joint.d)
    else:
        theta = Motion("rot", "z", joint.theta)
        dz = Motion("trans", "z", joint.variable_value(q), index)
    if convention == "standard":
        # T_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)
        return [theta, dz, Motion("trans", "x", joint.a), Motion("rot", "x", joint.alpha)]
    # Craig: T_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)
    return [Motion("rot", "x", joint.alpha), Motion("trans", "x", joint.a), theta, dz]


def dh_chain(spec: SerialSpec) -> tuple[list[Motion], dict]:
    """A DH spec's motions and frame positions: base pose, one DH row per joint, tool pose."""
    motions: list[Motion] = list(pose_motions(spec.base))
    frames: dict = {"base": 0, 0: len(motions)}
    for i, joint in enumerate(spec.joints):
        motions.extend(joint_motions(joint, i, spec.q[i], spec.convention))
        frames[i + 1] = len(motions)
    motions.extend(pose_motions(spec.tool))
    frames["tool"] = len(motions)
    return motions, frames


class ChainSpec(Protocol):
    """A serial spec that is not a DH table (a URDF chain): it builds its own motions.

    ``chain()`` returns the motions, each joint variable driving exactly one of them by plus or
    minus itself, and the motion positions of frames ``"base"``, ``0`` .. ``N`` and ``"tool"``.
    """

    name: str
    path: str
    joints: tuple
    parameters: dict
    symbols: dict

    @property
    def n(self) -> int: ...

    @property
    def q(self) -> tuple[sp.Symbol, ...]: ...

    def parameter_values(self) -> dict: ...

    def chain(self) -> tuple[list[Motion], dict]: ...


@dataclass(frozen=True)
class JointAxis:
    """Where joint ``index`` acts: the frame (motion position) whose ``axis`` axis is its
    axis, ``sign`` times that axis being the positive direction."""

    index: int
    type: str
    position: int
    sign: int  # -1 when the joint is flipped (DH) or its URDF axis points the negative way
    axis: Axis = "z"


class SerialModel:
    """Symbolic kinematics of one serial spec (geometry kept symbolic unless substituted)."""

    def __init__(self, spec: SerialSpec | ChainSpec, *, numeric_geometry: bool = False) -> None:
        self.spec = spec
        self.n = spec.n
        self.q = spec.q
        self.qd = tuple(sp.Symbol(f"qd{i + 1}", real=True) for i in range(self.n))
        self.numeric_geometry = numeric_geometry
        subs = spec.parameter_values() if numeric_geometry else {}
        motions, frames = dh_chain(spec) if isinstance(spec, SerialSpec) else spec.chain()
        if subs:
            motions = [Motion(m.kind, m.axis, sp.sympify(m.value).xreplace(subs), m.joint)
                       for m in motions]
        self.motions: list[Motion] = motions
        self.frame_position: dict[Frame, int] = frames
        # origins and joint twists by motion positions: the Jacobians in every frame and at
        # every point that the singularity analysis compares share them (term lists are
        # never mutated, so one copy serves every caller)
        self._origins: dict[tuple[int, int], Terms] = {}
        self._twists: dict[tuple[JointAxis, int], tuple[Terms, Vec]] = {}
        self._carried: dict[tuple, dict[int, Terms]] = {}      # see _carry_from
        self._totals: dict[tuple, Vec] = {}                    # see _carried_total
        self._jdots: dict[tuple, sp.Matrix] = {}               # see jacobian_dot
        self.axes: list[JointAxis] = []
        for pos, m in enumerate(motions):
            if m.joint is not None:
                rate = sp.diff(m.value, self.q[m.joint])
                if rate not in (1, -1):
                    raise ValueError(f"joint {m.joint + 1} drives a motion by {m.value}, not "
                                     "by plus or minus its variable")
                self.axes.append(JointAxis(m.joint, spec.joints[m.joint].type, pos, int(rate),
                                           m.axis))
        if [a.index for a in self.axes] != list(range(self.n)):
            raise ValueError("the chain must drive each joint variable by exactly one motion, "
                             "in joint order")

    # -- frames ------------------------------------------------------------------------------
    def position_of(self, frame: Frame) -> int:
        if frame not in self.frame_position:
            raise ValueError(f"no frame {frame!r}; frames are base, 0..{self.n}, tool")
        return self.frame_position[frame]

    def _carry(self, terms: Terms, src: int, dst: int) -> Terms:
        """A direction given in the frame at motion position ``src``, carried to ``dst``."""
        if src >= dst:
            return apply(list(reversed(self.motions[dst:src])), terms, translate=False)
        return apply([m.inverse() for m in self.motions[src:dst]], terms, translate=False)

    def _carry_from(self, key: tuple, terms: Terms, src: int, dst: int) -> Terms:
        """:meth:`_carry` of the term list named ``key`` (never mutated), continuing from the
        nearest destination already reached on the way: carrying applies the motions one at
        a time, so the list at ``dst`` is the list at any position between ``src`` and
        ``dst`` moved on from there (the Jacobians in every frame share these). Every
        position passed on the way is kept too: the frames are asked for in order, each
        one further from ``src`` on the same road."""
        reached = self._carried.setdefault((key, src), {src: terms})
        got = reached.get(dst)
        if got is not None:
            return got
        if src >= dst:
            start = min(p for p in reached if dst <= p <= src)
            got = reached[start]
            for pos in range(start - 1, dst - 1, -1):
                got = reached[pos] = apply([self.motions[pos]], got, translate=False)
        else:
            start = max(p for p in reached if src <= p <= dst)
            got = reached[start]
            for pos in range(start, dst):
                got = reached[pos + 1] = apply([self.motions[pos].inverse()], got,
                                               translate=False)
        return got

    def _carried_total(self, key: tuple, terms: Terms, src: int, dst: int) -> Vec:
        """``total`` of :meth:`_carry_from`, kept: a joint's angular velocity carried to a
        frame is the same column of the Jacobian at every reference point."""
        got = self._totals.get((key, src, dst))
        if got is None:
            got = self._totals[(key, src, dst)] = total(self._carry_from(key, terms, src, dst))
        return got

    def _origin_terms(self, of: int, rel: int) -> Terms:
        """The origin at position ``of`` relative to ``rel`` as a term list. For of >= rel it
        is the motions from ``of`` back to ``rel`` applied to the zero vector one at a time:
        continued from the nearest position already reached from ``of``, and every position
        passed is kept (the joint twists at one point need it relative to every joint)."""
        got = self._origins.get((of, rel))
        if got is None:
            if of >= rel:
                start = min((p for p in range(rel, of + 1) if (of, p) in self._origins),
                            default=None)
                if start is None:
                    start, got = of, terms_of(ZERO)
                    self._origins[(of, of)] = got
                else:
                    got = self._origins[(of, start)]
                for pos in range(start - 1, rel - 1, -1):
                    got = self._origins[(of, pos)] = apply([self.motions[pos]], got,
                                                           translate=True)
            else:
                got = self._carry(map_terms(self._origin_terms(rel, of), "z", neg), of, rel)
                self._origins[(of, rel)] = got
        return got

    def direction(self, v: Vec, src: int, dst: int) -> Vec:
        """A direction given in the frame at motion position ``src``, expressed at ``dst``."""
        return total(self._carry(terms_of(v), src, dst))

    def origin(self, of: int, rel: int) -> Vec:
        """Origin of the frame at position ``of`` relative to the one at ``rel``, in ``rel``."""
        return total(self._origin_terms(of, rel))

    def rotation(self, frame: Frame, wrt: Frame = "base") -> sp.Matrix:
        """Orientation of ``frame`` in ``wrt``: columns are its axes."""
        src, dst = self.position_of(frame), self.position_of(wrt)
        cols = [self.direction(unit(a), src, dst) for a in AXES]
        return from_columns(cols)

    def pose(self, frame: Frame, wrt: Frame = "base") -> sp.Matrix:
        """Homogeneous transform of ``frame`` in ``wrt``."""
        R = self.rotation(frame, wrt)
        p = self.origin(self.position_of(frame), self.position_of(wrt))
        T = sp.eye(4)
        T[:3, :3] = R
        T[:3, 3] = sp.Matrix(p)
        return T

    @cached_property
    def fk(self) -> sp.Matrix:
        """The tool pose in the base frame."""
        return self.pose("tool")

    def link_poses(self) -> list[sp.Matrix]:
        """Poses of link frames 0..N in the base frame."""
        return [self.pose(i) for i in range(self.n + 1)]

    # -- reference points -------------------------------------------------------------------
    def point_position(self, point: Point) -> int:
        """Motion position of the frame whose origin is the reference point."""
        if point == "tool":
            return self.position_of("tool")
        if point == "wrist":
            return self.wrist_position
        return self.position_of(point)

    @cached_property
    def wrist_position(self) -> int:
        """Position of a frame whose origin lies on the axes of the last three joints."""
        if self.n < 3 or any(a.type != "revolute" for a in self.axes[-3:]):
            raise ValueError("no wrist centre: the last three joints are not all revolute")
        last = self.axes[-3:]
        candidates = sorted({a.position for a in last} |
                            {self.frame_position[i] for i in range(self.n - 3, self.n + 1)})
        for pos in candidates:
            if all(self._on_axis(pos, ax) for ax in last):
                return pos
        raise ValueError("no wrist centre: the last three joint axes do not meet at a frame "
                         "origin")

    def _on_axis(self, pos: int, ax: JointAxis) -> bool:
        r = self.origin(pos, ax.position)
        return all(sp.expand(r[k]) == 0 for k in range(3) if AXES[k] != ax.axis)

    # -- Jacobians ---------------------------------------------------------------------------
    def joint_twist(self, ax: JointAxis, ref: int) -> tuple[Terms, Vec]:
        """Column of joint ``ax`` at reference position ``ref``, in the joint's own frame.

        The linear part stays a term list: e x (Re(t) r) = Re(t) (e x r) for rotations about
        the joint's axis e, so the cross product goes under pending rotations about e and angle
        sums survive into the result."""
        got = self._twists.get((ax, ref))
        if got is None:
            e = scale(sp.Integer(ax.sign), unit(ax.axis))
            if ax.type == "prismatic":
                got = terms_of(e), ZERO
            else:
                got = map_terms(self._origin_terms(ref, ax.position), ax.axis,
                                lambda r: cross(e, r)), e
            self._twists[(ax, ref)] = got
        return got

    def jacobian(self, frame: Frame = "base", point: Point = "tool") -> sp.Matrix:
        """Geometric Jacobian [v; w] (6 x N): v of ``point``, both parts expressed in ``frame``."""
        dst = self.position_of(frame)
        ref = self.point_position(point)
        cols: list[list[sp.Expr]] = []
        for ax in self.axes:
            v, w = self.joint_twist(ax, ref)
            cols.append(list(total(self._carry_from(("v", ax, ref), v, ax.position, dst))) +
                        list(self._carried_total(("w", ax), terms_of(w), ax.position, dst)))
        return from_columns(cols)

    @cached_property
    def J(self) -> sp.Matrix:
        return self.jacobian()

    def jacobian_dot(self, frame: Frame = "base", point: Point = "tool") -> sp.Matrix:
        """dJ/dt = sum_k dJ/dq_k qd_k, a function of q and qd."""
        got = self._jdots.get((frame, point))
        if got is None:
            J = self.J if (frame, point) == ("base", "tool") else self.jacobian(frame, point)
            memo: dict = {}
            got = self._jdots[(frame, point)] = J.applyfunc(lambda e: sum(
                (derivative(e, qk, memo) * qdk for qk, qdk in zip(self.q, self.qd)),
                sp.Integer(0)))
        return got.copy()

    def jacobian_dot_qdot(self) -> sp.Matrix:
        """J-dot times q-dot (6 x 1), the bias term of the tool acceleration."""
        return matmul(self.jacobian_dot(), sp.Matrix(self.qd))

    # -- velocity propagation (second route) -------------------------------------------------
    def propagate_velocities(self) -> list[tuple[Vec, Vec]]:
        """Craig/Ghosal recursion: (v_i, w_i) of each link frame 0..N and the tool, in its own
        frame, as linear functions of qd. Independent of :meth:`jacobian`."""
        w: Vec = ZERO
        v: Vec = ZERO
        out: list[tuple[Vec, Vec]] = []
        stops = {self.frame_position[i]: i for i in range(self.n + 1)}
        stops[self.frame_position["tool"]] = self.n + 1
        for pos in range(len(self.motions) + 1):
            if pos in stops:
                out.append((v, w))
            if pos == len(self.motions):
                break
            m = self.motions[pos]
            rate = sp.Integer(0)
            if m.joint is not None:
                rate = self.qd[m.joint] * self.axes[m.joint].sign
            e = unit(m.axis)
            if m.kind == "rot":
                w = add(w, scale(rate, e))
                # re-express in the rotated frame: R^T x
                w = rotate(m.axis, -m.value, w)
                v = rotate(m.axis, -m.value, v)
            else:
                t = scale(m.value, e)
                v = add(add(v, cross(w, t)), scale(rate, e))
        if len(out) == self.n + 1:  # tool frame coincides with frame N position
            out.append(out[-1])
        return out

    # -- analytical Jacobian ----------------------------------------------------------------
    def analytical_jacobian(self, angles: Literal["zyz", "rpy"],
                            squared: sp.Expr | None = None) -> sp.Matrix:
        """[I 0; 0 T_A(phi)^-1] J, with phi's sines and cosines written from R(q) entries.

        ZYZ takes the branch sin(beta) > 0; roll-pitch-yaw the branch cos(pitch) > 0.
        ``squared``: sin(beta)^2 (cos(pitch)^2) as the caller simplified it, else the sum of
        two squared entries of R (:func:`euler_rate_map_inverse`).
        """
        R = self.fk[:3, :3]
        return matmul(sp.diag(sp.eye(3), euler_rate_map_inverse(R, angles, squared)), self.J)


def matmul(A: sp.Matrix, B: sp.Matrix) -> sp.Matrix:
    """A * B, the same matrix sympy's product makes (each entry the sum, one Add, of the
    products A[i, k] * B[k, j] of nonzero entries), without its check of every entry of A for
    an infinity (0 * A[i, k], an assumption query through each large entry) that the finite
    expressions of a chain do not need."""
    if A.cols != B.rows:
        raise sp.ShapeError(f"cannot multiply {A.shape} by {B.shape}")
    rows = [{k: a for k, a in enumerate(row) if a} for row in A.tolist()]
    cols = [{k: b for k, b in enumerate(col) if b} for col in B.T.tolist()]
    return sp.Matrix(A.rows, B.cols, [sp.Add(*[a * col[k] for k, a in row.items() if k in col])
                                      for row in rows for col in cols])


def from_columns(cols: list) -> sp.Matrix:
    """The matrix with these columns (each a sequence of entries). A flat list: given a
    function, sympy's constructor calls it with sympy integers for the indices, which cost
    more than the matrix itself."""
    return sp.Matrix(len(cols[0]), len(cols), [c[r] for r in range(len(cols[0])) for c in cols])


def vcross(a: sp.Matrix, b: sp.Matrix) -> sp.Matrix:
    """``a.cross(b)`` (the same entries, a's shape), an exact zero times an entry being 0 at
    once (:func:`derive.kinematics.chain.cross`)."""
    x = cross((a[0], a[1], a[2]), (b[0], b[1], b[2]))
    return sp.Matrix(a.rows, a.cols, list(x))


def derivative(e: sp.Expr, x: sp.Symbol, memo: dict | None = None) -> sp.Expr:
    """``sp.diff(e, x)``, the same expression, for the sums, products, sines and cosines a
    chain's expressions are made of: built as sympy builds it (a sum term by term, a product
    by the terms of the general Leibniz rule in sympy's order, each one Mul of its factors,
    sin' = cos and cos' = -sin times the argument's derivative), without sympy's Derivative
    machinery, which asks every intermediate result whether it is zero (an assumption query
    through its tree, most of the time of a 7-joint J-dot). A result that is a zero number is
    0, as sympy makes it (no sum or product of the chain's is zero otherwise); any other kind
    of node goes to sympy. ``memo`` (keyed by (e, x)) shares the subexpressions of many
    entries."""
    memo = {} if memo is None else memo
    key = (e, x)
    got = memo.get(key)
    if got is not None:
        return got
    if e.is_Symbol or e.is_Number or e.is_NumberSymbol:
        out = sp.S.One if e == x else sp.S.Zero
    elif e.is_Add:
        out = sp.Add(*[derivative(a, x, memo) for a in e.args])
    elif e.is_Mul:
        terms = []
        for kvals, c in _leibniz(len(e.args)):
            factors = [derivative(a, x, memo) if k else a for k, a in zip(kvals, e.args)]
            if any(f is sp.S.Zero for f in factors):
                # 0 times the rest is 0 (an Add drops it), known without asking each other
                # factor whether it is finite (an assumption query through its tree)
                continue
            terms.append(c * sp.Mul(*factors))
        out = sp.Add(*terms)
    elif isinstance(e, (sp.sin, sp.cos)):
        da = derivative(e.args[0], x, memo)
        if da.is_zero:
            out = sp.Add()
        else:
            df = sp.cos(e.args[0]) if isinstance(e, sp.sin) else -sp.sin(e.args[0])
            out = sp.Add(df * da)
    else:
        out = sp.diff(e, x) if x in e.free_symbols else sp.S.Zero
    if out.is_Number and out.is_zero:
        out = sp.S.Zero
    memo[key] = out
    return out


@lru_cache(maxsize=None)
def _leibniz(m: int) -> tuple:
    """The first-derivative terms of a product of m factors, in sympy's order."""
    from sympy.ntheory.multinomial import multinomial_coefficients_iterator
    return tuple(multinomial_coefficients_iterator(m, 1))


def euler_rate_matrix(angles: Literal["zyz", "rpy"], phi: tuple[sp.Expr, sp.Expr, sp.Expr]
                      ) -> sp.Matrix:
    """T_A(phi) with w = T_A(phi) phi_dot. ZYZ: phi = (alpha, beta, gamma), R = Rz Ry Rz.
    rpy: phi = (roll, pitch, yaw), R = Rz(yaw) Ry(pitch) Rx(roll)."""
    a, b, _ = phi
    if angles == "zyz":
        return sp.Matrix([[0, -sp.sin(a), sp.cos(a) * sp.sin(b)],
                          [0, sp.cos(a), sp.sin(a) * sp.sin(b)],
                          [1, 0, sp.cos(b)]])
    _, pitch, yaw = phi
    return sp.Matrix([[sp.cos(yaw) * sp.cos(pitch), -sp.sin(yaw), 0],
                      [sp.sin(yaw) * sp.cos(pitch), sp.cos(yaw), 0],
                      [-sp.sin(pitch), 0, 1]])


def guard_squared(R: sp.Matrix, angles: Literal["zyz", "rpy"]) -> sp.Expr:
    """sin(beta)^2 (ZYZ) or cos(pitch)^2 (rpy) of R as a sum of two squared entries of R: zero
    exactly where the representation is singular."""
    a, b = (R[0, 2], R[1, 2]) if angles == "zyz" else (R[0, 0], R[1, 0])
    return power(a, 2) + power(b, 2)


def euler_rate_map_inverse(R: sp.Matrix, angles: Literal["zyz", "rpy"],
                           squared: sp.Expr | None = None) -> sp.Matrix:
    """T_A(phi(R))^-1 written with entries of R and one square root: that of ``squared``
    (default :func:`guard_squared`), which must equal it as a function of q."""
    if squared is None:
        squared = guard_squared(R, angles)
    if angles == "zyz":
        s2 = squared                              # sin(beta)^2
        sb = root(s2)
        return sp.Matrix([[-R[2, 2] * R[0, 2] / s2, -R[2, 2] * R[1, 2] / s2, 1],
                          [-R[1, 2] / sb, R[0, 2] / sb, 0],
                          [R[0, 2] / s2, R[1, 2] / s2, 0]])
    c2 = squared                                  # cos(pitch)^2
    cp = root(c2)
    return sp.Matrix([[R[0, 0] / c2, R[1, 0] / c2, 0],
                      [-R[1, 0] / cp, R[0, 0] / cp, 0],
                      [-R[2, 0] * R[0, 0] / c2, -R[2, 0] * R[1, 0] / c2, 1]])


def twist_vector(v: Vec, w: Vec) -> sp.Matrix:
    return sp.Matrix(list(v) + list(w))


__all__ = ["SerialModel", "ChainSpec", "JointAxis", "dh_chain", "ROWS", "Frame", "Point",
           "euler_rate_matrix", "matmul", "vcross", "derivative",
           "euler_rate_map_inverse", "guard_squared", "twist_vector", "add"]
