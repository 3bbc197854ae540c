"""Factored Jacobian determinants (square task) and maximal minors (redundant arms).

The route, for a chosen set of task rows:

1. Numbers first (:mod:`.frames`, random geometry and configurations): the generic rank, the
   rows when none are given, and which frames and reference points leave every maximal minor
   unchanged (all of them for the full twist; only frames for the position rows).
2. For each admissible reference point, the zero pattern shared by the Jacobian in every
   admissible frame gives the coarse blocks (at the wrist centre: det J = det J11 * det J22).
   Each block is then expressed in the frame where its entries are shortest (checked to keep
   the block's determinant), split again by its own zeros, and the cheapest point wins.
3. Each small block's determinant is computed in the ring of s_i, c_i and factored there
   (:mod:`derive.simplify.trig`), never by simplifying an expanded determinant.

Twists are [v; w]; rows are named ``vx vy vz wx wy wz`` (:data:`derive.serial.ROWS`).
"""
from __future__ import annotations

import weakref
from dataclasses import dataclass, field, replace
from functools import lru_cache
from itertools import combinations
from math import prod

import numpy as np
import sympy as sp

from derive.analysis.singularities import blocks
from derive.analysis.singularities.frames import (NumericChain, cross, maximal_minors,
                                                  numeric_rank, row_indices)
from derive.errors import SpecError
from derive.kinematics.serial import ROWS, Frame, Point, SerialModel
from derive.simplify.trig import NotTrigPolynomial, TrigRing

ROW_SETS: dict[str, tuple[str, ...]] = {
    "all": ROWS, "position": ROWS[:3], "orientation": ROWS[3:], "planar": ("vx", "vy", "wz")}
# Task spaces tried, in order, when the arm has fewer independent rows than six.
TASKS: tuple[tuple[str, ...], ...] = (ROWS[:3], ROWS[3:], ("vx", "vy", "wz"), ("vx", "vy"),
                                      ("vx", "vy", "vz", "wz"))
SEED = 20240917           # generic numbers are pseudo-random but fixed: output is reproducible
SAMPLES = 3


@dataclass(frozen=True)
class Factor:
    """One factor of a determinant: ``expr`` in sin/cos of joint sums, ``poly`` its form in
    the ring (None for the sum-of-squares remainder of a redundant arm)."""

    expr: sp.Expr
    multiplicity: int
    joints: tuple[int, ...]               # 0-based joint indices it depends on
    poly: sp.Poly | None = None


@dataclass(frozen=True)
class Block:
    """A diagonal block of the Jacobian used for the determinant, and the frame it was
    expressed in."""

    rows: tuple[str, ...]
    joints: tuple[int, ...]
    frame: Frame


@dataclass(frozen=True)
class Determinant:
    """determinant = constant * prod(factor.expr ** factor.multiplicity)."""

    columns: tuple[int, ...]              # joints (0-based) whose columns form the matrix
    constant: sp.Expr
    factors: tuple[Factor, ...]
    architecture: tuple[tuple[sp.Expr, int], ...] = ()   # joint-free factors of constant
    point: Point | None = None
    blocks: tuple[Block, ...] = ()
    block_sign: int = 1                   # det = block_sign * prod(det(block))
    rows: tuple[str, ...] = ()            # a tall chain's minor: the rows it keeps

    @property
    def expr(self) -> sp.Expr:
        return self.constant * sp.Mul(*[f.expr ** f.multiplicity for f in self.factors])

    @property
    def is_zero(self) -> bool:
        return self.constant == 0


@dataclass(frozen=True)
class Singularities:
    """The symbolic result: det J over ``rows`` (square) or, for a redundant arm, the Gram
    determinant det(J J^T) = sum of squared maximal minors, with the minors themselves."""

    model: SerialModel
    ring: TrigRing
    rows: tuple[str, ...]
    determinant: Determinant
    minors: tuple[Determinant, ...] = ()
    floats: bool = False
    setup: "Setup | None" = field(default=None, repr=False, compare=False)

    @property
    def redundant(self) -> bool:
        """Singular where every maximal minor vanishes (more joints than rows, or more rows
        than joints: see :attr:`tall`)."""
        return bool(self.minors)

    @property
    def tall(self) -> bool:
        """Fewer joints than rows: the minors are the N x N ones over row subsets and the
        determinant is det(J^T J)."""
        return bool(self.minors) and bool(self.minors[0].rows)

    @property
    def manipulability(self) -> sp.Expr:
        """w = sqrt(det(J J^T)); |det J| for a square task."""
        if self.redundant:
            return sp.sqrt(self.determinant.expr)
        return sp.Abs(self.determinant.expr)


