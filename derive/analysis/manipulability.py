"""Manipulability: Yoshikawa's measure, velocity and force ellipsoids, condition number and
isotropy (seeds 000 and 004).

Linear and angular velocity have different units, so every quantity is taken for one *part*
of the Jacobian at a time: ``"linear"`` (rows vx vy vz) or ``"angular"`` (wx wy wz). Rows that
vanish identically (vz, wx, wy of a planar arm) are dropped, which leaves the 2 x N linear part
of a planar arm, whose ellipses the seeds draw.

With unit joint rates (qd^T qd = 1) the tip of v = J qd lies on the velocity ellipsoid
v^T (J J^T)^-1 v = 1: semi-axes are the singular values sigma_i of J, directions its left
singular vectors u_i. With unit joint torques the force ellipsoid is f^T (J J^T) f = 1: the same
directions, semi-axes 1 / sigma_i (kineto-statics duality). Yoshikawa's measure
w = sqrt(det(J J^T)) is the product of the sigma_i (|det J| when square); the condition
number is sigma_max / sigma_min. The symbolic forms here work in the trig ring of the
singularity analysis (:mod:`derive.simplify.trig`); the numeric ones on numpy arrays from
:func:`part_evaluator`.
"""
from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import sympy as sp

from derive.kinematics.numeric import evaluator, expands_nonzero
from derive.kinematics.serial import ROWS, Frame, SerialModel
from derive.simplify.trig import TrigRing

Part = Literal["linear", "angular"]
PART_ROWS: dict[str, tuple[int, int, int]] = {"linear": (0, 1, 2), "angular": (3, 4, 5)}


# -- which rows ------------------------------------------------------------------------------
def part_rows(J: sp.Matrix, part: Part) -> list[int]:
    """Rows of ``part`` that are not identically zero (some entry's expansion is not 0)."""
    return [r for r in PART_ROWS[part] if any(expands_nonzero(e) for e in J.row(r))]


def part_jacobian(model: SerialModel, part: Part, frame: Frame = "base"
                  ) -> tuple[sp.Matrix, list[str]]:
    """The non-vanishing rows of one part of J (tool point, expressed in ``frame``), with the
    row names. The rows are chosen in the base frame, so every frame gives the same set."""
    rows = part_rows(model.J, part)
    J = model.J if frame == "base" else model.jacobian(frame)
    return J.extract(rows, list(range(model.n))), [ROWS[r] for r in rows]


def part_evaluator(model: SerialModel, part: Part) -> tuple[Callable[..., np.ndarray],
                                                            list[str]]:
    """f(*q) -> numeric part Jacobian (geometry at the spec's default values), row names."""
    Jp, names = part_jacobian(model, part)
    return evaluator(Jp, model.q, model.spec.parameter_values()), names


def grid_evaluator(M: sp.Matrix, args: Sequence[sp.Symbol],
                   values: dict[sp.Symbol, sp.Expr] | None = None
                   ) -> Callable[..., np.ndarray]:
    """:func:`derive.numeric.evaluator` with the matrix axes last: f(*arrays) has shape
    (*broadcast shape, rows, cols), the stacked layout numpy's linalg works on."""
    f = evaluator(M, args, values)

    def call(*xs: object) -> np.ndarray:
        return np.moveaxis(f(*(np.asarray(x, dtype=float) for x in xs)), (0, 1), (-2, -1))
    return call


@dataclass(frozen=True)
class TaskJacobian:
    """The rows of J a task uses: square when N of them can be controlled by N joints."""

    rows: tuple[int, ...]
    names: tuple[str, ...]
    matrix: sp.Matrix
    why: str

    @property
    def square(self) -> bool:
        return self.matrix.rows == self.matrix.cols


