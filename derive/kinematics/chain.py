"""A serial chain as a list of elementary motions, and readable expressions built from it.

Both DH conventions, base and tool poses and URDF joints reduce to one sequence of
elementary rotations and translations about or along x, y or z (a URDF joint about any other
direction is a coordinate-axis motion between a fixed alignment rotation and its inverse).
Frames are positions in that sequence. Vectors are carried from one frame to another by
applying the motions one at a time; consecutive rotations about the same axis are merged into
one rotation by the sum of their angles before anything is multiplied out. That is what makes
a planar pair come out as ``a2*c2 + a3*c23`` rather than ``c2*(a2 + a3*c3) - a3*s2*s3``, with
no simplification pass.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Literal

import sympy as sp

Axis = Literal["x", "y", "z"]
AXES: tuple[Axis, Axis, Axis] = ("x", "y", "z")
Vec = tuple[sp.Expr, sp.Expr, sp.Expr]
ZERO: Vec = (sp.Integer(0), sp.Integer(0), sp.Integer(0))


def unit(axis: Axis) -> Vec:
    i = AXES.index(axis)
    return tuple(sp.Integer(1) if k == i else sp.Integer(0) for k in range(3))  # type: ignore


@dataclass(frozen=True)
class Motion:
    """Rotation about, or translation along, one axis of the current frame.

    ``joint`` is the index of the joint whose variable drives this motion, or None.
    """

    kind: Literal["rot", "trans"]
    axis: Axis
    value: sp.Expr
    joint: int | None = None

    def inverse(self) -> "Motion":
        return Motion(self.kind, self.axis, -self.value, self.joint)


def is_zero(value: sp.Expr) -> bool:
    """Exactly zero, a Float zero included (sympy >= 1.13 has Float(0.0) != Integer(0))."""
    return value == 0 or (isinstance(value, sp.Expr) and value.is_number and value.is_zero is True)


def origin_motions(xyz: Vec, rpy: Vec) -> list[Motion]:
    """Translation ``xyz``, then R = Rz(yaw) Ry(pitch) Rx(roll) (URDF's fixed-axis roll-pitch-
    yaw, ``rpy`` = (roll, pitch, yaw)); motions by zero are left out."""
    x, y, z = xyz
    roll, pitch, yaw = rpy
    motions = [Motion("trans", "x", x), Motion("trans", "y", y), Motion("trans", "z", z),
               Motion("rot", "z", yaw), Motion("rot", "y", pitch), Motion("rot", "x", roll)]
    return [m for m in motions if not is_zero(m.value)]


def axis_motions(kind: Literal["rot", "trans"], direction: Vec, value: sp.Expr,
                 joint: int | None = None) -> list[Motion]:
    """A rotation about, or translation along, ``direction`` (any length but zero) by ``value``.

    A signed coordinate axis gives one motion (``0 -1 0`` rotates about y by ``-value``). Any
    other direction is reached by a fixed alignment rotation A taking a coordinate axis onto it:
    A, the motion along that axis, then A^-1, so the frames before and after are the URDF's and
    the joint still acts about one coordinate axis of the frame in between. A is one rotation
    when the direction lies in a coordinate plane (an exact zero stays exact), else Rz Ry.
    """
    comps = [sp.sympify(c) for c in direction]
    zero = [is_zero(c) for c in comps]
    if all(zero):
        raise ValueError("the axis direction is the zero vector")
    if sum(zero) == 2:
        i = zero.index(False)
        if comps[i].is_negative is not True and comps[i].is_positive is not True:
            raise ValueError(f"the axis component {comps[i]} has no known sign")
        sign = -1 if comps[i].is_negative else 1
        return [Motion(kind, AXES[i], sign * value, joint)]
    ux, uy, uz = comps
    if zero[0]:    # in the yz plane: Rx(a) z = (0, -sin a, cos a)
        align, axis = [Motion("rot", "x", _angle(-uy, uz))], "z"
    elif zero[1]:  # in the zx plane: Ry(b) z = (sin b, 0, cos b)
        align, axis = [Motion("rot", "y", _angle(ux, uz))], "z"
    elif zero[2]:  # in the xy plane: Rz(c) x = (cos c, sin c, 0)
        align, axis = [Motion("rot", "z", _angle(uy, ux))], "x"
    else:          # Rz(phi) Ry(theta) z = (c_phi s_theta, s_phi s_theta, c_theta)
        align = [Motion("rot", "z", _angle(uy, ux)),
                 Motion("rot", "y", _angle(sp.sqrt(ux ** 2 + uy ** 2), uz))]
        axis = "z"
    return [*align, Motion(kind, axis, value, joint), *(m.inverse() for m in reversed(align))]


def _angle(y: sp.Expr, x: sp.Expr) -> sp.Expr:
    """atan2(y, x): exact for exact arguments, one Float (not ``0.93 - pi``) for Floats.

    sympy leaves atan2(sin(pi/12), cos(pi/12)) unevaluated (``atan((-sqrt(2)/4 + ...)``), so an
    exact direction at a multiple of pi/12 (a recognised URDF axis) is checked for it: the
    candidate k pi/12 nearest in floats is taken when y cos - x sin is exactly 0 and x cos +
    y sin is positive."""
    angle = sp.atan2(y, x)
    if angle.has(sp.Float):
        return angle.evalf(TRIG_DIGITS)
    if not angle.is_Atom and not isinstance(angle, sp.Mul):
        k = sp.Integer(round(float(angle) / (float(sp.pi) / 12)))
        c, s = sp.cos(k * sp.pi / 12), sp.sin(k * sp.pi / 12)
        if sp.expand(y * c - x * s) == 0 and sp.expand(x * c + y * s).is_positive:
            return k * sp.pi / 12
    return angle


@lru_cache(maxsize=1 << 14)
def rotate(axis: Axis, angle: sp.Expr, v: Vec) -> Vec:
    """R(axis, angle) @ v, written out so that zero and unit sines and cosines vanish.

    Memoised (a pure function of immutable expressions): the Jacobians in every frame and at
    every point that the singularity analysis compares, and the functions a build emits,
    rotate the same vectors by the same angles again and again (two calls in three on a
    7-joint arm).

    A numeric angle that is not a multiple of pi/12 (a rotation the file did not mean to be
    special: ``-1.8``, ``-1``) has no exact sine worth keeping (``cos(1)**2 + sin(1)**2``
    would never cancel): its sine and cosine are Floats, and the roundoff their products
    leave is dropped (:func:`drop_roundoff`, relative to v's size, which a rotation keeps).

    Those sines are computed to TRIG_DIGITS digits, more than a double written in a file
    carries, and sympy keeps the larger precision in every product: a Float of that precision
    marks a value that went through such a product, the only kind that can cancel to
    roundoff (sums of lengths as written cannot). Vectors without one are left alone."""
    c, s = sp.cos(angle), sp.sin(angle)
    floats = False
    if angle.is_number and (c.has(sp.cos, sp.sin) or s.has(sp.cos, sp.sin) or
                            c.has(sp.Float) or s.has(sp.Float)):
        c, s = sp.Float(c.evalf(TRIG_DIGITS), TRIG_DIGITS), \
            sp.Float(s.evalf(TRIG_DIGITS), TRIG_DIGITS)
        floats = True
    x, y, z = v
    t = _times
    if axis == "x":
        out = (x, _minus(t(c, y), t(s, z)), _plus(t(s, y), t(c, z)))
    elif axis == "y":
        out = (_plus(t(c, x), t(s, z)), y, _plus(-t(s, x), t(c, z)))
    else:
        out = (_minus(t(c, x), t(s, y)), _plus(t(s, x), t(c, y)), z)
    if not (floats or any(_computed(e) for e in v)):
        return out
    sizes: dict = {}
    size = max(magnitude(e, sizes) for e in v)
    return tuple(drop_roundoff(e, ROUNDOFF * size, sizes) for e in out)  # type: ignore


def power(base: sp.Expr, k: int) -> sp.Expr:
    """``base ** k`` for an integer k >= 2, the same expression. For a sum of two terms
    sympy's power first asks both whether they are infinite (an assumption query through
    each tree: a third of the time of squaring two long entries of R), and for any sum that
    is not a number it then leaves the power as it is; the finite sums of a chain (and of
    the trig ring) skip the question."""
    if base.is_Add and k >= 2 and not base.is_number:
        return sp.Pow(base, sp.Integer(k), evaluate=False)
    return base ** k


def root(base: sp.Expr) -> sp.Expr:
    """``sp.sqrt(base)``, the same expression, asking no assumption of a sum that is not a
    number (see :func:`power`)."""
    if base.is_Add and not base.is_number:
        return sp.Pow(base, sp.S.Half, evaluate=False)
    return sp.sqrt(base)


def _plus(a: sp.Expr, b: sp.Expr) -> sp.Expr:
    """a + b, an exact zero on either side giving the other at once (sympy's 0 + b is b,
    after a pass of its sum constructor over b's terms)."""
    if a is sp.S.Zero and isinstance(b, sp.Basic):
        return b
    if b is sp.S.Zero and isinstance(a, sp.Basic):
        return a
    return a + b


def _minus(a: sp.Expr, b: sp.Expr) -> sp.Expr:
    """a - b, as :func:`_plus` (0 - b is -b)."""
    if b is sp.S.Zero and isinstance(a, sp.Basic):
        return a
    if a is sp.S.Zero and isinstance(b, sp.Basic):
        return -b
    return a - b


def _times(k: sp.Expr, e: sp.Expr) -> sp.Expr:
    """k * e, with an exact zero on either side giving 0 at once: sympy's 0 * e asks whether
    e is finite (an assumption query through the whole tree, the larger part of building a
    Jacobian in many frames), and the chain's expressions always are."""
    if k is sp.S.Zero or e is sp.S.Zero:
        return sp.S.Zero
    return k * e


ROUNDOFF = 1e-12   # relative size below which a coefficient of a Float product is roundoff
TRIG_DIGITS = 18   # digits of the Float sine and cosine of a numeric angle
_DOUBLE_BITS = 53


@lru_cache(maxsize=1 << 16)
def _computed(e: sp.Expr) -> bool:
    """e holds a Float of more than double precision: a product of Float sines (memoised:
    the chain meets the same subexpressions again and again)."""
    if isinstance(e, sp.Float):
        return e._prec > _DOUBLE_BITS
    return isinstance(e, sp.Basic) and any(_computed(a) for a in e.args)


def magnitude(e: sp.Expr, memo: dict | None = None) -> float:
    """An upper bound of |e| with every sine, cosine and symbol taken as 1 (its size)."""
    if not isinstance(e, sp.Basic):
        return abs(float(e))
    if e.is_Number:
        return abs(float(e))
    if memo is not None and e in memo:
        return memo[e]
    out = 1.0
    if e.is_Add:
        out = sum(magnitude(a, memo) for a in e.args)
    elif e.is_Mul:
        for a in e.args:
            out *= magnitude(a, memo)
    elif e.is_Pow and e.exp.is_Integer and e.exp > 0:
        out = magnitude(e.base, memo) ** int(e.exp)
    if memo is not None:
        memo[e] = out
    return out


def drop_roundoff(e: sp.Expr, below: float, memo: dict | None = None) -> sp.Expr:
    """e without the terms whose size (:func:`magnitude`, times that of the factors they are
    multiplied by) is below ``below``: what is left of terms that cancelled in floating
    point. Sums are walked wherever they sit (``(0.36*s4 + 8.5e-18)*c2``)."""
    memo = {} if memo is None else memo
    if not isinstance(e, sp.Basic):
        return e
    if e.is_Add:
        kept = [drop_roundoff(a, below, memo) for a in e.args if magnitude(a, memo) >= below]
        return sp.Add(*kept)
    if e.is_Mul:
        sizes = [magnitude(a, memo) for a in e.args]
        total = 1.0
        for m in sizes:
            total *= m
        if total < below:
            return sp.Integer(0)
        if not any(a.is_Add for a in e.args):
            return e
        args = []
        for a, m in zip(e.args, sizes):
            others = total / m if m else 0.0
            args.append(drop_roundoff(a, below / others, memo) if a.is_Add and others else a)
        return sp.Mul(*args)
    return e


def add(u: Vec, v: Vec) -> Vec:
    return (_plus(u[0], v[0]), _plus(u[1], v[1]), _plus(u[2], v[2]))


def sub(u: Vec, v: Vec) -> Vec:
    return (u[0] - v[0], u[1] - v[1], u[2] - v[2])


def neg(v: Vec) -> Vec:
    return (-v[0], -v[1], -v[2])


def scale(k: sp.Expr, v: Vec) -> Vec:
    return (_times(k, v[0]), _times(k, v[1]), _times(k, v[2]))


def cross(u: Vec, v: Vec) -> Vec:
    t = _times
    return (t(u[1], v[2]) - t(u[2], v[1]), t(u[2], v[0]) - t(u[0], v[2]),
            t(u[0], v[1]) - t(u[1], v[0]))


def dot(u: Vec, v: Vec) -> sp.Expr:
    return _times(u[0], v[0]) + _times(u[1], v[1]) + _times(u[2], v[2])


Terms = list[tuple["Axis | None", sp.Expr, Vec]]


def terms_of(v: Vec) -> Terms:
    """A vector as a term list: sum over (axis, angle, vec) of R(axis, angle) @ vec."""
    return [(None, sp.Integer(0), v)]


def apply(motions: list[Motion], terms: Terms, *, translate: bool) -> Terms:
    """Apply ``motions`` to the vector ``terms`` stands for; the list's first motion first.

    With ``translate`` the vector is a point (translations add to it), otherwise a direction.
    Pending rotations about one axis accumulate their angles; a rotation about another axis
    first applies the pending one. Terms that share a pending rotation are summed before it is
    applied, which keeps common factors outside (``c1*(a2*c2 + a3*c23)``).
    """
    for m in motions:
        if m.kind == "trans":
            if not translate or is_zero(m.value):
                continue
            terms = add_terms(terms, terms_of(scale(m.value, unit(m.axis))))
            continue
        if is_zero(m.value):
            continue
        moved: Terms = []
        for axis, angle, vec in terms:
            if axis is None or axis == m.axis:
                moved.append((m.axis, angle + m.value, vec))
            else:
                moved.append((m.axis, m.value, rotate(axis, angle, vec)))
        terms = _merge(moved)
    return terms


def add_terms(a: Terms, b: Terms) -> Terms:
    """The term list of the sum of the vectors ``a`` and ``b`` stand for."""
    return _merge(a + b)


def total(terms: Terms) -> Vec:
    out = ZERO
    for axis, angle, vec in terms:
        out = add(out, vec if axis is None else rotate(axis, angle, vec))
    return out


def map_terms(terms: Terms, axis: Axis, f) -> Terms:
    """f applied under the pending rotations, valid when f commutes with rotations about
    ``axis`` (a cross product with that axis, a sign change); other terms are applied first."""
    out: Terms = []
    for a, angle, vec in terms:
        if a is None or a == axis:
            out.append((a, angle, f(vec)))
        else:
            out.append((None, sp.Integer(0), f(rotate(a, angle, vec))))
    return _merge(out)


def transform(motions: list[Motion], start: Vec, *, translate: bool) -> Vec:
    return total(apply(motions, terms_of(start), translate=translate))


def _merge(terms: Terms) -> Terms:
    out: dict[tuple["Axis | None", sp.Expr], Vec] = {}
    for axis, angle, vec in terms:
        key = (None, sp.Integer(0)) if axis is None or is_zero(angle) else (axis, angle)
        out[key] = add(out[key], vec) if key in out else vec
    return [(k[0], k[1], v) for k, v in out.items()]
