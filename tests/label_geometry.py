"""Checks that a singularity label names the right geometry, with this file's own arithmetic.

Each label carries a claim (derive/analysis/singularities/labels.py: ``Claim``). Here every
claim becomes a residual of the joint axes, computed from the chain's frames without the
labelling code: points where axes meet by least squares over all their axes, planes and
stationary distances from their definitions, the lost wrench from an SVD of J. Two checks:

- **on the zero set:** at the configurations derive sampled on the factor's zero set the
  residual vanishes, and at random configurations it does not;
- **the converse, realised:** starting from random configurations, one joint of the factor is
  swept until the residual vanishes (a sign change refined by bisection, or a minimum refined
  by golden sections); there the factor itself must vanish.

A label without a claim, or a printed factor without a label, fails.
"""
from __future__ import annotations

import numpy as np

from derive.analysis.singularities.conditions import FactorRoots, default_values
from derive.analysis.singularities.determinant import random_configuration
from derive.analysis.singularities.frames import NumericChain
from derive.kinematics.serial import ROWS

SIGNED = {"stationary", "in_plane", "elbow", "line"}


class Axes:
    """The chain's axes and frame origins at a configuration."""

    def __init__(self, model, chain: NumericChain, q: np.ndarray) -> None:
        self.Ts = chain.transforms(q)
        self.dirs, self.points = chain.axes(q, self.Ts)
        self.model, self.chain, self.q = model, chain, q

    def point(self, pt) -> np.ndarray:
        if not pt.axes:
            return self.Ts[pt.position][:3, 3]
        # least squares: the point nearest to every axis through it
        A, b = np.zeros((3, 3)), np.zeros(3)
        for k in pt.axes:
            P = np.eye(3) - np.outer(self.dirs[k], self.dirs[k])
            A += P
            b += P @ self.points[k]
        return np.linalg.lstsq(A, b, rcond=None)[0]


def _distance_to_axis(x, ax: Axes, k: int) -> float:
    d = ax.dirs[k] / np.linalg.norm(ax.dirs[k])
    r = x - ax.points[k]
    return float(np.linalg.norm(r - d * (r @ d)))


def residual(claim, model, chain, q: np.ndarray, length: float) -> float:
    """Zero where the claimed geometry holds; signed for the kinds in SIGNED."""
    ax = Axes(model, chain, q)
    k = claim.kind
    if k == "collinear":
        a, b = claim.joints
        return float(np.linalg.norm(np.cross(ax.dirs[a], ax.dirs[b]))) + \
            _distance_to_axis(ax.points[b], ax, a) / length
    if k == "parallel":
        a, b = claim.joints
        return float(np.linalg.norm(np.cross(ax.dirs[a], ax.dirs[b])))
    if k == "on_axis":
        return _distance_to_axis(ax.point(claim.points[0]), ax, claim.joints[0]) / length
    if k == "in_plane":
        a, b = claim.joints
        n = np.cross(ax.dirs[a], ax.dirs[b])
        if np.linalg.norm(n) < 1e-9:
            n = np.cross(ax.dirs[a], ax.points[b] - ax.points[a])
        n = n / np.linalg.norm(n)
        return float(n @ (ax.point(claim.points[0]) - ax.points[a])) / length
    if k == "elbow":
        j = claim.joints[0]
        X, Y = (ax.point(p) - ax.points[j] for p in claim.points)
        return float(ax.dirs[j] @ np.cross(X, Y)) / length ** 2
    if k == "stationary":
        j, axis = claim.joints
        h = 1e-6

        def dist2(y: float) -> float:
            z = q.copy()
            z[j] = y
            other = Axes(model, chain, z)
            return _distance_to_axis(other.point(claim.points[0]), other, axis) ** 2
        return (dist2(q[j] + h) - dist2(q[j] - h)) / (2 * h) / length ** 2
    if k in ("line", "couple", "complex"):
        J = chain.jacobian(q, 0, 0)[:, list(claim.joints)]       # at the base origin
        u = np.linalg.svd(J)[0][:, -1]
        f, m = u[:3], u[3:]
        if k == "couple":
            return float(np.linalg.norm(f))
        return float(f @ m) / max(float(f @ f), 1e-300) / length          # the pitch
    if k == "pure_twist":
        J = chain.jacobian(q, claim.frame, claim.points[0].position)
        i = ROWS.index(claim.row)
        sub = np.delete(J, i, axis=0)[:, list(claim.joints)]
        x = np.linalg.svd(sub)[2][-1]
        t = J[:, list(claim.joints)] @ x
        return float(np.linalg.norm(np.delete(t, i))) / max(abs(t[i]), 1e-300)
    raise AssertionError(f"unknown claim kind {k!r}")