def parse_rows(text: str) -> tuple[str, ...]:
    """``vx,vy,wz`` or ``position`` / ``orientation`` / ``planar`` / ``all``, in ROWS order."""
    chosen: list[str] = []
    for item in (t.strip() for t in text.split(",")):
        if not item:
            continue
        if item in ROW_SETS:
            chosen += ROW_SETS[item]
        elif item in ROWS:
            chosen.append(item)
        else:
            raise SpecError(f"unknown row {item!r}; rows are {' '.join(ROWS)} or "
                            f"{', '.join(ROW_SETS)}", field="--rows")
    if not chosen:
        raise SpecError("no rows given", field="--rows")
    if len(set(chosen)) != len(chosen):
        raise SpecError(f"row listed twice in {text!r}", field="--rows")
    return tuple(r for r in ROWS if r in chosen)


# -- setup: the numeric questions --------------------------------------------------------------
@dataclass
class Setup:
    model: SerialModel
    ring: TrigRing
    rows: tuple[str, ...]
    rank: int
    chain: NumericChain                    # geometry at generic (random) values
    samples: list[np.ndarray]
    frames: list[tuple[Frame, int]]        # admissible (label, motion position)
    points: list[tuple[Point, int]]       # admissible; those on more trailing axes first
    jacobians: dict = field(default_factory=dict)
    sizes: dict = field(default_factory=dict)
    values: dict = field(default_factory=dict)
    transforms: list = field(default_factory=list)    # chain.transforms at each sample

    def numeric(self, fpos: int, ppos: int) -> list[np.ndarray]:
        """The rows of the Jacobian at the sample configurations, frame and point given by
        motion position."""
        key = (fpos, ppos)
        if key not in self.values:
            if not self.transforms:                  # the frames at each sample, once
                self.transforms = [self.chain.transforms(q) for q in self.samples]
            self.values[key] = [self.chain.jacobian(q, fpos, ppos, Ts=T)[row_indices(self.rows)]
                                for q, T in zip(self.samples, self.transforms)]
        return self.values[key]

    def jacobian(self, frame: Frame, point: Point) -> sp.Matrix:
        key = (frame, point)
        if key not in self.jacobians:
            self.jacobians[key] = self.model.jacobian(frame, point)[row_indices(self.rows), :]
        return self.jacobians[key]

    def terms(self, frame: Frame, point: Point) -> tuple[list[list[int]], list[list[bool]]]:
        """:func:`terms` of every entry of :meth:`jacobian` and its nonzero pattern, computed
        once: each maximal minor of a redundant arm compares the same frames and points."""
        key = (frame, point)
        if key not in self.sizes:
            M = self.jacobian(frame, point)
            self.sizes[key] = ([[terms(e) for e in row] for row in M.tolist()], _pattern(M))
        return self.sizes[key]


def generic_values(model: SerialModel, rng: np.random.Generator) -> dict[sp.Symbol, float]:
    """Random values for the symbolic geometry, so that 'generic' means generic."""
    if model.numeric_geometry:
        return {}
    return {model.spec.symbols[k]: float(rng.uniform(0.5, 1.5)) for k in model.spec.parameters}


def random_configuration(model: SerialModel, rng: np.random.Generator) -> np.ndarray:
    return np.array([rng.uniform(-np.pi, np.pi) if ax.type == "revolute" else
                     rng.uniform(0.2, 1.2) for ax in model.axes])


