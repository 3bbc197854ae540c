"""Symbolic model of a closed chain: points, eta, K, K*, J, J* and J_eq = J - J* K*^-1 K.

Twist order [v; w]: rows vx, vy, vz are the velocity of the output point, rows wx, wy, wz the
angular velocity of the output body, both in the base frame. J (6 x n) and J* (6 x m) are the
partial derivatives of that twist with respect to the actuated and passive rates; they hold off
the constraint manifold too, where they depend on how the output body's frame is built from its
points. J_eq holds on the manifold only and does not depend on that construction.

The angular velocity of a body given by three points p1, p2, p3 is the one of the frame with x
along p2 - p1 and z along (p2 - p1) x (p3 - p1). With u = p2 - p1, v = p3 - p1, n = u x v it is
rational in the points (no square roots):

    w = (u x u') / |u|^2 + u (|u|^2 n.v' - (n.u')(u.v)) / (|u|^2 |n|^2)
"""
from __future__ import annotations

from collections.abc import Callable
from functools import cached_property

import numpy as np
import sympy as sp

from derive.kinematics.chain import (AXES, Motion, Vec, apply, cross, dot, sub, terms_of, total,
                                     unit)
from derive.kinematics.numeric import evaluator
from derive.kinematics.serial import (ROWS, SerialModel, euler_rate_matrix, from_columns,
                                      pose_motions)
from derive.simplify.trig import (factor_det, factor_list, product, quotient, reduce_pythagorean,
                                  sparse_adjugate, sparse_det)
from derive.spec.closed import ClosedChainSpec, Constraint
from derive.spec.serial import SerialSpec

# J_eq is kept symbolic (adjugate over det K*) only up to this many passive variables.
SYMBOLIC_JEQ_MAX_M = 3
# ... and determinants are expanded and factored only up to this size.
SYMBOLIC_DET_MAX = 4
# J_eq entries whose numerator has more operations than this are printed unfactored.
JEQ_FACTOR_LIMIT = 600


