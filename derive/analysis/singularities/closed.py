"""Singularities of closed chains: symbolic conditions and the classification of a configuration.

With K theta' + K* phi' = 0 on the constraint manifold and the output twist
x' = J theta' + J* phi' (rows R chosen from vx .. wz):

* gain: det K* = 0. With the actuators locked, the passive joints can still move along the null
  vector of K*, and the output moves by J* times it.
* loss: rank J_eq,R drops while K* is regular. By the Schur complement,
  det [[K*, K], [J*_R, J_R]] = det K* det J_eq,R, so (square J_eq,R) the loss condition is that
  bordered determinant, with the factors it shares with det K* left to gain.
* both: K* singular and some actuated motion (theta' != 0) compatible with the constraints
  leaves the output at rest: the null space of [[K, K*], [J_R, J*_R]] has a theta' part.
* constraint: rank [K K*] < m. The loop-closure equations become dependent and the
  configuration space itself is singular there (K* is then singular too).

"""
from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from derive.errors import SpecError
from derive.kinematics.closed import SYMBOLIC_DET_MAX, ClosedChainModel
from derive.kinematics.closed_solve import home_configuration, solve_passive
from derive.kinematics.serial import ROWS
from derive.printing import closed as printing
from derive.simplify.trig import factor_det, factor_list, product, sparse_det
from derive.spec.closed import ClosedChainSpec
from derive.spec.expr import parse_expression

DEFAULT_TOL = 1e-3        # relative singular value below which a matrix counts as rank deficient
TEXT_LIMIT = 600          # factors larger than this (op count) print in full only in latex/json
MAX_MINORS = 20


@dataclass
class Factor:
    expression: sp.Expr
    multiplicity: int
    variables: list[str]
    label: str


@dataclass
class Condition:
    """One family of singularities: det(matrix) = constant * prod(factor^multiplicity)."""

    kind: str                      # gain | loss | constraint | det_K
    matrix: str                    # what the determinant is of
    constant: sp.Expr | None = None
    factors: list[Factor] = field(default_factory=list)
    note: str = ""
    rows: list[str] = field(default_factory=list)
    minors: list["Condition"] = field(default_factory=list)
    available: bool = True         # False: too large to expand symbolically

    @property
    def determinant(self) -> sp.Expr | None:
        if self.constant is None:
            return None
        return product(self.constant, [(f.expression, f.multiplicity) for f in self.factors])


def _label(expr: sp.Expr, spec: ClosedChainSpec) -> str:
    names = {v.symbol: v for v in spec.variables}
    involved = [names[s] for s in expr.free_symbols if s in names]
    if not involved:
        return "architecture: a constant of the geometry"
    if expr in names:
        v = names[expr]
        return ("zero length" if v.type == "prismatic" else f"{v.name} = 0")
    if isinstance(expr, (sp.sin, sp.cos)) and len(expr.args) == 1:
        arg = printing.text(expr.args[0], spec)
        return f"{arg} = 0 or pi" if isinstance(expr, sp.sin) else f"{arg} = +-pi/2"
    return ""


def _factors(const_factors, spec: ClosedChainSpec) -> tuple[sp.Expr, list[Factor]]:
    const, factors = const_factors
    order = {v.symbol: i for i, v in enumerate(spec.variables)}
    out = []
    for f, k in factors:
        vs = sorted((s for s in f.free_symbols if s in order), key=order.get)
        out.append(Factor(f, k, [s.name for s in vs], _label(f, spec)))
    return const, out