def prepare(model: SerialModel, rows: tuple[str, ...] | None = None) -> Setup:
    rng = np.random.default_rng(SEED)
    chain = NumericChain(model, generic_values(model, rng))
    samples = [random_configuration(model, rng) for _ in range(SAMPLES)]
    full = [chain.jacobian(q) for q in samples]
    if rows is None:
        rows, rank = _default_rows(full, model.n)
    else:
        rank = min(numeric_rank(J[row_indices(rows)]) for J in full)
        # fewer joints than rows is a task (the rank drops where all N x N minors vanish),
        # unless a row never moves: then the rows were mistaken
        scale = max(np.abs(J).max() for J in full)
        dead = any(max(abs(J[i]).max() for J in full) <= 1e-12 * scale
                   for i in row_indices(rows))
        if rank < len(rows) and (rank != model.n or dead):
            raise SpecError(f"rows {' '.join(rows)} have rank {rank} < {len(rows)} at every "
                            "configuration (their determinant is identically zero); choose "
                            "fewer or other rows", file=model.spec.path, field="--rows")
    if rank == 0:
        raise SpecError("the Jacobian is zero", file=model.spec.path)
    revolute = [ax.type == "revolute" for ax in model.axes]
    params = [] if model.numeric_geometry else [model.spec.symbols[k]
                                                for k in model.spec.parameters]
    ring = TrigRing(model.q, revolute, params)
    setup = Setup(model, ring, rows, rank, chain, samples, [], [])
    setup.frames, setup.points = _admissible(setup)
    return setup


def _default_rows(full: list[np.ndarray], n: int) -> tuple[tuple[str, ...], int]:
    rank = max(numeric_rank(J) for J in full)
    candidates = [ROWS] if rank == 6 else [t for t in TASKS if len(t) == rank]
    for rows in candidates:
        if all(numeric_rank(J[row_indices(rows)]) == rank for J in full):
            return rows, rank
    if rank == n:
        # fewer joints than task rows (a 5-joint arm): keep every row that moves at all; the
        # rank drops where all N x N minors over row subsets vanish
        scale = max(np.abs(J).max() for J in full)
        live = tuple(r for r, i in zip(ROWS, range(6))
                     if max(np.abs(J[i]).max() for J in full) > 1e-12 * scale)
        return live, rank
    chosen: list[str] = []
    for r in ROWS:
        trial = [x for x in ROWS if x in chosen or x == r]
        if all(numeric_rank(J[row_indices(trial)]) == len(trial) for J in full):
            chosen.append(r)
    return tuple(chosen), rank


def _admissible(setup: Setup) -> tuple[list[tuple[Frame, int]], list[tuple[Point, int]]]:
    """Frames and points at which every maximal minor of the rows equals its value at
    (base, tool): the transforms between them have unit determinant on these rows."""
    model = setup.model
    if len(setup.rows) > setup.rank:
        return _admissible_tall(setup)
    idx = row_indices(setup.rows)
    frames: dict[int, Frame] = {}
    for label in [*range(model.n + 1), "base", "tool"]:
        frames.setdefault(model.position_of(label), label)
    points: dict[int, Point] = {}
    labels: list[Point] = ["tool", *range(model.n, -1, -1)]
    if has_wrist(model):
        labels.insert(0, "wrist")
    for label in labels:
        points.setdefault(model.point_position(label), label)
    Ts = [setup.chain.transforms(q) for q in setup.samples]
    ref = [maximal_minors(setup.chain.jacobian(q, Ts=T)[idx]) for q, T in zip(setup.samples, Ts)]

    def same(fpos: int, ppos: int) -> bool:
        for q, T, m0 in zip(setup.samples, Ts, ref):
            m = maximal_minors(setup.chain.jacobian(q, fpos, ppos, Ts=T)[idx])
            if not np.allclose(m, m0, rtol=1e-8, atol=1e-10 * max(1.0, np.abs(m0).max())):
                return False
        return True

    tool = model.position_of("tool")
    ok_frames = [(label, pos) for pos, label in frames.items() if same(pos, tool)]
    ok_points = [(label, pos) for pos, label in points.items() if same(0, pos)]
    # points on the last joints' axes first (the wrist centre, a planar arm's last axis):
    # those joints then move it not at all, and their columns lose their linear part
    trailing = {pos: _axes_through(setup, pos, Ts) for _, pos in ok_points}
    ok_points.sort(key=lambda p: -trailing[p[1]])
    return ok_frames, ok_points


