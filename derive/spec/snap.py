"""Recognising the geometry a URDF meant, and how far the recognised chain is from the file.

Vendor and CAD exporters round every constant they write: ``1.5708`` for pi/2 (3.7e-6 away),
``3.14158`` for pi, ``5.19179e-17`` for an offset that is zero. Read as written, each rounding
error survives every product of the chain, and the Jacobian fills with ``4.9e-12*sin(q4 +
3.14159265359)`` terms nobody can read or factor. Recognition replaces, within a tolerance:

- an angle (an ``<origin>`` rpy component) near a multiple of pi/12 by that exact multiple
  (0 included, so a tiny angle becomes exact 0);
- a length (an ``<origin>`` xyz component) below the length tolerance by exact 0;
- an ``<axis>`` direction, normalised, with components below the angle tolerance set to 0 and
  renormalised, by the exact direction it is then near: a signed coordinate axis, a vector of
  small integers over its norm (``0.6 0 0.8`` is (3, 0, 4)/5), or a direction whose alignment
  angles are multiples of pi/12.

The tolerances are chosen so that no design value is touched: pi/12 multiples lie 0.26 rad
apart, six-significant-digit output is within 1.3e-5 rad of the value meant (``3.14158``), and
the default angle tolerance 5e-5 rad is four times that. Lengths: nothing in an arm is designed
below a micrometre (machining and repeatability are tens of micrometres), while exporters write
float noise of 1e-17..1e-8 m, so the default length tolerance is 1e-6 m. Every change is kept as
a :class:`Snap` (file line, field, value as written, value used), and :func:`frame_deviation`
states what the changes do to the link frames, so no snap is ever silent.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import reduce
from itertools import product
from typing import TYPE_CHECKING

import numpy as np
import sympy as sp

if TYPE_CHECKING:
    from derive.spec.tolerance import Tolerance

MAX_AXIS_INTEGER = 12    # largest integer component of a recognised axis direction
_STEP = sp.pi / 12


@dataclass(frozen=True)
class Snap:
    """One value the file wrote that the chain uses in exact form."""

    line: int
    field: str
    written: str
    used: sp.Expr | tuple
    change: float        # |used - written|: rad for angles and axis directions, m for lengths
    unit: str            # "rad" | "m"

    def used_text(self) -> str:
        if isinstance(self.used, tuple):
            return "(" + ", ".join(str(c) for c in self.used) + ")"
        return str(self.used)

    def json(self) -> dict:
        return {"line": self.line, "field": self.field, "written": self.written,
                "used": self.used_text(), "change": self.change, "unit": self.unit}


# -- recognising one value -------------------------------------------------------------------

def exact_angle(value: float, tol: float) -> sp.Expr | None:
    """The multiple of pi/12 within ``tol`` of ``value``, or None."""
    k = round(value / (math.pi / 12))
    if abs(value - k * math.pi / 12) <= tol:
        return k * _STEP
    return None


def exact_length(value: float, tol: float) -> sp.Expr | None:
    return sp.Integer(0) if abs(value) <= tol else None


def _direction_angle(u: np.ndarray, v: np.ndarray) -> float:
    """Angle between two unit vectors, accurate for tiny angles."""
    return float(2 * math.asin(min(1.0, np.linalg.norm(u - v) / 2)))


def _integer_direction(u: np.ndarray, tol: float) -> tuple[int, ...] | None:
    """Coprime small integers (on u's support, with u's signs) whose direction is within
    ``tol`` of the unit vector ``u``; the smallest such vector."""
    support = [i for i in range(3) if u[i] != 0]
    best = None
    for mags in product(range(1, MAX_AXIS_INTEGER + 1), repeat=len(support)):
        if reduce(math.gcd, mags) != 1:
            continue
        v = np.zeros(3)
        for i, m in zip(support, mags):
            v[i] = math.copysign(m, u[i])
        err = _direction_angle(u, v / np.linalg.norm(v))
        if err <= tol and (best is None or (max(mags), err) < best[0]):
            best = ((max(mags), err), tuple(int(c) for c in v))
    return None if best is None else best[1]


def _angle_direction(u: np.ndarray, tol: float) -> tuple[sp.Expr, ...] | None:
    """The unit vector whose alignment angles are the multiples of pi/12 within ``tol`` of
    u's, exactly (an in-plane angle for two nonzero components, azimuth and polar angle for
    three); None when they are not near such multiples."""
    support = [i for i in range(3) if u[i] != 0]
    if len(support) == 2:
        i, j = support
        a = exact_angle(math.atan2(u[j], u[i]), tol)
        if a is None:
            return None
        out = [sp.Integer(0)] * 3
        out[i], out[j] = sp.cos(a), sp.sin(a)
        return tuple(out)
    phi = exact_angle(math.atan2(u[1], u[0]), tol)
    theta = exact_angle(math.atan2(math.hypot(u[0], u[1]), u[2]), tol)
    if phi is None or theta is None:
        return None
    return (sp.cos(phi) * sp.sin(theta), sp.sin(phi) * sp.sin(theta), sp.cos(theta))


def exact_axis(written: tuple[float, float, float], tol: float
               ) -> tuple[tuple[sp.Expr, ...], float] | None:
    """The exact direction meant by an axis as written (any nonzero length), with the angle
    (rad) between the two; None when the direction is not recognised."""
    w = np.array(written, dtype=float)
    u = w / np.linalg.norm(w)
    cleaned = np.where(np.abs(u) <= tol, 0.0, u)
    cleaned = cleaned / np.linalg.norm(cleaned)
    if np.count_nonzero(cleaned) == 1:
        i = int(np.flatnonzero(cleaned)[0])
        exact: tuple[sp.Expr, ...] = tuple(sp.Integer(int(math.copysign(1, cleaned[i])))
                                           if k == i else sp.Integer(0) for k in range(3))
    else:
        ints = _integer_direction(cleaned, tol)
        if ints is not None:
            exact = tuple(sp.Integer(c) for c in ints)
        else:
            found = _angle_direction(cleaned, tol)
            if found is None:
                return None
            exact = found
    e = np.array([float(c) for c in exact])
    return exact, _direction_angle(u, e / np.linalg.norm(e))


# -- what the changes do to the frames ---------------------------------------------------------

def rpy_matrix(rpy) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = (float(a) for a in rpy)
    cr, sr, cp, sp_, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), \
        math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp_ * sr - sy * cr, cy * sp_ * cr + sy * sr],
                     [sy * cp, sy * sp_ * sr + cy * cr, sy * sp_ * cr - cy * sr],
                     [-sp_, cp * sr, cp * cr]])


def _axis_rotation(u: np.ndarray, angle: float) -> np.ndarray:
    k = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


def rotation_distance(a: np.ndarray, b: np.ndarray) -> float:
    """The angle of the rotation a^T b (rad), accurate for tiny angles."""
    return float(2 * math.asin(min(1.0, np.linalg.norm(a - b) / (2 * math.sqrt(2)))))


@dataclass(frozen=True)
class NumericJoint:
    """A chain joint in floats: origins (xyz, rpy) leading to it, unit axis, type, range."""

    origins: tuple[tuple[np.ndarray, np.ndarray], ...]
    axis: np.ndarray
    revolute: bool
    qlim: tuple[float, float] | None


def numeric_joint(origins, axis, revolute: bool, qlim) -> NumericJoint:
    a = np.array([float(c) for c in axis])
    return NumericJoint(tuple((np.array([float(c) for c in p.xyz]), rpy_matrix(p.rpy))
                              for p in origins), a / np.linalg.norm(a), revolute,
                        None if qlim is None else (float(qlim[0]), float(qlim[1])))


def link_frames(joints: list[NumericJoint], tip, q: np.ndarray) -> list[np.ndarray]:
    """Poses (4x4) of every link along the chain (each origin's child and each moving joint's
    child link), base link first excluded, at joint values q."""
    T = np.eye(4)
    out = []

    def step(xyz, R):
        nonlocal T
        M = np.eye(4)
        M[:3, :3], M[:3, 3] = R, xyz
        T = T @ M
        out.append(T.copy())

    for joint, qk in zip(joints, q):
        for xyz, R in joint.origins:
            step(xyz, R)
        if joint.revolute:
            step(np.zeros(3), _axis_rotation(joint.axis, qk))
        else:
            step(joint.axis * qk, np.eye(3))
    for xyz, R in tip:
        step(xyz, R)
    return out


def sample_configurations(joints: list[NumericJoint], count: int, seed: int = 0
                          ) -> np.ndarray:
    """q = 0 and ``count`` uniform random configurations within the limits (unlimited revolute
    joints: [-pi, pi]; unlimited prismatic: [-1, 1] m)."""
    rng = np.random.default_rng(seed)
    rows = [np.zeros(len(joints))]
    for _ in range(count):
        rows.append(np.array([rng.uniform(*(j.qlim or ((-math.pi, math.pi) if j.revolute
                                                        else (-1.0, 1.0)))) for j in joints]))
    return np.array(rows)


@dataclass(frozen=True)
class Deviation:
    """How far the link frames of the recognised chain are from the file's as written."""

    position: float          # m, largest over links and sampled configurations
    orientation: float       # rad
    configurations: str      # which configurations were sampled
    bound_position: float    # m, over every configuration (inf: an unlimited prismatic axis
    bound_orientation: float  # changed direction)

    def json(self) -> dict:
        return {"position_m": self.position, "orientation_rad": self.orientation,
                "configurations": self.configurations,
                "bound_position_m": self.bound_position,
                "bound_orientation_rad": self.bound_orientation}


