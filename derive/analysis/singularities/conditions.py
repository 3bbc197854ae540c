"""What each factor means: its joints, simple solutions, a label, and numeric proof.

Every factor is sampled on its zero set (solved for one joint, the others random), and there
the determinant must vanish and the Jacobian's rank must drop, while at generic
configurations it does not; a failure is a :class:`~derive.errors.VerificationError`. The
same samples decide the label from the geometry at those configurations
(:mod:`.labels`: axes aligned, elbow, shoulder, the incidences of the axes, the lost wrench).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import sympy as sp

from derive.analysis.singularities.determinant import (Determinant, Factor, Singularities,
                                                       random_configuration)
from derive.analysis.singularities.frames import NumericChain, row_indices
from derive.analysis.singularities.labels import Claim, Geometry, TallMinor, label
from derive.errors import VerificationError
from derive.kinematics.numeric import Program
from derive.kinematics.serial import SerialModel
from derive.simplify.trig import TrigRing

TOL = 1e-7
GENERIC = 4           # configurations used to show a property is not generic
PER_FACTOR = 4        # random configurations to solve on each factor's zero set


@dataclass(frozen=True)
class Condition:
    """``factor = 0`` explained."""

    factor: Factor
    solutions: tuple[sp.Expr, ...]          # values of the joint, when simple
    label: str
    samples: tuple[np.ndarray, ...]         # configurations on the zero set
    note: str = ""                          # e.g. "outside the joint limits"
    claim: Claim | None = None              # the label's geometry, checkable (labels.py)

    @property
    def joints(self) -> tuple[int, ...]:
        return self.factor.joints


def default_values(model: SerialModel) -> dict[sp.Symbol, float]:
    return {} if model.numeric_geometry else {s: float(v) for s, v in
                                              model.spec.parameter_values().items()}


# -- solving a factor for one joint ------------------------------------------------------------
class FactorRoots:
    """Real roots of a ring polynomial in one joint, the other joints given."""

    def __init__(self, ring: TrigRing, P: sp.Poly, values: dict[sp.Symbol, float]) -> None:
        self.ring, self.P = ring, P
        self.values = {ring.opaque[e]: float(e.xreplace({k: sp.Float(v) for k, v in
                                                         values.items()}))
                       for e in ring.opaque}
        self.values.update({s: v for s, v in values.items() if s in ring.gens})
        self.f = Program([P.as_expr()], ring.gens)

    def gen_values(self, q: Sequence[float]) -> list[float]:
        out = []
        for g in self.ring.gens:
            j = self.ring.joint_of(g)
            if j is None:
                out.append(self.values[g])
            elif j in self.ring.s and g == self.ring.s[j]:
                out.append(np.sin(q[j]))
            elif j in self.ring.c and g == self.ring.c[j]:
                out.append(np.cos(q[j]))
            else:
                out.append(q[j])
        return out

    def value(self, q: Sequence[float]) -> float:
        return float(self.f.run(self.gen_values(q))[0])

    def solve(self, q: np.ndarray, j: int) -> list[float]:
        """Values of q_j making P vanish with the other joints as in ``q``."""
        vals = self.gen_values(q)
        pos = {g: k for k, g in enumerate(self.ring.gens)}
        if j in self.ring.s:
            ks, kc = pos[self.ring.s[j]], pos[self.ring.c[j]]
            coeffs: dict[tuple[int, int], float] = {}
            for monom, c in self.P.terms():
                w = float(c) * np.prod([vals[k] ** e for k, e in enumerate(monom)
                                        if e and k not in (ks, kc)])
                key = (monom[ks], monom[kc])
                coeffs[key] = coeffs.get(key, 0.0) + w
            top = max(a + b for a, b in coeffs)
            P = np.polynomial.Polynomial
            num = P([0.0])
            for (a, b), w in coeffs.items():
                num = num + w * P([0, 2]) ** a * P([1, 0, -1]) ** b * P([1, 0, 1]) ** (top - a - b)
            roots = _real_roots(num.coef)
            out = [2 * np.arctan(t) for t in roots]
            if len(num.coef) - 1 < 2 * top or abs(num.coef[-1]) < 1e-12 * np.abs(num.coef).max():
                out.append(np.pi)                            # t = tan(q/2) at infinity
            return [self._polish(q, j, x) for x in out]
        k = pos[self.ring.q[j]]
        coeffs1: dict[int, float] = {}
        for monom, c in self.P.terms():
            w = float(c) * np.prod([vals[i] ** e for i, e in enumerate(monom) if e and i != k])
            coeffs1[monom[k]] = coeffs1.get(monom[k], 0.0) + w
        deg = max(coeffs1)
        return [self._polish(q, j, x) for x in
                _real_roots([coeffs1.get(d, 0.0) for d in range(deg + 1)])]

    def _polish(self, q: np.ndarray, j: int, x: float) -> float:
        """A few secant steps on the exact function (roots of the t polynomial lose digits)."""
        def f(y: float) -> float:
            z = q.copy()
            z[j] = y
            return self.value(z)
        a, b = x, x + 1e-7
        fa, fb = f(a), f(b)
        for _ in range(20):
            if fb == fa or abs(fb) < 1e-15:
                break
            a, b, fa = b, b - fb * (b - a) / (fb - fa), fb
            fb = f(b)
        return float(b if abs(fb) <= abs(f(x)) else x)


def _real_roots(low_to_high: Sequence[float]) -> list[float]:
    c = np.trim_zeros(np.asarray(low_to_high, dtype=float), "b")
    if len(c) < 2:
        return []
    scale = np.abs(c).max()
    c = np.where(np.abs(c) < 1e-14 * scale, 0.0, c)
    c = np.trim_zeros(c, "b")
    if len(c) < 2:
        return []
    r = np.roots(c[::-1])
    return sorted(float(x.real) for x in r if abs(x.imag) < 1e-6 * max(1.0, abs(x)))


def zero_set(ring: TrigRing, factor: Factor, model: SerialModel, values: dict[sp.Symbol, float],
             rng: np.random.Generator, count: int = PER_FACTOR) -> list[np.ndarray]:
    """Configurations where the factor vanishes: solve for one of its joints, the others
    random; every real root is kept (a factor's zero set can have several branches)."""
    assert factor.poly is not None
    roots = FactorRoots(ring, factor.poly, values)
    j = _solve_joint(ring, factor)
    out: list[np.ndarray] = []
    for _ in range(20 * count):
        q = random_configuration(model, rng)
        size = 1.0 + abs(roots.value(q))          # the factor's magnitude off its zero set
        for x in roots.solve(q, j):
            z = q.copy()
            z[j] = x
            if abs(roots.value(z)) < 1e-9 * size:
                out.append(z)
        if len(out) >= count:
            break
    return out


def _solve_joint(ring: TrigRing, factor: Factor) -> int:
    """The joint the factor is simplest in (lowest degree, then the last one)."""
    P = factor.poly

    def degree(j: int) -> int:
        if j in ring.s:
            return max(m[P.gens.index(ring.s[j])] + m[P.gens.index(ring.c[j])]
                       for m in P.monoms())
        return P.degree(ring.q[j])
    return min(factor.joints, key=lambda j: (degree(j), -j))


# -- simple solutions -------------------------------------------------------------------------
def solutions(ring: TrigRing, factor: Factor) -> tuple[sp.Expr, ...]:
    """q_j values solving a one-joint factor of degree one (s_j, c_j, A c + B s, a q + b)."""
    if len(factor.joints) != 1 or factor.poly is None:
        return ()
    j = factor.joints[0]
    P = factor.poly
    if j not in ring.s:
        x = ring.q[j]
        if P.degree(x) != 1:
            return ()
        a, b = sp.Poly(P.as_expr(), x).all_coeffs()
        return (sp.nsimplify(-b / a) if ring.saw_float else -b / a,)
    s, c = ring.s[j], ring.c[j]
    if sp.Poly(P.as_expr(), s, c).total_degree() != 1:
        return ()
    Q = sp.Poly(P.as_expr(), s, c)
    A, B, C = Q.coeff_monomial(s), Q.coeff_monomial(c), Q.coeff_monomial(1)
    back = ring.substitution()
    A, B, C = (sp.sympify(v).xreplace(back) for v in (A, B, C))
    if C == 0:
        first = sp.atan2(-B, A)
        second = sp.atan2(B, -A)
        if first.is_number:
            first, second = sorted([first, second], key=lambda v: float(v))
        return tuple(_tidy(v) for v in (first, second))
    if A == 0:                       # B c + C = 0
        x = sp.acos(-C / B)
        return (_tidy(x),) if x in (0, sp.pi) else (_tidy(-x), _tidy(x))
    if B == 0:                       # A s + C = 0
        x = sp.asin(-C / A)
        return (_tidy(x),) if x in (sp.pi / 2, -sp.pi / 2) else (_tidy(x), _tidy(sp.pi - x))
    return ()


def _tidy(v: sp.Expr) -> sp.Expr:
    """Exact multiples of pi stay exact; other numbers print with six digits."""
    if not v.is_number:
        return v
    ratio = v / sp.pi              # sympy evaluates atan2, acos, asin at multiples of pi/12
    near = abs(float(ratio) * 12 - round(float(ratio) * 12)) < 1e-12
    if not ratio.is_Rational and near:
        ratio = sp.simplify(ratio)     # a form sympy did not evaluate (rare; costs an import)
    if ratio.is_Rational and ratio.q <= 12:
        return ratio * sp.pi
    return sp.Float(v.evalf(15), 6)


def _limit_note(model: SerialModel, factor: Factor, sols: tuple[sp.Expr, ...]) -> str:
    """Whether the simple solutions lie outside the spec's joint limits."""
    if len(factor.joints) != 1 or not sols or not all(v.is_number for v in sols):
        return ""
    j = factor.joints[0]
    lim = getattr(model.spec.joints[j], "qlim", None)
    if lim is None:
        return ""
    lo, hi = float(lim[0]), float(lim[1])
    turns = (-1, 0, 1) if model.axes[j].type == "revolute" else (0,)
    inside = [any(lo - 1e-12 <= float(v) + 2 * np.pi * k <= hi + 1e-12 for k in turns)
              for v in sols]
    if not any(inside):
        return "outside the joint limits"
    outside = [sp.sstr(v) for v, ok in zip(sols, inside) if not ok]
    return f"{' and '.join(outside)} outside the joint limits" if outside else ""


# -- the whole explanation and its proof -------------------------------------------------------
def explain(result: Singularities, det: Determinant | None = None, *, verify: bool = True
            ) -> list[Condition]:
    """One Condition per factor of ``det`` (the result's determinant by default)."""
    model, ring = result.model, result.ring
    det = det if det is not None else result.determinant
    values = default_values(model)
    chain = NumericChain(model, values)
    # labels speak of the point on the most trailing axes (the wrist centre when there is
    # one), whichever point the determinant was computed at
    point = result.setup.points[0][0] if result.setup is not None else "tool"
    scale = [abs(float(v)) for v in values.values()] + [1.0]
    geometry = Geometry(model, chain, model.point_position(point), max(scale))
    minor = None
    if det.rows and det.blocks:          # a tall chain's row-subset minor
        frame = det.blocks[0].frame
        where = {"wrist": "at the wrist centre", "tool": "at the tool point"}.get(
            str(det.point), f"at the origin of frame {det.point}")
        minor = TallMinor(det.rows, model.position_of(frame), model.point_position(det.point),
                          f"in frame {frame}, {where}")
    rng = np.random.default_rng(7 + len(det.columns))
    out = []
    for factor in det.factors:
        if factor.poly is None:
            out.append(Condition(factor, (), "all remaining maximal minors vanish together",
                                 ()))
            continue
        samples = zero_set(ring, factor, model, values, rng)
        sols = solutions(ring, factor)
        if not samples:             # e.g. 2 + c2: a factor, but never zero for these lengths
            out.append(Condition(factor, sols, "", (), "no real zero for the default geometry"))
            continue
        if verify:
            _verify(result, det, factor, samples, chain, rng)
        named = label(model, geometry, factor, samples, str(point), rng, det.columns,
                      result.rows, minor)
        out.append(Condition(factor, sols, named.text, tuple(samples),
                             _limit_note(model, factor, sols), named.claim))
    return out


def _verify(result: Singularities, det: Determinant, factor: Factor, samples: list[np.ndarray],
            chain: NumericChain, rng: np.random.Generator) -> None:
    model = result.model
    idx = row_indices(det.rows or result.rows)   # a tall chain's minor keeps some rows
    cols = list(det.columns)
    name = sp.sstr(factor.expr)

    where: dict = {}
    if det.rows and det.blocks:        # a tall chain's minor: in the frame and at the point
        where = {"frame": model.position_of(det.blocks[0].frame),   # it was computed in
                 "point": model.point_position(det.point)}

    def ratio(q) -> float:
        sv = np.linalg.svd(chain.jacobian(q, **where)[idx][:, cols], compute_uv=False)
        return sv[-1] / sv[0]
    if min(ratio(random_configuration(model, rng)) for _ in range(GENERIC)) < 1e-6:
        return                      # singular for these default lengths anyway: nothing to show
    for q in samples:
        if ratio(q) > TOL:
            raise VerificationError(f"{name} = 0 at q = {np.round(q, 6).tolist()} but the "
                                    f"Jacobian keeps full rank there (smallest/largest singular "
                                    f"value {ratio(q):.2e})")


@dataclass(frozen=True)
class Local:
    """The Jacobian rows at one configuration."""

    q: np.ndarray
    singular_values: np.ndarray
    rank: int
    lost: np.ndarray                # columns: unit twists (over the rows) no joint rate gives
    factor_values: tuple[float, ...]


def local(result: Singularities, q: np.ndarray, conditions: Sequence[Condition] = (),
          rtol: float = 1e-9) -> Local:
    model = result.model
    values = default_values(model)
    chain = NumericChain(model, values)
    J = chain.jacobian(q)[row_indices(result.rows)]
    U, sv, _ = np.linalg.svd(J)
    rank = int(np.sum(sv > rtol * max(sv[0], 1e-300))) if sv.size and sv[0] > 0 else 0
    lost = U[:, rank:]
    lost = np.array([v * np.sign(v[np.argmax(np.abs(v))]) for v in lost.T]).T \
        if lost.size else lost
    fv = []
    for c in conditions:
        if c.factor.poly is None:
            f = Program([c.factor.expr.xreplace({k: sp.Float(v) for k, v in values.items()})],
                        model.q)
            fv.append(float(f.run(list(q))[0]))
        else:
            fv.append(FactorRoots(result.ring, c.factor.poly, values).value(q))
    return Local(np.asarray(q, float), sv, rank, lost, tuple(fv))