def _admissible_tall(setup: Setup) -> tuple[list[tuple[Frame, int]], list[tuple[Point, int]]]:
    """Frames and points for a chain with fewer joints than rows.

    Its row-subset minors change with the frame and the point, but their common factors do
    not where the change is unimodular over the ring (J' = A(q) J, det A = 1, A^-1
    polynomial: by Cauchy-Binet each minor of J' is a ring combination of minors of J and
    back). A rotation is, on rows closed under it (all six, position, orientation); moving
    the point (v' = v + w x r) is, on all six rows or on angular rows only. Other row sets
    keep the base frame and the tool point."""
    model = setup.model
    rows = set(setup.rows)
    linear, angular = set(ROWS[:3]), set(ROWS[3:])
    frames: dict[int, Frame] = {}
    if rows in (set(ROWS), linear, angular):
        for label in [*range(model.n + 1), "base", "tool"]:
            frames.setdefault(model.position_of(label), label)
    else:
        frames[model.position_of("base")] = "base"
    points: dict[int, Point] = {}
    if rows == set(ROWS) or rows <= angular:
        labels: list[Point] = ["tool", *range(model.n, -1, -1)]
        if has_wrist(model):
            labels.insert(0, "wrist")
        for label in labels:
            points.setdefault(model.point_position(label), label)
    else:
        points[model.point_position("tool")] = "tool"
    ok_frames = [(label, pos) for pos, label in frames.items()]
    ok_points = [(label, pos) for pos, label in points.items()]
    Ts = [setup.chain.transforms(q) for q in setup.samples]
    trailing = {pos: _axes_through(setup, pos, Ts) for _, pos in ok_points}
    ok_points.sort(key=lambda p: -trailing[p[1]])
    return ok_frames, ok_points


def _axes_through(setup: Setup, pos: int, Ts: list[list[np.ndarray]]) -> int:
    """How many of the last joints are revolute with axes through the origin at ``pos``."""
    count = 0
    for k in range(setup.model.n - 1, -1, -1):
        if setup.model.axes[k].type != "revolute":
            break
        for T in Ts:
            dirs, points = setup.chain.axes(None, T)
            if np.linalg.norm(cross(dirs[k], T[pos][:3, 3] - points[k])) > 1e-9:
                return count
        count += 1
    return count


def has_wrist(model: SerialModel) -> bool:
    """True when the last three joint axes meet at a frame origin (a spherical wrist)."""
    try:
        model.wrist_position
    except ValueError:
        return False
    return True


# -- the symbolic determinant ------------------------------------------------------------------
@lru_cache(maxsize=1 << 16)
def terms(expr: sp.Expr) -> int:
    """How many monomials ``expr`` becomes in the ring, estimated from its tree (memoised:
    the Jacobians in the frames and at the points compared share most subexpressions)."""
    if expr.is_Add:
        return sum(terms(a) for a in expr.args)
    if expr.is_Mul:
        return prod(terms(a) for a in expr.args)
    if expr.is_Pow and expr.exp.is_Integer and expr.exp > 0:
        return terms(expr.base) ** int(expr.exp)
    if isinstance(expr, (sp.sin, sp.cos)):
        n = len(expr.args[0].free_symbols)
        return 2 ** max(n - 1, 0)
    return 1


def _cost(T: list[list[int]], nonzero: list[list[bool]]) -> tuple[int, blocks.Split | None]:
    """Block split of the ``nonzero`` pattern and, over its blocks, the permanent of the
    entries' :func:`terms` ``T`` (the terms a cofactor expansion multiplies out)."""
    s = blocks.split(nonzero)
    if s is None:
        return 0, None
    total = 0
    for r, c in s.blocks:
        total += blocks.permanent([[T[i][j] for j in c] for i in r])
    return total, s


def _pattern(M: sp.Matrix) -> list[list[bool]]:
    return [[e != 0 for e in row] for row in M.tolist()]


@dataclass
class _Plan:
    cost: int
    point: tuple[Point, int]
    parts: list[tuple[tuple[int, ...], tuple[int, ...], Frame]]   # coarse block, its frame
    sign: int


def _plan(setup: Setup, columns: tuple[int, ...]) -> _Plan | None:
    """The cheapest reference point, coarse blocks and per-block frames for ``columns``."""
    best: _Plan | None = None
    for point in setup.points:
        plan = _plan_at(setup, columns, point)
        if plan is not None and (best is None or plan.cost < best.cost):
            best = plan
        if best is not None and max(len(r) for r, _, _ in best.parts) <= 3:
            break                  # decoupled into blocks of three: good enough, stop looking
    return best