def task_jacobian(model: SerialModel, rows: Sequence[str] | None = None) -> TaskJacobian:
    """The rows named (e.g. those ``derive singularities`` chose), or by default: the
    non-vanishing rows of J if there are N of them (planar 3R: vx vy wz; SCARA: vx vy vz wz;
    6-joint arms: all six); otherwise a part with N non-vanishing rows and full rank
    (anthropomorphic arm: linear; spherical wrist: angular); a redundant arm keeps all its
    non-vanishing rows (wide J)."""
    J = model.J
    n = model.n

    def make(rows: list[int], why: str) -> TaskJacobian:
        return TaskJacobian(tuple(rows), tuple(ROWS[r] for r in rows),
                            J.extract(rows, list(range(n))), why)
    if rows is not None:
        return make([ROWS.index(r) for r in rows], "the rows of the singularity analysis")
    nonzero = [r for r in range(6) if any(sp.expand(e) != 0 for e in J.row(r))]
    if len(nonzero) == n:
        return make(nonzero, "the non-vanishing rows of J")
    if len(nonzero) < n:
        return make(nonzero, f"redundant: {n} joints for {len(nonzero)} task coordinates")
    f = evaluator(J, model.q, model.spec.parameter_values())
    Jn = f(*nominal_configuration(model))
    for part in ("linear", "angular"):
        rows = [r for r in part_rows(J, part)]  # type: ignore[arg-type]
        if len(rows) == n and np.linalg.matrix_rank(Jn[rows]) == n:
            return make(rows, f"the {part} part (N = {n} rows of full rank)")
    rows = part_rows(J, "linear")
    return make(rows, "the linear part")


def joint_range(model: SerialModel, k: int) -> tuple[float, float]:
    """The limits, or [-pi, pi] (revolute) and [0, 1] (prismatic) without them."""
    j = model.spec.joints[k]
    if j.qlim is not None:
        return float(j.qlim[0]), float(j.qlim[1])
    return (-math.pi, math.pi) if j.type == "revolute" else (0.0, 1.0)


NOMINAL_SPREADS = ((0.62,), (0.38,), (0.7,), (0.3,), (0.62, 0.38), (0.38, 0.62), (0.7, 0.3),
                   (0.3, 0.7))


def nominal_configuration(model: SerialModel) -> np.ndarray:
    """A fixed interior configuration for maps and tables, away from the q = 0 alignments at
    which most DH tables start singular: of a few spreads through the joint ranges (joint k at
    fraction spread[k % len(spread)] of its range), the one where the non-vanishing rows of J
    are best conditioned."""
    J = model.J
    rows = [r for r in range(6) if any(sp.expand(e) != 0 for e in J.row(r))]
    f = evaluator(J.extract(rows, list(range(model.n))), model.q,
                  model.spec.parameter_values())
    ranges = [joint_range(model, k) for k in range(model.n)]
    best: tuple[float, np.ndarray] | None = None
    for spread in NOMINAL_SPREADS:
        q = np.array([lo + spread[k % len(spread)] * (hi - lo)
                      for k, (lo, hi) in enumerate(ranges)])
        kappa = condition_number(f(*q))
        if best is None or kappa < best[0]:
            best = (kappa, q)
    assert best is not None
    return best[1]


# -- numeric ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Ellipsoid:
    """Semi-axes ``semi_axes[i]`` along the unit directions ``directions[:, i]``.

    Velocity: semi-axes sigma_i in descending order (zeros where J loses rank, including the
    missing ones when J has fewer columns than rows). Force: 1 / sigma_i along the same
    directions (inf where sigma_i = 0), so the velocity ellipsoid's major axis is the force
    ellipsoid's minor one."""

    kind: Literal["velocity", "force"]
    semi_axes: np.ndarray
    directions: np.ndarray

    def boundary(self, count: int = 181) -> np.ndarray:
        """Points on a planar (2-D) ellipse, shape (2, count)."""
        if self.directions.shape[0] != 2:
            raise ValueError("boundary points are for planar (2-D) ellipses")
        t = np.linspace(0.0, 2 * np.pi, count)
        return self.directions @ (self.semi_axes[:, None] * np.vstack([np.cos(t), np.sin(t)]))