class _ZeroSets:
    """Whether an expression vanishes wherever a factor does, decided at sample points on the
    factor's zero set (a one-dimensional Newton solve from random points). Used to find the
    factors several determinants share without expanding or dividing large polynomials."""

    def __init__(self, model: ClosedChainModel) -> None:
        self.model = model
        self.symbols = list(model.variables) + list(model.spec.symbols.values())
        self.defaults = {s: float(v) for s, v in model.parameter_values().items()}
        self.rng = np.random.default_rng(7)
        self._cache: dict = {}

    def _point(self) -> dict[sp.Symbol, float]:
        point = {}
        for v in self.model.spec.variables:
            point[v.symbol] = (self.rng.uniform(-np.pi, np.pi) if v.type == "revolute"
                               else self.rng.uniform(0.2, 1.5))
        for s, d in self.defaults.items():
            point[s] = d * self.rng.uniform(0.7, 1.3)
        return point

    def samples(self, f: sp.Expr, count: int = 3) -> list[dict[sp.Symbol, float]]:
        key = sp.srepr(f)
        if key in self._cache:
            return self._cache[key]
        free = sorted(f.free_symbols, key=sp.default_sort_key)
        out: list[dict[sp.Symbol, float]] = []
        fn = sp.lambdify(self.symbols, f, "math")
        for x in free:
            dfn = sp.lambdify(self.symbols, sp.diff(f, x), "math")
            for _ in range(10):
                if len(out) == count:
                    break
                point = self._point()
                for _ in range(40):
                    args = [point[s] for s in self.symbols]
                    try:
                        fv, dv = fn(*args), dfn(*args)
                    except (ValueError, ZeroDivisionError, OverflowError):
                        break
                    if abs(fv) < 1e-13:
                        out.append(dict(point))
                        break
                    if dv == 0:
                        break
                    point[x] -= fv / dv
            if len(out) == count:
                break
        self._cache[key] = out
        return out

    def vanishes_where(self, f: sp.Expr, g: sp.Expr) -> bool:
        pts = self.samples(f)
        if not pts:
            return False
        gn = sp.lambdify(self.symbols, g, "math")
        scale = max(abs(gn(*[p[s] for s in self.symbols])) for p in
                    (self._point() for _ in range(3))) or 1.0
        return all(abs(gn(*[p[s] for s in self.symbols])) <= 1e-7 * scale for p in pts)


def default_rows(model: ClosedChainModel) -> list[str]:
    """The rows of the output twist that are not identically zero: the linear ones when there
    are at least n of them (the seed's [J_V]_eq), else all of them."""
    nonzero = [name for r, name in enumerate(ROWS)
               if any(e != 0 for e in list(model.J[r, :]) + list(model.Jstar[r, :]))]
    linear = [r for r in nonzero if r.startswith("v")]
    return linear if len(linear) >= model.n else nonzero


ROW_GROUPS = {"position": ["vx", "vy", "vz"], "orientation": ["wx", "wy", "wz"],
              "planar": ["vx", "vy", "wz"], "all": list(ROWS)}


def parse_rows(text: str | list[str] | None, model: ClosedChainModel) -> list[str]:
    """Row names (vx,vy,...) or one of position, orientation, planar, all; None: default."""
    if text is None:
        return default_rows(model)
    if isinstance(text, str) and text.strip() in ROW_GROUPS:
        return list(ROW_GROUPS[text.strip()])
    names = text if isinstance(text, list) else [t.strip() for t in text.split(",")]
    bad = [n for n in names if n not in ROWS]
    if bad or not names or len(set(names)) != len(names):
        raise SpecError(f"rows must be distinct names among {', '.join(ROWS)} or one of "
                        f"{', '.join(ROW_GROUPS)}, got {','.join(names)!r}", field="--rows")
    return sorted(names, key=ROWS.index)


def gain_condition(model: ClosedChainModel) -> Condition:
    cond = Condition("gain", f"K* = d eta/d phi ({model.m} x {model.m})")
    if model.det_Kstar is None:
        cond.available = False
        cond.note = (f"K* is {model.m} x {model.m}: its determinant is evaluated numerically "
                     "(use --at)")
        return cond
    cond.constant, cond.factors = _factors(model.det_Kstar, model.spec)
    return cond