def _plan_at(setup: Setup, columns: tuple[int, ...], point: tuple[Point, int]) -> _Plan | None:
    nonzero = [setup.terms(f, point[0])[1] for f, _ in setup.frames]
    r = len(columns)
    pattern = [[any(P[i][columns[j]] for P in nonzero) for j in range(r)] for i in range(r)]
    coarse = blocks.split(pattern)
    if coarse is None:
        return None
    # the rows at the samples, frame by frame: (frames, samples, rows, columns)
    numeric = np.array([setup.numeric(fpos, point[1]) for _, fpos in setup.frames]
                       )[:, :, :, list(columns)]
    total, parts = 0, []
    for rows_b, cols_b in coarse.blocks:
        # the block's determinant in every frame at every sample, one call (each matrix's
        # determinant is the number np.linalg.det gives it alone); the first frame's is
        # the reference
        dets = np.linalg.det(numeric[:, :, list(rows_b)][:, :, :, list(cols_b)])
        ref = dets[0]
        best = None
        for (f, _), vals in zip(setup.frames, dets):
            if not np.allclose(vals, ref, rtol=1e-8, atol=1e-12 * max(1.0, np.abs(ref).max())):
                continue
            T, P = setup.terms(f, point[0])
            c, _ = _cost([[T[i][columns[j]] for j in cols_b] for i in rows_b],
                         [[P[i][columns[j]] for j in cols_b] for i in rows_b])
            if best is None or c < best[0]:
                best = (c, f)
        assert best is not None        # the reference frame always qualifies
        total += best[0]
        parts.append((rows_b, cols_b, best[1]))
    return _Plan(total, point, parts, coarse.sign)


def determinant(setup: Setup, columns: tuple[int, ...]) -> Determinant:
    """det of the rows x ``columns`` submatrix, factored."""
    plan = _plan(setup, columns)
    if plan is None:
        return Determinant(columns, sp.Integer(0), ())
    ring = setup.ring
    sign = plan.sign
    polys: list[tuple[tuple[sp.Symbol, ...], dict]] = []
    used: list[Block] = []
    for rows_b, cols_b, frame in plan.parts:
        M = setup.jacobian(frame, plan.point[0])[:, list(columns)][list(rows_b), list(cols_b)]
        used.append(Block(tuple(setup.rows[i] for i in rows_b),
                          tuple(columns[j] for j in cols_b), frame))
        fine = blocks.split(_pattern(M))
        if fine is None:
            return Determinant(columns, sp.Integer(0), (), point=plan.point[0])
        sign *= fine.sign
        for r, c in fine.blocks:
            polys.append(_ring_det(ring, M[list(r), list(c)]))
    det = _assemble(setup, columns, sp.Integer(sign), polys, plan.point[0], tuple(used))
    return replace(det, block_sign=plan.sign)


def _ring_det(ring: TrigRing, M: sp.Matrix) -> tuple[tuple[sp.Symbol, ...], dict]:
    return ring.det_terms(M)


def _assemble(setup: Setup, columns, constant: sp.Expr,
              polys: list[tuple[tuple[sp.Symbol, ...], dict]], point, used) -> Determinant:
    """The blocks' determinants (generators, terms) factored in the ring and collected."""
    ring = setup.ring
    collected: dict[sp.Poly, int] = {}
    k = sp.Integer(1)
    gens = ring.gens                       # one set of generators for all
    where = {g: n for n, g in enumerate(gens)}
    for block_gens, terms in polys:
        moved = [where[g] for g in block_gens]
        full = {}
        for monom, coeff in terms.items():
            m = [0] * len(gens)
            for n, e in zip(moved, monom):
                m[n] = e
            full[tuple(m)] = coeff
        c, parts = ring.factor_terms(gens, full)
        k *= c
        for F, m in parts:
            collected[F] = collected.get(F, 0) + m
    if k == 0:
        return Determinant(columns, sp.Integer(0), (), point=point, blocks=used)
    factors, architecture = [], []
    for F, m in collected.items():
        joints = ring.joints(F)
        if not joints:
            expr = ring.to_expr(F)
            if not expr.free_symbols:    # a number (sqrt(2)): part of the constant, no condition
                k *= expr ** m
                continue
            architecture.append((_decimals(expr) if ring.saw_float else expr, m))
            continue
        scale, F, expr = present(ring, F)
        k *= scale ** m
        factors.append(Factor(expr, m, joints, F))
    factors.sort(key=lambda f: _Ordered((f.joints[::-1], len(f.poly.terms())), f.expr))
    architecture.sort(key=lambda t: str(t[0]))
    number = constant * k
    if ring.saw_float:
        number = sp.Float(number.evalf(15), 15) if not number.is_Integer else number
    const = number * sp.Mul(*[e ** m for e, m in architecture])
    return Determinant(columns, const, tuple(factors), tuple(architecture), point, used)


