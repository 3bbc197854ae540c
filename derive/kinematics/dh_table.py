"""The DH table of a serial chain: a spec-to-spec transform (``derive dh``).

Any serial chain of revolute and prismatic joints has a DH model once the base and tool
transforms may be general poses (both are free in a spec): consecutive joint axes are two lines
in the link between them, and any two lines have a common normal. The construction, on the
joint axes at q = 0 expressed in the base link:

* z directions: each axis keeps its written direction unless it points against the previous
  axis (or, for the first, against the base z): then it is reversed and the joint flipped
  (theta = offset - q), so parallel axes give alpha = 0, not pi;
* a prismatic joint fixes only a direction: its line is put through the next joint's axis
  (or the tip), as textbooks do for the Stanford arm, so that its a is zero;
* X_i, the common normal from axis i to axis i+1: through the two nearest points of skew or
  intersecting axes (along the cross product, a = 0 when they meet); for parallel axes, the
  normal through the point where X_{i-1} meets axis i (d_i = 0); for coincident axes,
  X_{i-1}. Its sign makes the joint's offset (the angle from X_{i-1} to X_i) lie in
  (-pi/2, pi/2], so a is signed, as in the published UR tables;
* frame 0 has its origin at the foot of the base origin on axis 1 and x_0 along the base x
  (or y) made perpendicular to it; frame N continues frame N-1 (alpha_N = a_N = 0, offset 0)
  with its origin at the foot of the tip origin on axis N. What remains are the base and tool
  transforms, which are general poses.

Both conventions share these frames' x axes and the same theta and d; the standard row i holds
(a_i, alpha_i) of the normal from axis i to i+1, Craig's modified row i holds those of the
normal from axis i-1 to i (a_0 = alpha_0 = 0).

Exact where the geometry is: lengths written as decimals are read as the rationals they spell,
rotations by multiples of pi/12 (what the URDF reader recognises) have algebraic sines and
cosines, and every decision (parallel, meeting, sign) is then an exact zero test. A quantity
that depends on an angle that is not recognised is computed in floating point, and its zero
tests use a tolerance. The written spec is loaded back and its FK compared with the chain's at
random configurations.
"""
from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass

import numpy as np
import sympy as sp

from derive.errors import SpecError, VerificationError
from derive.kinematics.serial import SerialModel

Convention = str            # "standard" | "modified"
TOL = 1e-9                  # zero test of floating-point quantities (m and rad)
FAR = 1e3                   # a common normal farther than FAR * the chain's size is unusable
CHECKS = 20                 # random configurations of the FK comparison
FK_TOL = 1e-9               # largest FK deviation accepted (m, and rad of orientation)

V3 = tuple[sp.Expr, sp.Expr, sp.Expr]


# -- scalars: exact algebraic numbers, or Floats --------------------------------------------
def _exact(x: sp.Expr) -> sp.Expr:
    """An exact scalar in its simplest form; a Float when anything in it is a Float."""
    x = sp.sympify(x)
    if x.has(sp.Float):
        return sp.Float(x.evalf(30), 30)
    if x.is_Rational:
        return x
    x = sp.radsimp(sp.expand(x))
    if x != 0 and abs(sp.N(x, 60)) < sp.Float("1e-45"):
        return sp.Integer(0)          # algebraic of small degree: a zero that expand missed
    return x


def is_float(x: sp.Expr) -> bool:
    return sp.sympify(x).has(sp.Float)


def is_zero(x: sp.Expr, scale: float = 1.0) -> bool:
    x = _exact(x)
    if is_float(x):
        return abs(float(x)) < TOL * scale
    return x == 0


def _sign(x: sp.Expr) -> int:
    """-1, 0 or 1 (0 within the tolerance for Floats)."""
    if is_zero(x):
        return 0
    return 1 if float(sp.N(x, 30)) > 0 else -1


def _dot(u: V3, v: V3) -> sp.Expr:
    return _exact(u[0] * v[0] + u[1] * v[1] + u[2] * v[2])