def det_K_condition(model: ClosedChainModel) -> Condition | None:
    if model.n != model.m:
        return None
    cond = Condition("det_K", f"K = d eta/d theta ({model.m} x {model.n})")
    if model.det_K is None:
        cond.available = False
        cond.note = "too large to expand symbolically"
        return cond
    cond.constant, cond.factors = _factors(model.det_K, model.spec)
    return cond


def _bordered(model: ClosedChainModel, rows: list[str]) -> sp.Matrix:
    idx = [ROWS.index(r) for r in rows]
    return model.Kstar.row_join(model.K).col_join(model.Jstar[idx, :].row_join(model.J[idx, :]))


def loss_condition(model: ClosedChainModel, rows: list[str]) -> Condition:
    cond = Condition("loss", "[[K*, K], [J*_R, J_R]] (det = det K* * det J_eq,R)", rows=rows)
    n = model.n
    if len(rows) < n:
        cond.available = False
        cond.note = (f"{len(rows)} rows for {n} actuated variables: J_eq,R always has a null "
                     "space; choose at least n rows")
        return cond
    if model.m + n > 6 or model.det_Kstar is None:
        cond.available = False
        cond.note = "too large to expand symbolically; rank J_eq is evaluated with --at"
        return cond
    subsets = list(itertools.combinations(rows, n))
    if len(subsets) > 1 and model.m + n > 4:
        cond.available = False
        cond.note = (f"{len(subsets)} minors of size {model.m + n}: choose {n} rows with "
                     "--rows for a symbolic condition; rank J_eq is evaluated with --at")
        return cond
    if len(subsets) > MAX_MINORS:
        cond.available = False
        cond.note = f"{len(subsets)} minors; choose fewer rows"
        return cond
    zeros = _ZeroSets(model)
    det_kstar = product(*model.det_Kstar)
    for subset in subsets:
        const, factors = _factors(factor_det(_bordered(model, list(subset))), model.spec)
        cond.minors.append(Condition("loss", f"rows {', '.join(subset)}", const, factors,
                                     rows=list(subset)))
    if len(subsets) == 1:
        only = cond.minors.pop()
        cond.constant, cond.factors = only.constant, only.factors
    else:
        # a factor of every minor makes all of them vanish: rank drops wherever it is zero
        cond.constant = sp.Integer(1)
        for f in cond.minors[0].factors:
            if all(zeros.vanishes_where(f.expression, minor.determinant)
                   for minor in cond.minors[1:]):
                cond.factors.append(Factor(f.expression, 1, f.variables, f.label))
        cond.note = (f"rank J_eq on {len(rows)} rows drops where all {len(subsets)} minors "
                     "vanish; listed: the factors common to all of them")
    for f in cond.factors:
        if f.variables and zeros.vanishes_where(f.expression, det_kstar):
            f.label = (f.label + "; " if f.label else "") + ("also a factor of det K*: "
                                                              "K* is singular there (gain)")
    return cond


def constraint_condition(model: ClosedChainModel) -> Condition:
    m, n = model.m, model.n
    cond = Condition("constraint", f"[K K*] ({m} x {n + m})")
    count = len(list(itertools.combinations(range(n + m), m)))
    if m > SYMBOLIC_DET_MAX or count > MAX_MINORS or model.det_Kstar is None:
        cond.available = False
        cond.note = f"{count} minors of size {m}: rank [K K*] is evaluated with --at"
        return cond
    C = model.constraint_jacobian
    minors = [sparse_det(sp.Matrix.hstack(*[C[:, c] for c in cols]))
              for cols in itertools.combinations(range(n + m), m)]
    minors = [g for g in minors if g != 0]
    cond.note = f"rank [K K*] < {m} where all {count} minors of size {m} vanish"
    cond.constant = sp.Integer(1)
    if minors:
        # candidates: the factors of the smallest minor; kept if every other minor vanishes
        # on their zero set
        zeros = _ZeroSets(model)
        first = min(minors, key=sp.count_ops)
        _, candidates = _factors(factor_list(first), model.spec)
        cond.factors = [f for f in candidates
                        if all(zeros.vanishes_where(f.expression, g) for g in minors)]
    if not cond.factors:
        cond.note += ("; they share no factor, so constraint singularities are isolated "
                      "solutions of the minors with eta = 0 (classify one with --at)")
    return cond