class _Ordered:
    """Sort key (head, str(expr)), the expression printed only to break a tie in head (the
    sum of squared minors of a 7-joint arm is long to print)."""

    __slots__ = ("head", "expr", "_text")

    def __init__(self, head: tuple, expr: sp.Expr) -> None:
        self.head, self.expr, self._text = head, expr, None

    def text(self) -> str:
        if self._text is None:
            self._text = str(self.expr)
        return self._text

    def __lt__(self, other: "_Ordered") -> bool:
        if self.head != other.head:
            return self.head < other.head
        return self.text() < other.text()


_PRESENTED: "weakref.WeakKeyDictionary[TrigRing, dict]" = weakref.WeakKeyDictionary()


def present(ring: TrigRing, F: sp.Poly) -> tuple[sp.Rational, sp.Poly, sp.Expr]:
    """F = scale * G with G printed as people write it: the sign with fewer minus signs,
    and, when the geometry had decimals, largest coefficient 1 (decimals back).

    Memoised per ring (the minors of a redundant arm share factors): by F and what of the
    ring the result depends on (whether it met decimals, its generators)."""
    memo = _PRESENTED.setdefault(ring, {})
    key = (F, ring.saw_float, ring.gens)
    got = memo.get(key)
    if got is None:
        got = memo[key] = _present(ring, F)
    return got


def _present(ring: TrigRing, F: sp.Poly) -> tuple[sp.Rational, sp.Poly, sp.Expr]:
    scale = sp.Integer(1)
    if ring.saw_float:
        top = max(abs(sp.Rational(c)) for c in F.coeffs())
        scale, F = top, F * (1 / top)
    terms = ring.contraction(F)          # contracted once: -F's are these negated
    floats = ring.saw_float
    # the sign is decided on the printed terms; with decimals the decimal form has the same
    # terms and signs, so it is built first and decides unless the count is a tie (the tie
    # rule reads the first term in sympy's order: there the exact form decides, as always)
    expr = ring.contracted_terms(terms, floats=floats)
    args = sp.Add.make_args(expr)
    neg = sum(1 for t in args if _negative(t))
    if floats and 2 * neg == len(args):
        floats = False
        expr = ring.contracted_terms(terms)
        args = sp.Add.make_args(expr)
        neg = sum(1 for t in args if _negative(t))
    if 2 * neg > len(args) or (2 * neg == len(args) and _negative(_first_term(expr))):
        scale, F = -scale, -F
        terms = {k: -v for k, v in terms.items()}
        return scale, F, ring.contracted_terms(terms, floats=ring.saw_float)
    return scale, F, ring.contracted_terms(terms, floats=True) if ring.saw_float and not floats \
        else expr


def _negative(term: sp.Expr) -> bool:
    """``term.could_extract_minus_sign()`` for a term of a printed factor: a product's is
    the sign of its numeric coefficient (sympy's method first builds -term to compare it
    with term, which only an infinite coefficient makes equal)."""
    if term.is_Mul:
        c = term.args[0]
        return bool(c.is_Number and c < 0)   # a Float's sign without an assumption query
    return term.could_extract_minus_sign()


def _first_term(expr: sp.Expr) -> sp.Expr:
    args = expr.as_ordered_terms() if expr.is_Add else [expr]
    return args[0]


def _decimals(expr: sp.Expr) -> sp.Expr:
    return expr.xreplace({r: sp.Float(r, 15) for r in expr.atoms(sp.Rational)
                          if not r.is_Integer})


# -- the whole analysis ----------------------------------------------------------------------
def analyse(model: SerialModel, rows: tuple[str, ...] | None = None) -> Singularities:
    """Factored det J over ``rows`` (chosen automatically when None), or the maximal minors
    and det(J J^T) when the arm has more joints than independent rows."""
    try:
        return _analyse(model, rows)
    except NotTrigPolynomial as exc:
        raise SpecError(f"cannot factor this chain's determinant: {exc}",
                        file=model.spec.path) from None