def _cross(u: V3, v: V3) -> V3:
    return (_exact(u[1] * v[2] - u[2] * v[1]), _exact(u[2] * v[0] - u[0] * v[2]),
            _exact(u[0] * v[1] - u[1] * v[0]))


def _add(u: V3, v: V3, k: sp.Expr = 1) -> V3:
    return tuple(_exact(a + k * b) for a, b in zip(u, v))  # type: ignore[return-value]


def _scale(k: sp.Expr, u: V3) -> V3:
    return tuple(_exact(k * a) for a in u)  # type: ignore[return-value]


def _sqrt(x: sp.Expr) -> sp.Expr:
    x = _exact(x)
    if is_float(x):
        return sp.Float(sp.sqrt(x).evalf(30), 30)
    return _exact(sp.sqrtdenest(sp.sqrt(x)))


def _unit(u: V3) -> V3:
    n = _sqrt(_dot(u, u))
    return tuple(_exact(a / n) for a in u)  # type: ignore[return-value]


def _norm(u: V3) -> float:
    return float(sp.N(_sqrt(_dot(u, u)), 30))


def angle(s: sp.Expr, c: sp.Expr) -> sp.Expr:
    """atan2(s, c): an exact multiple of pi/12 when it is one, else a Float."""
    s, c = _exact(s), _exact(c)
    value = sp.N(sp.atan2(s, c), 40)
    k = sp.Integer(round(float(value / sp.pi * 12)))
    if not (is_float(s) or is_float(c)):
        exact = k * sp.pi / 12
        if abs(sp.N(exact - value, 40)) < sp.Float("1e-30"):
            return exact if exact != -sp.pi else sp.pi
        return sp.Float(value, 30)
    if abs(float(value) - float(k * sp.pi / 12)) < TOL:
        exact = k * sp.pi / 12
        return exact if exact != -sp.pi else sp.pi
    return sp.Float(value, 30)


# -- the chain at q = 0 -------------------------------------------------------------------------
def _elementary(kind: str, axis: str, value: sp.Expr) -> sp.Matrix:
    T = sp.eye(4)
    k = "xyz".index(axis)
    if kind == "trans":
        T[k, 3] = value
        return T
    if is_float(value):
        c, s = sp.Float(sp.cos(value).evalf(30), 30), sp.Float(sp.sin(value).evalf(30), 30)
    else:
        c, s = _exact(sp.cos(value)), _exact(sp.sin(value))
    i, j = [(1, 2), (2, 0), (0, 1)][k]
    T[i, i], T[i, j], T[j, i], T[j, j] = c, -s, s, c
    return T


def _rational(value: sp.Expr) -> sp.Expr:
    """A length as the decimal the file wrote: Floats become the rationals they spell."""
    return sp.sympify(value).xreplace({f: sp.Rational(repr(float(f)))
                                       for f in sp.sympify(value).atoms(sp.Float)})


@dataclass(frozen=True)
class Axis:
    """Joint k's axis at q = 0 in the base frame: a point on it and its unit direction."""

    type: str
    point: V3
    direction: V3


def chain_at_zero(model: SerialModel) -> tuple[list[Axis], sp.Matrix]:
    """The joint axes at q = 0 and the tool pose, both in the base frame."""
    zero = {q: 0 for q in model.q}
    values = model.spec.parameter_values()
    T = sp.eye(4)
    poses = [T]
    for m in model.motions:
        v = sp.sympify(m.value).xreplace(values).xreplace(zero)
        if m.kind == "trans":
            v = _rational(v)
        T = (T * _elementary(m.kind, m.axis, v)).applyfunc(_exact)
        poses.append(T)
    axes = []
    for ax in model.axes:
        P = poses[ax.position]
        k = "xyz".index(ax.axis)
        direction = tuple(_exact(ax.sign * P[r, k]) for r in range(3))
        axes.append(Axis(ax.type, tuple(P[r, 3] for r in range(3)), _unit(direction)))
    return axes, poses[model.position_of("tool")]