class ClosedChainModel:
    """Symbolic kinematics of one closed-chain spec (geometry symbolic unless substituted)."""

    def __init__(self, spec: ClosedChainSpec, *, numeric_geometry: bool = False) -> None:
        self.spec = spec
        self.theta = spec.theta
        self.phi = spec.phi
        self.n = spec.n
        self.m = spec.m
        self.variables = self.theta + self.phi
        self.numeric_geometry = numeric_geometry
        self._subs = spec.parameter_values() if numeric_geometry else {}
        self.chains = {name: self._chain_model(name) for name in spec.chains}
        self.points = self._points()
        self.eta_labels: list[str] = []
        self.eta = self._constraints()
        self._check()

    # -- construction -----------------------------------------------------------------------
    def _geom(self, e: sp.Expr) -> sp.Expr:
        return sp.sympify(e).xreplace(self._subs) if self._subs else sp.sympify(e)

    def _chain_model(self, name: str) -> tuple[SerialModel, dict[sp.Symbol, sp.Symbol]]:
        c = self.spec.chains[name]
        serial = SerialSpec(name=name, convention=c.convention, parameters=self.spec.parameters,
                            joints=c.joints, base=c.base, tool=c.tool, path=self.spec.path,
                            symbols=self.spec.symbols, source=f"chain {name}")
        model = SerialModel(serial, numeric_geometry=self.numeric_geometry)
        return model, dict(zip(model.q, c.variables))

    def _points(self) -> dict[str, Vec]:
        pts: dict[str, Vec] = {}
        for name, (model, rename) in self.chains.items():
            p = model.fk[:3, 3].xreplace(rename)
            pts[name] = (p[0], p[1], p[2])
        for bname, body in self.spec.bodies.items():
            motions = self._body_motions(bname)
            pts[bname] = total(apply(list(reversed(motions)), terms_of((0, 0, 0)),
                                     translate=True))
            for pname, local in body.points.items():
                local = tuple(self._geom(v) for v in local)
                pts[f"{bname}.{pname}"] = total(apply(list(reversed(motions)),
                                                      terms_of(local), translate=True))
        for pname, pdef in self.spec.points.items():
            if pdef.coords is not None:
                pts[pname] = tuple(self._geom(v) for v in pdef.coords)  # type: ignore
            else:
                k = sp.Rational(1, len(pdef.centroid))
                members = [pts[q] for q in pdef.centroid]
                pts[pname] = tuple(k * sum((p[i] for p in members), sp.Integer(0))
                                   for i in range(3))  # type: ignore[assignment]
        return pts

    def _body_motions(self, bname: str) -> list[Motion]:
        pose = self.spec.bodies[bname].pose
        return [Motion(m.kind, m.axis, self._geom(m.value)) for m in pose_motions(pose)]

    def _constraint_rows(self, c: Constraint) -> list[tuple[sp.Expr, str]]:
        if c.kind == "equation":
            return [(self._geom(c.expr), c.field)]
        a, b = (self.points[p] for p in c.points)
        d = sub(b, a)
        if c.kind == "distance":
            return [(reduce_pythagorean(dot(d, d) - self._geom(c.length) ** 2), c.field)]
        return [(-d["xyz".index(ax)], f"{c.field}.{ax}") for ax in c.axes]

    def _constraints(self) -> sp.Matrix:
        rows: list[sp.Expr] = []
        for c in self.spec.constraints:
            for expr, label in self._constraint_rows(c):
                if not expr.free_symbols & set(self.variables):
                    raise self.spec.error(c.line, label, "this constraint does not depend on "
                                          "any actuated or passive variable")
                rows.append(expr)
                self.eta_labels.append(label)
        return sp.Matrix(rows)

    def _check(self) -> None:
        spec = self.spec
        used = set().union(*(e.free_symbols for e in self.eta))
        for v in spec.passive:
            if v.symbol not in used:
                raise spec.error(v.line, "passive", f"passive variable {v.name!r} appears in "
                                 "no constraint, so K* has a zero column")
        out = set().union(*(e.free_symbols for e in self.output_position))
        for v in spec.actuated:
            if v.symbol not in used and v.symbol not in out:
                raise spec.error(v.line, "actuated", f"actuated variable {v.name!r} appears "
                                 "in no constraint and not in the output")
        if isinstance(spec.output.body, tuple):
            self._check_body_points()

    def _check_body_points(self) -> None:
        """Reject output.body points that are collinear at every configuration."""
        u, v = self._body_vectors()
        n = cross(u, v)
        f = evaluator(sp.Matrix([dot(n, n), dot(u, u)]), self.variables,
                      self.spec.parameter_values())
        rng = np.random.default_rng(0)
        vals = [f(*rng.uniform(0.2, 1.2, len(self.variables))) for _ in range(5)]
        if all(abs(float(x[0, 0])) <= 1e-12 * max(float(x[1, 0]) ** 2, 1e-300) for x in vals):
            raise self.spec.error(self.spec.output.body_line, "output.body",
                                  "the three body points are collinear; they cannot define "
                                  "an orientation")

    # -- output twist ----------------------------------------------------------------------
    @cached_property
    def output_position(self) -> Vec:
        return self.points[self.spec.output.point]

    @property
    def angular_defined(self) -> bool:
        return self.spec.output.body is not None

    @property
    def angular_note(self) -> str:
        body = self.spec.output.body
        if body is None:
            return ("rows wx, wy, wz are zero: output.body is not given, so no output body "
                    "orientation is defined")
        if isinstance(body, tuple):
            return (f"rows wx, wy, wz: angular velocity of the frame with x along {body[1]} - "
                    f"{body[0]} and z normal to the plane of {', '.join(body)}")
        kind = "chain" if body in self.spec.chains else "body"
        return f"rows wx, wy, wz: angular velocity of {kind} {body!r}"

    def _body_vectors(self) -> tuple[Vec, Vec]:
        p1, p2, p3 = (self.points[p] for p in self.spec.output.body)  # type: ignore[misc]
        return sub(p2, p1), sub(p3, p1)

    def _angular_columns(self, wrt: tuple[sp.Symbol, ...]) -> list[Vec]:
        body = self.spec.output.body
        zero = (sp.Integer(0),) * 3
        if body is None:
            return [zero for _ in wrt]  # type: ignore[misc]
        if isinstance(body, tuple):
            u, v = self._body_vectors()
            n = cross(u, v)
            uu, nn, uv = dot(u, u), dot(n, n), dot(u, v)
            cols = []
            for q in wrt:
                du = tuple(sp.diff(x, q) for x in u)
                dv = tuple(sp.diff(x, q) for x in v)
                perp = tuple(x / uu for x in cross(u, du))
                along = (uu * dot(n, dv) - dot(n, du) * uv) / (uu * nn)
                cols.append(tuple(perp[i] + u[i] * along for i in range(3)))
            return cols  # type: ignore[return-value]
        if body in self.chains:
            model, rename = self.chains[body]
            Jw = model.J[3:, :].xreplace(rename)
            index = {s: k for k, s in enumerate(self.spec.chains[body].variables)}
            return [tuple(Jw[:, index[q]]) if q in index else zero  # type: ignore[misc]
                    for q in wrt]
        rpy = tuple(self._geom(a) for a in self.spec.bodies[body].pose.rpy)
        T = euler_rate_matrix("rpy", rpy)  # type: ignore[arg-type]
        cols = []
        for q in wrt:
            rate = sp.Matrix([sp.diff(a, q) for a in rpy])
            cols.append(tuple(T * rate) if any(rate) else zero)
        return cols  # type: ignore[return-value]

    def _twist_jacobian(self, wrt: tuple[sp.Symbol, ...]) -> sp.Matrix:
        p = self.output_position
        ang = self._angular_columns(wrt)
        cols = [[sp.diff(x, q) for x in p] + list(ang[k]) for k, q in enumerate(wrt)]
        return sp.Matrix(6, len(wrt), lambda r, c: cols[c][r])

    @cached_property
    def J(self) -> sp.Matrix:
        """Output twist [v; w] per actuated rate, passive rates held (6 x n)."""
        return self._twist_jacobian(self.theta)

    @cached_property
    def Jstar(self) -> sp.Matrix:
        """Output twist [v; w] per passive rate, actuated rates held (6 x m)."""
        return self._twist_jacobian(self.phi)

    # -- loop-closure Jacobians --------------------------------------------------------------
    @cached_property
    def K(self) -> sp.Matrix:
        """d eta / d theta (m x n)."""
        return self.eta.jacobian(sp.Matrix(self.theta))

    @cached_property
    def Kstar(self) -> sp.Matrix:
        """d eta / d phi (m x m)."""
        return self.eta.jacobian(sp.Matrix(self.phi))

    @cached_property
    def constraint_jacobian(self) -> sp.Matrix:
        """[K K*] (m x (n + m)); rank below m is a constraint singularity."""
        return self.K.row_join(self.Kstar)

    def _det(self, M: sp.Matrix) -> tuple[sp.Expr, list[tuple[sp.Expr, int]]] | None:
        sparse = sum(1 for e in M if e != 0) <= 2 * M.rows   # diagonal or nearly so
        if M.rows != M.cols or (M.rows > SYMBOLIC_DET_MAX and not sparse):
            return None
        return factor_det(M)

    @cached_property
    def det_Kstar(self) -> tuple[sp.Expr, list[tuple[sp.Expr, int]]] | None:
        """det K* as (constant, [(factor, multiplicity)]), or None when too large."""
        return self._det(self.Kstar)

    @cached_property
    def det_K(self) -> tuple[sp.Expr, list[tuple[sp.Expr, int]]] | None:
        """det K factored when K is square (n = m) and small, else None."""
        return self._det(self.K)

    @cached_property
    def adj_Kstar(self) -> sp.Matrix | None:
        if self.m > SYMBOLIC_JEQ_MAX_M:
            return None
        return sparse_adjugate(self.Kstar)

    @cached_property
    def Jeq_symbolic(self) -> tuple[sp.Matrix, sp.Expr] | None:
        """(N, d) with J_eq = N / d, d = det K* (unexpanded), N = J d - J* adj(K*) K; or None
        when m is too large, in which case J_eq is composed numerically by an LU solve."""
        adj = self.adj_Kstar
        if adj is None:
            return None
        d = product(*self.det_Kstar) if self.det_Kstar is not None else sparse_det(self.Kstar)
        N = self.J * d - self.Jstar * (adj * self.K)
        return N, d

    @cached_property
    def Jeq_display(self) -> sp.Matrix | None:
        """J_eq entry by entry as a person writes it: numerator factored in the trig ring,
        factors shared with det K* cancelled; entries too large to factor stay N / d."""
        sym = self.Jeq_symbolic
        if sym is None:
            return None
        N, d = sym
        out = []
        for e in N:
            if e == 0:
                out.append(sp.Integer(0))
            elif self.det_Kstar is None or sp.count_ops(e) > JEQ_FACTOR_LIMIT:
                out.append(e / d)
            else:
                out.append(quotient(factor_list(e), self.det_Kstar))
        return sp.Matrix(N.rows, N.cols, out)

    # -- numeric ---------------------------------------------------------------------------
    def parameter_values(self) -> dict[sp.Symbol, sp.Expr]:
        return self.spec.parameter_values()

    @cached_property
    def _numeric(self) -> dict[str, Callable[..., np.ndarray]]:
        values = self.parameter_values()
        return {name: evaluator(M, self.variables, values) for name, M in (
            ("eta", self.eta), ("K", self.K), ("Kstar", self.Kstar), ("J", self.J),
            ("Jstar", self.Jstar), ("point", sp.Matrix(self.output_position)))}

    def numeric(self, name: str, theta, phi) -> np.ndarray:
        """eta, K, Kstar, J, Jstar or point at one configuration (default geometry)."""
        args = list(np.asarray(theta, dtype=float)) + list(np.asarray(phi, dtype=float))
        return self._numeric[name](*args)

    def orientation(self, name: str) -> sp.Matrix:
        """Rotation (columns: its axes in the base frame) of a chain's tool frame or a body."""
        if name in self.chains:
            model, rename = self.chains[name]
            return model.fk[:3, :3].xreplace(rename)
        motions = list(reversed(self._body_motions(name)))
        cols = [total(apply(motions, terms_of(unit(a)), translate=False)) for a in AXES]
        return from_columns(cols)

    def orientation_numeric(self, name: str) -> Callable[..., np.ndarray]:
        return evaluator(self.orientation(name), self.variables, self.parameter_values())

    def point_numeric(self, name: str) -> Callable[..., np.ndarray]:
        return evaluator(sp.Matrix(self.points[name]), self.variables, self.parameter_values())


__all__ = ["ClosedChainModel", "ROWS"]