def _analyse(model: SerialModel, rows: tuple[str, ...] | None) -> Singularities:
    setup = prepare(model, rows)
    if len(setup.rows) > setup.rank:
        return _tall(setup)
    if setup.rank == model.n:
        det = determinant(setup, tuple(range(model.n)))
        return Singularities(model, setup.ring, setup.rows, det, (), setup.ring.saw_float, setup)
    minors = tuple(_minor(setup, cols) for cols in combinations(range(model.n), setup.rank))
    gram = _gram(setup, minors)
    return Singularities(model, setup.ring, setup.rows, gram, minors, setup.ring.saw_float,
                         setup)


def _tall(setup: Setup) -> Singularities:
    """A chain with fewer joints than rows: the N x N minors over every row subset, all in
    the one frame and at the one point where J is shortest (their common factors do not
    depend on that choice, see :func:`_admissible_tall`), and det(J^T J) = sum of their
    squares (Cauchy-Binet)."""
    n = setup.model.n
    columns = tuple(range(n))
    point = setup.points[0]            # the point on the most trailing axes
    frame = min(setup.frames, key=lambda f: sum(
        terms(e) for e in setup.jacobian(f[0], point[0])))
    minors = []
    for subset in combinations(setup.rows, n):
        sub = replace(setup, rows=subset, frames=[frame], points=[point], jacobians={},
                      sizes={}, values={})
        M = setup.jacobian(frame[0], point[0])
        sub.jacobians[(frame[0], point[0])] = M[[setup.rows.index(r) for r in subset], :]
        idx = row_indices(subset)
        values = [np.linalg.det(setup.chain.jacobian(q, frame[1], point[1])[idx])
                  for q in setup.samples]
        scale = max(np.abs(setup.chain.jacobian(q, frame[1], point[1])).max()
                    for q in setup.samples)
        if max(abs(v) for v in values) < 1e-10 * scale ** n:
            det = Determinant(columns, sp.Integer(0), ())
        else:
            det = determinant(sub, columns)
        minors.append(replace(det, rows=subset))
    gram = _gram(setup, tuple(minors))
    return Singularities(setup.model, setup.ring, setup.rows, gram, tuple(minors),
                         setup.ring.saw_float, setup)


def _minor(setup: Setup, columns: tuple[int, ...]) -> Determinant:
    full = setup.numeric(0, setup.model.position_of("tool"))   # the rows at each sample
    values = [np.linalg.det(J[:, list(columns)]) for J in full]
    scale = max(np.abs(J).max() for J in full)
    if max(abs(v) for v in values) < 1e-10 * scale ** len(columns):
        return Determinant(columns, sp.Integer(0), ())
    return determinant(setup, columns)


def _gram(setup: Setup, minors: tuple[Determinant, ...]) -> Determinant:
    """det(J J^T) = sum of squared minors = g^2 * sum((minor / g)^2), g their common part."""
    live = [m for m in minors if not m.is_zero]
    if not live:
        return Determinant(tuple(range(setup.model.n)), sp.Integer(0), ())

    def common(lists):
        keys = set(lists[0])
        for d in lists[1:]:
            keys &= set(d)
        return {k: min(d[k] for d in lists) for k in keys}

    joint = common([{f.poly: f.multiplicity for f in m.factors} for m in live])
    arch = common([dict(m.architecture) for m in live])
    g_factors = {f.poly: f for f in live[0].factors if f.poly in joint}
    g_arch = sp.Mul(*[e ** k for e, k in arch.items()])
    rest_terms = []
    for m in live:
        reduced = (m.constant / g_arch) * sp.Mul(*[
            f.expr ** (f.multiplicity - joint.get(f.poly, 0)) for f in m.factors])
        rest_terms.append(reduced ** 2)
    remainder = sp.Add(*rest_terms)
    factors = [Factor(f.expr, 2 * joint[p], f.joints, f.poly) for p, f in g_factors.items()]
    constant = g_arch ** 2
    involved = sorted({j for m in live for f in m.factors for j in f.joints
                       if joint.get(f.poly, 0) < f.multiplicity})
    if involved:
        factors.append(Factor(remainder, 1, tuple(involved), None))
    else:
        constant *= remainder
    factors.sort(key=lambda f: _Ordered((f.poly is None, f.joints[::-1]), f.expr))
    return Determinant(tuple(range(setup.model.n)), constant, tuple(factors),
                       tuple(sorted(((e, 2 * k) for e, k in arch.items()),
                                    key=lambda t: str(t[0]))))