# -- the construction -----------------------------------------------------------------------
@dataclass(frozen=True)
class Row:
    """One joint in both conventions' terms: theta = offset +- q (revolute) or theta constant
    and d = offset +- q (prismatic). ``a``/``alpha`` are the standard row's (normal from this
    axis to the next); the modified row i takes row i-1's."""

    type: str
    theta: sp.Expr
    d: sp.Expr
    a: sp.Expr
    alpha: sp.Expr
    flip: bool


@dataclass(frozen=True)
class DHTable:
    rows: tuple[Row, ...]
    base: sp.Matrix          # frame 0 in the base frame (4x4)
    tool: sp.Matrix          # the tip in frame N (4x4)
    size: float = 1.0        # the chain's extent (m), the scale of its length tolerances

    def base_pose(self) -> tuple[V3, V3]:
        return self._pose(self.base)

    def tool_pose(self) -> tuple[V3, V3]:
        return self._pose(self.tool)

    def _pose(self, T: sp.Matrix) -> tuple[V3, V3]:
        """(xyz, rpy), Float noise below the tolerance dropped to exact 0."""
        return (tuple(_clean(v, self.size) for v in xyz(T)),  # type: ignore[return-value]
                rpy(T))


class NoDHTable(SpecError):
    """The chain has no usable DH model (the message says why, naming the joints)."""


def _frame(x: V3, z: V3, o: V3) -> sp.Matrix:
    y = _cross(z, x)
    T = sp.eye(4)
    for r in range(3):
        T[r, 0], T[r, 1], T[r, 2], T[r, 3] = x[r], y[r], z[r], o[r]
    return T


def _perpendicular_part(v: V3, z: V3) -> V3:
    return _add(v, z, -_dot(v, z))


def dh_table(axes: list[Axis], tip: sp.Matrix, names: list[str]) -> DHTable:
    n = len(axes)
    points = [a.point for a in axes]
    size = max([_norm(p) for p in points] + [_norm(tuple(tip[r, 3] for r in range(3))), 1e-3])
    # z directions: along the previous axis where possible (alpha 0, not pi)
    z: list[V3] = []
    flips: list[bool] = []
    ref: V3 = (sp.Integer(0), sp.Integer(0), sp.Integer(1))
    for a in axes:
        flip = _sign(_dot(a.direction, ref)) < 0
        z.append(_scale(-1, a.direction) if flip else a.direction)
        flips.append(flip)
        ref = z[-1]
    # prismatic lines through the next axis (or the tip), last first
    for i in range(n - 1, -1, -1):
        if axes[i].type == "prismatic":
            points[i] = points[i + 1] if i + 1 < n else tuple(tip[r, 3] for r in range(3))
    # frame 0: the foot of the base origin on axis 1, x along the base x (or y)
    zero3: V3 = (sp.Integer(0),) * 3  # type: ignore[assignment]
    h = _add(points[0], z[0], -_dot(points[0], z[0]))
    X: V3 = zero3
    for e in ((1, 0, 0), (0, 1, 0)):
        X = _perpendicular_part(tuple(sp.Integer(c) for c in e), z[0])  # type: ignore[arg-type]
        if not is_zero(_sqrt(_dot(X, X))):
            X = _unit(X)
            break
    base = _frame(X, z[0], h)
    rows: list[Row] = []
    for i in range(n):
        u = z[i]
        if i + 1 < n:
            w = z[i + 1]
            c = _cross(u, w)
            if is_zero(_sqrt(_dot(c, c))):              # parallel (or coincident)
                r = _perpendicular_part(_add(points[i + 1], h, -1), u)
                F1 = h
                F2 = _add(h, r)
                N = _unit(r) if not is_zero(_sqrt(_dot(r, r)), size) else X
            else:
                N = _unit(c)
                d0 = _add(points[i], points[i + 1], -1)
                b = _dot(u, w)
                e1, e2 = _dot(u, d0), _dot(w, d0)
                den = _exact(1 - b * b)
                s = _exact((b * e2 - e1) / den)
                t = _exact((e2 - b * e1) / den)
                F1 = _add(points[i], u, s)
                F2 = _add(points[i + 1], w, t)
                gap = _add(F2, h, -1)
                if _norm(gap) > FAR * size:
                    raise NoDHTable(
                        f"no usable DH table: the axes of joints {names[i]} and {names[i + 1]}"
                        f" are {float(sp.asin(min(1.0, _norm(c)))):.2g} rad from parallel, "
                        f"so their common normal lies {_norm(gap):.3g} m away (written "
                        "rounding? snap the geometry)")
        else:                                            # frame N continues frame N-1
            w, N = u, X
            tp = tuple(tip[r, 3] for r in range(3))
            F1 = _add(h, u, _dot(_add(tp, h, -1), u))   # type: ignore[arg-type]
            F2 = F1
        # the sign of the normal: the joint's offset in (-pi/2, pi/2]
        cosine, sine = _dot(X, N), _dot(_cross(X, N), u)
        if _sign(cosine) < 0 or (_sign(cosine) == 0 and _sign(sine) < 0):
            N = _scale(-1, N)
            cosine, sine = _exact(-cosine), _exact(-sine)
        theta = angle(sine, cosine)
        d = _dot(_add(F1, h, -1), u)
        a = _dot(_add(F2, F1, -1), N)
        alpha = angle(_dot(_cross(u, w), N), _dot(u, w))
        rows.append(Row(axes[i].type, theta, _clean(d, size), _clean(a, size), alpha, flips[i]))
        X, h = N, F2
    frame_n = _frame(X, z[-1], h)
    tool = _inverse(frame_n) * tip
    return DHTable(tuple(rows), base, tool.applyfunc(_exact), size)