SAMPLES = 16


def frame_deviation(written: list[NumericJoint], written_tip, used: list[NumericJoint],
                    used_tip) -> Deviation:
    """Largest change of any link frame: measured at :func:`sample_configurations`, and bounded
    for every configuration.

    The bound telescopes: changing one constant moves everything after it rigidly, so a length
    change moves later frames by at most its size, and a rotation change of angle d moves a
    later frame by at most d times its distance from the rotation's centre, which is at most
    the sum of the translations in between (the same at every configuration). A joint about a
    changed axis is R(u', q) = S R(u, q) S^T, S the rotation of angle d taking u to u': at most
    2 d. A prismatic axis changed by d moves by at most |q| times 2 sin(d/2)."""
    qs = sample_configurations(written, SAMPLES)
    dp = dr = 0.0
    for q in qs:
        for a, b in zip(link_frames(written, written_tip, q), link_frames(used, used_tip, q)):
            dp = max(dp, float(np.linalg.norm(a[:3, 3] - b[:3, 3])))
            dr = max(dr, rotation_distance(a[:3, :3], b[:3, :3]))
    # steps: (translation change, rotation change, largest translation length) in chain order
    steps: list[tuple[float, float, float]] = []

    def origins(wo, uo):
        for (wx, wR), (ux, uR) in zip(wo, uo):
            steps.append((float(np.linalg.norm(wx - ux)), rotation_distance(wR, uR),
                          max(float(np.linalg.norm(wx)), float(np.linalg.norm(ux)))))

    for w, u in zip(written, used):
        origins(w.origins, u.origins)
        d = _direction_angle(w.axis, u.axis)
        if w.revolute:
            steps.append((0.0, 2 * d, 0.0))
        else:
            reach = math.inf if w.qlim is None else max(abs(w.qlim[0]), abs(w.qlim[1]))
            steps.append((reach * 2 * math.sin(d / 2) if d else 0.0, 0.0, reach))
    origins(written_tip, used_tip)
    bp = br = 0.0
    for end in range(1, len(steps) + 1):   # every link frame: the end of a step
        p = r = 0.0
        for k in range(end):
            dt, drot, _ = steps[k]
            lever = sum(steps[m][2] for m in range(k + 1, end))
            p += dt + (drot * lever if drot else 0.0)
            r += drot
        bp, br = max(bp, p), max(br, r)
    which = f"q = 0 and {SAMPLES} random configurations within the limits (seed 0)"
    return Deviation(dp, dr, which, bp, br)


def summary(snaps: tuple[Snap, ...], deviation: Deviation | None,
            tolerance: Tolerance | None) -> str:
    """One paragraph for text output: what was snapped, by how much, and what it does."""
    if tolerance is None:
        return "read exactly as written (--exact-input): nothing snapped"
    if not snaps:
        return f"nothing snapped (tolerances: {tolerance.describe()})"
    by_unit: dict[str, float] = {}
    for s in snaps:
        by_unit[s.unit] = max(by_unit.get(s.unit, 0.0), s.change)
    largest = ", ".join(f"{v:.2g} {u}" for u, v in sorted(by_unit.items(), reverse=True))
    text = (f"snapped {len(snaps)} value{'s' if len(snaps) != 1 else ''} to exact geometry "
            f"(tolerances: {tolerance.describe()}; largest change {largest})")
    if deviation is not None:
        text += (f"; link frames move by at most {deviation.position:.2g} m, "
                 f"{deviation.orientation:.2g} rad at {deviation.configurations}, by at most "
                 f"{deviation.bound_position:.2g} m, {deviation.bound_orientation:.2g} rad at "
                 "any configuration")
    return text + "; --exact-input reads the file as written"