# -- classification at a configuration ------------------------------------------------------
@dataclass
class Classification:
    values: dict[str, float]
    residual: float
    solved_passive: bool
    tol: float
    kstar_sv: np.ndarray
    constraint_rank: int
    rows: list[str]
    jeq_sv: np.ndarray | None
    null_passive: list[np.ndarray]         # basis of the null space of K* (gain)
    gained_velocity: list[np.ndarray]      # J* times each: the gained output twists
    lost_directions: list[np.ndarray]
    lost_motions: list[np.ndarray]
    kinds: list[str]

    @property
    def kstar_ratio(self) -> float:
        return _ratio(self.kstar_sv)

    @property
    def label(self) -> str:
        return ", ".join(self.kinds) if self.kinds else "regular"


def _ratio(sv: np.ndarray) -> float:
    return 0.0 if sv.size == 0 or sv[0] == 0 else float(sv[-1] / sv[0])


def _rank(sv: np.ndarray, tol: float, scale: float | None = None) -> int:
    """Singular values above tol times ``scale`` (default: the largest of them)."""
    ref = (sv[0] if sv.size else 0.0) if scale is None else scale
    return 0 if ref == 0 else int(np.sum(sv > tol * ref))


def classify(model: ClosedChainModel, theta, phi, rows: list[str], tol: float = DEFAULT_TOL,
             values: dict[str, float] | None = None, solved_passive: bool = False
             ) -> Classification:
    theta = np.asarray(theta, dtype=float)
    phi = np.asarray(phi, dtype=float)
    idx = [ROWS.index(r) for r in rows]
    K, Ks = model.numeric("K", theta, phi), model.numeric("Kstar", theta, phi)
    J, Js = model.numeric("J", theta, phi)[idx], model.numeric("Jstar", theta, phi)[idx]
    residual = float(np.max(np.abs(model.numeric("eta", theta, phi))))
    _, ks_sv, ks_vt = np.linalg.svd(Ks)
    c_sv = np.linalg.svd(np.hstack([K, Ks]), compute_uv=False)
    m, n = model.m, model.n
    kinds: list[str] = []
    # K* and J_eq are judged against the size of the whole constraint and output Jacobians,
    # so a 1 x 1 K* or a single-column J_eq can be rank deficient too
    crank = _rank(c_sv, tol)
    ks_rank = _rank(ks_sv, tol, c_sv[0] if c_sv.size else 0.0)
    gain = ks_rank < m
    jeq_sv = None
    lost_dirs: list[np.ndarray] = []
    lost_motions: list[np.ndarray] = []
    null: list[np.ndarray] = []
    gained: list[np.ndarray] = []
    target = min(len(rows), n)
    if gain:
        Js_full = model.numeric("Jstar", theta, phi)
        null = [ks_vt[k] for k in range(ks_rank, m)]
        gained = [Js_full @ v for v in null]
        # both: an actuated motion compatible with the constraints that leaves the output still
        S = np.vstack([np.hstack([K, Ks]), np.hstack([J, Js])])
        _, s_sv, s_vt = np.linalg.svd(S)
        s_rank = _rank(s_sv, tol)
        basis = s_vt[s_rank:]
        loss = len(rows) >= n and basis.size and np.linalg.norm(basis[:, :n], axis=1).max() > 1e-3
        if crank < m:
            kinds.append("constraint")
        kinds.append("gain")
        if loss:
            kinds.append("loss")
            lost_motions = [v[:n] / np.linalg.norm(v[:n]) for v in basis
                            if np.linalg.norm(v[:n]) > 1e-3]
    else:
        Jeq = J - Js @ np.linalg.solve(Ks, K)
        u, jeq_sv, vt = np.linalg.svd(Jeq)
        out_scale = max(jeq_sv[0] if jeq_sv.size else 0.0,
                        float(np.linalg.norm(np.hstack([J, Js]), 2)))
        r = _rank(jeq_sv, tol, out_scale)
        if r < target:
            kinds.append("loss")
            lost_dirs = [u[:, k] for k in range(r, u.shape[1])] if len(rows) <= n else \
                [u[:, k] for k in range(r, target)]
            lost_motions = [vt[k] for k in range(r, vt.shape[0])]
    return Classification(values=values or {}, residual=residual, solved_passive=solved_passive,
                          tol=tol, kstar_sv=ks_sv, constraint_rank=crank, rows=rows,
                          jeq_sv=jeq_sv, null_passive=null, gained_velocity=gained,
                          lost_directions=lost_dirs, lost_motions=lost_motions, kinds=kinds)