def _clean(x: sp.Expr, size: float) -> sp.Expr:
    return sp.Integer(0) if is_float(x) and abs(float(x)) < TOL * size else x


def _inverse(T: sp.Matrix) -> sp.Matrix:
    R = T[:3, :3].T
    out = sp.eye(4)
    out[:3, :3] = R
    out[:3, 3] = -(R * T[:3, 3])
    return out.applyfunc(_exact)


def rpy(T: sp.Matrix) -> V3:
    """URDF roll-pitch-yaw of a rotation, R = Rz(yaw) Ry(pitch) Rx(roll)."""
    R = T[:3, :3]
    cp = _sqrt(_exact(R[0, 0] ** 2 + R[1, 0] ** 2))
    pitch = angle(-R[2, 0], cp)
    if is_zero(cp):         # gimbal lock: yaw 0, the roll takes the rest
        return (angle(-R[1, 2], R[1, 1]), pitch, sp.Integer(0))
    return (angle(R[2, 1], R[2, 2]), pitch, angle(R[1, 0], R[0, 0]))


def xyz(T: sp.Matrix) -> V3:
    return tuple(T[r, 3] for r in range(3))  # type: ignore[return-value]


# -- writing the spec -----------------------------------------------------------------------
class _SpecPrinter(sp.printing.str.StrPrinter):
    """Expressions in the spec grammar (derive/expr.py): decimals, pi, sqrt, ^."""

    def _print_Rational(self, expr):
        text = _decimal(expr)
        return text if text is not None else f"{expr.p}/{expr.q}"

    def _print_Float(self, expr):
        return _float_text(float(expr))

    def _print_Pow(self, expr, rational=False):
        if expr.exp == sp.Rational(1, 2):
            return f"sqrt({self._print(expr.base)})"
        if expr.exp == -sp.Rational(1, 2):
            return f"1/sqrt({self._print(expr.base)})"
        return super()._print_Pow(expr, rational).replace("**", "^")