def _svd(J: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """U and the singular values padded to J's row count; values below numpy's rank
    tolerance (max(m, n) * eps * sigma_max) are set to exactly 0, so a rank-deficient J has a
    flat ellipsoid, w = 0 and kappa = inf rather than round-off."""
    J = np.asarray(J, dtype=float)
    U, s, _ = np.linalg.svd(J, full_matrices=True)
    sigma = np.zeros(U.shape[0])
    sigma[:len(s)] = s
    if len(s):
        sigma[sigma <= max(J.shape) * np.finfo(float).eps * s[0]] = 0.0
    return U, sigma


def velocity_ellipsoid(J: np.ndarray) -> Ellipsoid:
    U, sigma = _svd(J)
    return Ellipsoid("velocity", sigma, U)


def force_ellipsoid(J: np.ndarray) -> Ellipsoid:
    U, sigma = _svd(J)
    with np.errstate(divide="ignore"):
        axes = np.where(sigma > 0, 1.0 / np.where(sigma > 0, sigma, 1.0), np.inf)
    return Ellipsoid("force", axes, U)


def yoshikawa(J: np.ndarray) -> float:
    """sqrt(det(J J^T)): the product of the singular values (0 when J has fewer columns)."""
    J = np.asarray(J, dtype=float)
    if J.shape[1] < J.shape[0]:
        return 0.0
    return float(np.prod(_svd(J)[1]))


def condition_number(J: np.ndarray) -> float:
    """sigma_max / sigma_min of the velocity ellipsoid (inf at a singularity)."""
    sigma = _svd(J)[1]
    return float(sigma[0] / sigma[-1]) if sigma[-1] > 0 else math.inf


def transmission_ratios(J: np.ndarray, u: np.ndarray) -> tuple[float, float]:
    """Seed 004's ratios along the unit direction u: velocity
    beta = (u^T (J J^T)^-1 u)^-1/2 (0 where J J^T is singular and u leaves its range) and
    force alpha = (u^T J J^T u)^-1/2 (inf along a direction no joint torque resists)."""
    U, sigma = _svd(J)
    u = np.asarray(u, dtype=float) / np.linalg.norm(u)
    p2 = (U.T @ u) ** 2
    tiny = 1e-12 * max(float(sigma[0]), 1e-300)
    inv = np.inf if np.any((sigma <= tiny) & (p2 > 1e-24)) else \
        float(np.sum(p2[sigma > tiny] / sigma[sigma > tiny] ** 2))
    fwd = float(np.sum(p2 * sigma ** 2))
    beta = 0.0 if inv == np.inf else 1.0 / math.sqrt(inv)
    alpha = math.inf if fwd == 0 else 1.0 / math.sqrt(fwd)
    return beta, alpha


# -- symbolic --------------------------------------------------------------------------------
def trig_ring(model: SerialModel) -> TrigRing:
    """The ring of s_i, c_i of the model's joints (:mod:`derive.simplify.trig`), where
    expressions are tested for zero and factored modulo s_i^2 + c_i^2 = 1."""
    spec = model.spec
    return TrigRing(model.q, [j.type == "revolute" for j in spec.joints],
                    tuple(spec.symbols.values()))


def factored(expr: sp.Expr, model: SerialModel) -> sp.Expr:
    """``expr`` factored in the trig ring, angle sums contracted (``a2*c2 + a3*c23``), each
    factor written with a positive first term and the sign taken into the constant."""
    ring = trig_ring(model)
    constant, parts = ring.factor(ring.poly(expr))
    out: list[sp.Expr] = []
    for F, m in parts:
        f = ring.contracted(F, floats=ring.saw_float)
        if f.could_extract_minus_sign():
            f = -f
            constant = -constant if m % 2 else constant
        out.append(f ** m)
    c = sp.Float(constant, 15) if ring.saw_float and not constant.is_Integer else constant
    return c * sp.Mul(*out)


def vanishes(expr: sp.Expr, model: SerialModel) -> bool:
    """True when ``expr`` is identically zero given s_i^2 + c_i^2 = 1 for every joint."""
    ring = trig_ring(model)
    return ring.factor(ring.poly(expr))[0] == 0


def gram(J: sp.Matrix) -> sp.Matrix:
    """The smaller Gram matrix: J^T J (seed 000's [g], joint space) when J is square or tall,
    J J^T when J is wide. Its eigenvalues are the sigma_i^2 either way."""
    return J.T * J if J.rows >= J.cols else J * J.T


def yoshikawa_symbolic(J: sp.Matrix, model: SerialModel) -> sp.Expr:
    """Yoshikawa's w, factored: |det J| for square J, sqrt(det(J J^T)) for wide J, 0 for
    tall J (fewer joints than rows: the ellipsoid is flat)."""
    if J.rows == J.cols:
        return sp.Abs(factored(J.det(method="berkowitz"), model))
    if J.cols < J.rows:
        return sp.Integer(0)
    return sp.sqrt(factored((J * J.T).det(method="berkowitz"), model))


def simplest_frame(model: SerialModel, part: Part) -> Frame:
    """The frame in which ``part`` of J involves the fewest joints (then operations), among
    those that keep the part's vanishing rows vanishing. J J^T = lambda I holds in every
    frame or in none, so isotropy conditions may be written in this one."""
    rows = part_rows(model.J, part)
    others = [r for r in PART_ROWS[part] if r not in rows]
    best: tuple[tuple[int, int], Frame] | None = None
    for frame in ["base", *range(model.n + 1), "tool"]:
        J = model.J if frame == "base" else model.jacobian(frame)
        if any(sp.expand(e) != 0 for r in others for e in J.row(r)):
            continue
        P = J.extract(rows, list(range(model.n)))
        key = (sum(1 for qk in model.q if P.has(qk)), sp.count_ops(P))
        if best is None or key < best[0]:
            best = (key, frame)
    return best[1] if best else "base"


@dataclass(frozen=True)
class Isotropy:
    """Isotropy of one part: J^T J (or J J^T) = lambda I.

    ``conditions`` are the equations (each ``expr = 0``) in sin/cos of single joints, factored,
    written in ``frame``: g_ii - g_11 for i > 1 and g_ij for i < j. ``solutions`` solve them for
    ``unknowns`` (joint angles as exact values in (-pi, pi], geometry parameters as expressions
    in the rest), keeping real solutions with positive lengths inside the joint limits;
    ``solved`` is False when the system has more unknowns than equations and was not
    attempted. ``unit_dependent`` is True when revolute and prismatic columns mix, so J^T J
    adds m^2 to dimensionless terms and the answer changes with the length unit (seed 000's
    warning about the condition number)."""

    part: str
    rows: tuple[str, ...]
    frame: Frame
    conditions: tuple[sp.Expr, ...]
    unknowns: tuple[sp.Symbol, ...]
    solutions: tuple[dict[sp.Symbol, sp.Expr], ...]
    solved: bool
    unit_dependent: bool
    note: str = ""


def isotropy_conditions(J: sp.Matrix, model: SerialModel) -> list[sp.Expr]:
    """g_ii - g_11 (i > 1) and g_ij (i < j) of :func:`gram`, those not identically zero: their
    common zeros are the isotropic points."""
    G = gram(J)
    k = G.rows
    out = [G[i, i] - G[0, 0] for i in range(1, k)]
    out += [G[i, j] for i, j in itertools.combinations(range(k), 2)]
    return [e for e in out if not vanishes(e, model)]


MAX_ISOTROPY_JOINTS = 4


def isotropy(model: SerialModel, part: Part, *, solve_for: Sequence[sp.Symbol] | None = None
             ) -> Isotropy:
    """Isotropy conditions of one part of J and, where the system is determined, its solutions.

    ``solve_for`` defaults to the joints the conditions involve plus every geometry parameter
    but the last one the conditions involve (which sets the scale): for the planar 2R the
    unknowns are q2 and a1, and the answer comes out as a1 = sqrt(2) a2, q2 = +-3 pi/4.
    The system is polynomial in s_k, c_k (with s_k^2 + c_k^2 = 1) and the parameters.
    Arms with more than MAX_ISOTROPY_JOINTS joints are not attempted (the symbolic Gram
    matrix of a 6-joint arm is too large to be worth solving); ``note`` says so."""
    if model.n > MAX_ISOTROPY_JOINTS:
        names = [ROWS[r] for r in part_rows(model.J, part)]
        return Isotropy(part, tuple(names), "base", (), (), (), False, False,
                        f"not attempted: {model.n} joints (symbolic isotropy is solved for "
                        f"arms of up to {MAX_ISOTROPY_JOINTS})")
    frame = simplest_frame(model, part)
    J, names = part_jacobian(model, part, frame)
    q = model.q
    types = {model.spec.joints[i].type for i in range(model.n) if any(e != 0 for e in J.col(i))}
    mixed = len(types) > 1
    conditions = isotropy_conditions(J, model)
    shown = tuple(factored(c, model) for c in conditions)
    if not conditions:
        return Isotropy(part, tuple(names), frame, (), (), (), False, mixed)
    ring = trig_ring(model)
    polys = [sp.expand(ring.to_ring(c)) for c in conditions]
    polys = [p.xreplace({d: e for e, d in ring.opaque.items()}) for p in polys]
    free = set().union(*(p.free_symbols for p in polys))
    joints = [qk for i, qk in enumerate(q)
              if qk in free or (i in ring.s and (ring.s[i] in free or ring.c[i] in free))]
    params = [s for s in model.spec.symbols.values() if s in free]
    unknowns = list(solve_for) if solve_for is not None else joints + params[:-1]
    ring_unknowns: list[sp.Symbol] = []
    eqs = list(polys)
    for u in unknowns:
        i = q.index(u) if u in q else None
        if i is not None and i in ring.s:
            ring_unknowns += [ring.s[i], ring.c[i]]
            eqs.append(ring.s[i] ** 2 + ring.c[i] ** 2 - 1)
        else:
            ring_unknowns.append(u)
    if len(ring_unknowns) > len(eqs):
        return Isotropy(part, tuple(names), frame, shown, tuple(unknowns), (), False, mixed)
    raw = sp.solve(eqs, ring_unknowns, dict=True)
    sols = [s for s in (_angles(r, unknowns, model, ring) for r in raw) if s is not None]
    values = model.spec.parameter_values()
    sols.sort(key=lambda s: [float(sp.N(s[u].xreplace(values))) for u in unknowns])
    return Isotropy(part, tuple(names), frame, shown, tuple(unknowns), tuple(sols), True, mixed)


def _angles(sol: dict, unknowns: Sequence[sp.Symbol], model: SerialModel, ring: TrigRing
            ) -> dict[sp.Symbol, sp.Expr] | None:
    """Angles from (s, c) values; None unless real, with positive lengths and joint values
    inside the limits (at the parameters' default values)."""
    q = model.q
    values = model.spec.parameter_values()
    out: dict[sp.Symbol, sp.Expr] = {}
    for u in unknowns:
        i = q.index(u) if u in q else None
        revolute = i is not None and i in ring.s
        keys = (ring.s[i], ring.c[i]) if revolute else (u,)
        if any(k not in sol for k in keys):
            return None
        if any(not sp.N(sol[k].xreplace(values)).is_real for k in keys):
            return None
        out[u] = sp.atan2(sol[ring.s[i]], sol[ring.c[i]]) if revolute else sol[u]
        value = float(sp.N(out[u].xreplace(values)))
        if u in values and not value > 0:
            return None
        if i is not None:
            lim = model.spec.joints[i].qlim
            if lim is not None and not float(lim[0]) <= value <= float(lim[1]):
                return None
    return out


def solution_text(sol: dict[sp.Symbol, sp.Expr], model: SerialModel) -> str:
    """``q2 = 3*pi/4 (135 deg), a1 = sqrt(2)*a2``."""
    parts = []
    for u, v in sol.items():
        text = f"{u} = {sp.sstr(v)}"
        if (u in model.q and model.spec.joints[model.q.index(u)].type == "revolute"
                and v.is_number):
            text += f" ({float(v) * 180 / math.pi:.6g} deg)"
        parts.append(text)
    return ", ".join(parts)