def _sweep(f, lo: float, hi: float, signed: bool, n: int = 181) -> list[float]:
    """Zeros of f on [lo, hi]: sign changes bisected, or minima refined."""
    xs = np.linspace(lo, hi, n)
    ys = np.array([f(x) for x in xs])
    out = []
    for i in range(n - 1):
        if signed and ys[i] == 0:
            out.append(xs[i])
        elif signed and ys[i] * ys[i + 1] < 0:
            a, b, fa = xs[i], xs[i + 1], ys[i]
            for _ in range(45):
                c = 0.5 * (a + b)
                fc = f(c)
                if fa * fc <= 0:
                    b = c
                else:
                    a, fa = c, fc
            out.append(0.5 * (a + b))
        elif not signed and 0 < i and ys[i] <= ys[i - 1] and ys[i] <= ys[i + 1]:
            a, b = xs[i - 1], xs[i + 1]
            g = (np.sqrt(5) - 1) / 2
            c, d = b - g * (b - a), a + g * (b - a)
            fc, fd = f(c), f(d)
            for _ in range(50):
                if fc < fd:
                    b, d, fd = d, c, fc
                    c = b - g * (b - a)
                    fc = f(c)
                else:
                    a, c, fc = c, d, fd
                    d = a + g * (b - a)
                    fd = f(d)
            out.append(0.5 * (a + b))
    return out


def check_conditions(result, det, conditions, rng, realise: bool = True) -> int:
    """Every condition with a zero set is labelled and its claim holds (module docstring).
    Returns how many claims were realised by sweeping a joint."""
    model = result.model
    values = default_values(model)
    chain = NumericChain(model, values)
    length = max([abs(float(v)) for v in values.values()] + [1.0])
    realised = 0
    for c in conditions:
        if c.factor.poly is None or not c.samples:
            continue
        name = str(c.factor.expr)[:80]
        assert c.label, f"{name} = 0 has no label"
        assert c.claim is not None, f"{name}: label {c.label!r} has no claim"
        claim = c.claim
        f = FactorRoots(result.ring, c.factor.poly, values)
        generic = [random_configuration(model, rng) for _ in range(4)]
        size = float(np.median([abs(f.value(q)) for q in generic]))
        on = [abs(residual(claim, model, chain, q, length)) for q in c.samples]
        if claim.kind == "complex":
            # no line meets every axis: the pitch of the lost wrench is far from zero
            assert min(on) > 1e-6, (name, c.label, on)
            continue
        assert max(on) < 1e-6, (name, c.label, claim, on)
        if claim.kind == "line":          # the points named lie on the force's line
            for q in c.samples:
                J = chain.jacobian(q, 0, 0)[:, list(claim.joints)]
                u = np.linalg.svd(J)[0][:, -1]
                fo, mo = u[:3], u[3:]
                r, d = np.cross(fo, mo) / (fo @ fo), fo / np.linalg.norm(fo)
                ax = Axes(model, chain, q)
                for pt in claim.points:
                    x = ax.point(pt) - r
                    assert np.linalg.norm(x - d * (x @ d)) < 1e-6 * length, (name, c.label, pt)
        off = [abs(residual(claim, model, chain, q, length)) for q in generic]
        assert claim.kind in ("line", "couple", "pure_twist") or max(off) > 1e-5, \
            (name, c.label, "holds at random configurations", off)
        if not realise or claim.kind in ("line", "couple", "pure_twist"):
            continue
        found = 0
        for _ in range(6):
            q0 = random_configuration(model, rng)
            for j in c.factor.joints:
                span = np.pi if model.axes[j].type == "revolute" else 2 * length

                def along(y: float, j=j) -> float:
                    z = q0.copy()
                    z[j] = y
                    return residual(claim, model, chain, z, length)
                for y in _sweep(along, -span, span, claim.kind in SIGNED):
                    if abs(along(y)) > 1e-8:
                        continue
                    z = q0.copy()
                    z[j] = y
                    assert abs(f.value(z)) < 1e-6 * max(size, 1e-300), \
                        (name, c.label, claim, "geometry realised but the factor is",
                         f.value(z), size)
                    found += 1
                if found:
                    break
            if found:
                break
        assert found, (name, c.label, claim, "never realised by sweeping one joint")
        realised += 1
    return realised