def _decimal(r: sp.Rational) -> str | None:
    """The exact decimal of a rational whose denominator is 2^a 5^b (at most 18 places)."""
    q, twos, fives = int(r.q), 0, 0
    while q % 2 == 0:
        q, twos = q // 2, twos + 1
    while q % 5 == 0:
        q, fives = q // 5, fives + 1
    k = max(twos, fives)
    if q != 1 or k > 18:
        return None
    digits = int(r.p) * 10 ** k // int(r.q)
    if k == 0:
        return str(digits)
    sign = "-" if digits < 0 else ""
    text = str(abs(digits)).rjust(k + 1, "0")
    return f"{sign}{text[:-k]}.{text[-k:]}".rstrip("0").rstrip(".")


def _float_text(x: float) -> str:
    if x == 0:
        return "0"
    return repr(float(f"{x:.15g}"))       # the digits the 15-digit inputs support


def _limit_text(x: sp.Expr, kind: str) -> str:
    """A joint limit as a spec expression; a revolute limit beyond 2 pi in degrees, which
    say their unit (a bare number that large reads as a likely slip, and warns)."""
    if kind == "revolute" and abs(float(x)) > 2 * math.pi:
        return f"{_float_text(math.degrees(float(x)))}deg"
    return spec_text(x)


def spec_text(x: sp.Expr) -> str:
    """``x`` as a spec expression: exact where the grammar can say it, else a decimal."""
    x = sp.sympify(x)
    if x.is_Rational:
        return _SpecPrinter().doprint(x)
    allowed = x.atoms(sp.Function) == set() and not x.has(sp.Float)
    if allowed:
        return _SpecPrinter().doprint(x)
    return _float_text(float(sp.N(x, 30)))


def _params(table: DHTable, convention: Convention) -> tuple[list[dict], dict[str, sp.Expr]]:
    """Rows as spec fields, nonzero lengths as named parameters (d1, a2, ...)."""
    params: dict[str, sp.Expr] = {}
    out = []
    n = len(table.rows)
    for i, row in enumerate(table.rows):
        if convention == "standard":
            a, alpha, a_name = row.a, row.alpha, f"a{i + 1}"
        else:
            prev = table.rows[i - 1] if i else None
            a = prev.a if prev else sp.Integer(0)
            alpha = prev.alpha if prev else sp.Integer(0)
            a_name = f"a{i}"
        fields: dict[str, str] = {"type": row.type}

        def length(value: sp.Expr, name: str) -> str:
            if value == 0:
                return "0"
            params[name] = value
            return name
        fields["a"] = length(a, a_name)
        fields["alpha"] = spec_text(alpha)
        if row.type == "revolute":
            fields["d"] = length(row.d, f"d{i + 1}")
            fields["offset"] = spec_text(row.theta)
        else:
            fields["theta"] = spec_text(row.theta)
            fields["offset"] = length(row.d, f"d{i + 1}")
        if row.flip:
            fields["flip"] = "true"
        out.append(fields)
    assert len(out) == n
    return out, params


def to_yaml(table: DHTable, convention: Convention, *, name: str, source: str,
            names: list[str], qlims: list, deviation: str = "") -> str:
    rows, params = _params(table, convention)
    lines = [f"# {name}: the DH table ({convention} convention) of {source},",
             "# written by `derive dh`; the joint variables are the source's (theta, or d "
             "for a slide, = offset + q, or offset - q where flipped)."]
    if deviation:
        lines.append(f"# {deviation}")
    lines += [f"name: {name}", f"convention: {convention}"]
    if params:
        lines.append("parameters:")
        lines += [f"  {k}: {spec_text(v)}" for k, v in params.items()]
    lines.append("joints:")
    for fields, jname, qlim, row in zip(rows, names, qlims, table.rows):
        items = [f"{k}: {v}" for k, v in fields.items()]
        if qlim is not None:
            items.append(f"qlim: [{_limit_text(qlim[0], row.type)}, "
                         f"{_limit_text(qlim[1], row.type)}]")
        lines.append(f"  - {{{', '.join(items)}}}" + (f"   # {jname}" if jname else ""))
    for key, (p, r) in (("base", table.base_pose()), ("tool", table.tool_pose())):
        lines.append(f"{key}: {{xyz: [{', '.join(spec_text(v) for v in p)}], "
                     f"rpy: [{', '.join(spec_text(v) for v in r)}]}}")
    return "\n".join(lines) + "\n"