def parse_at(text: str, spec: ClosedChainSpec) -> tuple[dict[str, float], dict[str, float]]:
    """``name=value,...`` -> (variable values, parameter overrides)."""
    variables = {v.name for v in spec.variables}
    out: dict[str, float] = {}
    params: dict[str, float] = {}
    for item in text.split(","):
        if not item.strip():
            continue
        if "=" not in item:
            raise SpecError(f"expected name=value, got {item.strip()!r}", field="--at")
        name, value = (t.strip() for t in item.split("=", 1))
        if name not in variables and name not in spec.parameters:
            raise SpecError(f"unknown name {name!r} (variables: {', '.join(sorted(variables))};"
                            f" parameters: {', '.join(spec.parameters) or 'none'})",
                            field="--at")
        if name in out or name in params:
            raise SpecError(f"{name!r} given twice", field="--at")
        try:
            v = parse_expression(value, {})
            number = float(v)
        except (SpecError, TypeError, ValueError):
            raise SpecError(f"{name}: {value!r} is not a number", field="--at") from None
        if not np.isfinite(number):
            raise SpecError(f"{name}: {value!r} is not finite", field="--at")
        (out if name in variables else params)[name] = number
    return out, params


def configuration_at(model: ClosedChainModel, values: dict[str, float]
                     ) -> tuple[np.ndarray, np.ndarray, bool]:
    """(theta, phi, solved): all actuated values must be given; missing passive values are
    solved by Newton from the home configuration's."""
    spec = model.spec
    missing = [v.name for v in spec.actuated if v.name not in values]
    if missing:
        raise SpecError(f"give every actuated variable; missing {', '.join(missing)}",
                        field="--at")
    theta = np.array([values[v.name] for v in spec.actuated])
    absent = [v.name for v in spec.passive if v.name not in values]
    if not absent:
        return theta, np.array([values[v.name] for v in spec.passive]), False
    try:
        _, phi_home = home_configuration(model)
    except SpecError as exc:
        raise SpecError(f"with the values given, {exc.message}", field="--at") from None
    guess = np.array([values.get(v.name, phi_home[i]) for i, v in enumerate(spec.passive)])
    sol = solve_passive(model, theta, guess)
    if sol.status != 0:
        raise SpecError(f"cannot solve {', '.join(absent)} from the home configuration; give "
                        "them", field="--at")
    return theta, sol.phi, True


def conditions(model: ClosedChainModel, rows: list[str]) -> list[Condition | None]:
    """Gain, loss (on ``rows``), constraint and det K conditions, in that order (None where a
    condition does not apply)."""
    return [gain_condition(model), loss_condition(model, rows), constraint_condition(model),
            det_K_condition(model)]


def model_with(spec: ClosedChainSpec, overrides: dict[str, float],
                numeric: bool = False) -> ClosedChainModel:
    if not overrides:
        return ClosedChainModel(spec, numeric_geometry=numeric)
    params = dict(spec.parameters)
    params.update({k: sp.Float(v) for k, v in overrides.items()})
    return ClosedChainModel(dataclasses.replace(spec, parameters=params),
                            numeric_geometry=numeric)