# -- the whole transform, checked --------------------------------------------------------------
@dataclass(frozen=True)
class Conversion:
    table: DHTable
    convention: Convention
    yaml: str
    spec: object             # the written spec, loaded back
    position_error: float    # largest FK deviation found (m)
    rotation_error: float    # (rad)


def _fk_deviation(a: SerialModel, b: SerialModel, rng: np.random.Generator
                  ) -> tuple[float, float]:
    """Largest difference of the two chains' tool poses (position, rotation entries) at
    random configurations within the joint limits."""
    from derive.kinematics.numeric import evaluator
    fa = evaluator(a.fk, a.q, a.spec.parameter_values())
    fb = evaluator(b.fk, b.q, b.spec.parameter_values())
    dp = dr = 0.0
    for _ in range(CHECKS):
        q = []
        for j in a.spec.joints:
            lim = getattr(j, "qlim", None)
            lo, hi = (float(lim[0]), float(lim[1])) if lim is not None else (
                (-math.pi, math.pi) if j.type == "revolute" else (-0.5, 0.5))
            q.append(rng.uniform(lo, hi))
        Ta, Tb = fa(*q), fb(*q)
        dp = max(dp, float(np.abs(Ta[:3, 3] - Tb[:3, 3]).max()))
        R = Ta[:3, :3].T @ Tb[:3, :3]
        dr = max(dr, float(np.abs(R - np.eye(3)).max()))   # ~ the angle, when small
    return dp, dr


def convert(model: SerialModel, convention: Convention, *, name: str, source: str
            ) -> Conversion:
    """The DH spec of ``model``'s chain, written, loaded back and checked against its FK."""
    from derive.spec.load import load_spec
    spec = model.spec
    names = [getattr(j, "name", None) or f"q{k + 1}" for k, j in enumerate(spec.joints)]
    axes, tip = chain_at_zero(model)
    try:
        table = dh_table(axes, tip, names)
    except NoDHTable as exc:
        raise NoDHTable(exc.message, file=spec.path) from None
    qlims = [getattr(j, "qlim", None) for j in spec.joints]
    text = to_yaml(table, convention, name=name, source=source,
                   names=[getattr(j, "name", "") for j in spec.joints], qlims=qlims)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, f"{name}.yaml")
        with open(path, "w") as fh:
            fh.write(text)
        loaded = load_spec(path)
    dh_model = SerialModel(loaded, numeric_geometry=True)
    dp, dr = _fk_deviation(model, dh_model, np.random.default_rng(12))
    if dp > FK_TOL * max(1.0, _scale_of(axes, tip)) or dr > FK_TOL:
        raise VerificationError(f"{spec.path}: the DH table found does not reproduce the "
                                f"chain's FK (deviation {dp:.2g} m, {dr:.2g} rad)")
    note = (f"FK equals the source's within {max(dp, 1e-16):.1g} m and {max(dr, 1e-16):.1g} rad "
            f"at {CHECKS} random configurations")
    from derive.spec.urdf import recognition_lines
    snapped = "\n# ".join(recognition_lines(spec))
    text = to_yaml(table, convention, name=name, source=source,
                   names=[getattr(j, "name", "") for j in spec.joints], qlims=qlims,
                   deviation=note + (f"\n# the source as read: {snapped}" if snapped else ""))
    return Conversion(table, convention, text, loaded, dp, dr)


def _scale_of(axes: list[Axis], tip: sp.Matrix) -> float:
    return max([_norm(a.point) for a in axes] + [_norm(xyz(tip))])
