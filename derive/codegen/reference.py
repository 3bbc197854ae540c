"""Reference values for the target self-test (``test_<name>.c``), computed at generation time.

Inputs come from a fixed-seed :class:`random.Random` (the same on every platform) and are
rounded to 6 decimals. Expression functions are evaluated from their *unsimplified* symbolic
outputs with mpmath at 30 digits; template functions (pivoted QR solves, SVDs, CLIK,
Newton) by the same algorithm as the emitted code, in mpmath at the same precision, on those
values (:mod:`.template_references`). Each value is rounded to a double once, at the end, so
the printed digits are the same on every machine: no numpy, BLAS or libm is involved, and no
emitted code is run.
"""
from __future__ import annotations

import math
import random
from dataclasses import dataclass

import mpmath
import sympy as sp

from derive.codegen import status
from derive.codegen.template_references import DPS, NoReference, decide, reference_of
from derive.codegen.unit import Array, ExprFunction, TemplateFunction, Unit
from derive.kinematics.numeric import Program, Reuse

SEED = 20261213
CASES = 3
MAX_MAGNITUDE = 1e3     # skip draws near a singularity (analytical Jacobians blow up there)


@dataclass(frozen=True)
class Case:
    inputs: dict[str, list[float]]
    expected: dict[str, list[list[float]]]     # function -> one flat list per output
    label: str = ""                            # a special case: what it exercises


def input_arrays(unit: Unit) -> dict[str, Array]:
    arrays: dict[str, Array] = {}
    for fn in unit.functions:
        for a in fn.inputs:
            if a.name in arrays and arrays[a.name].size != a.size:
                raise ValueError(f"input {a.name} has two sizes in one unit")
            arrays.setdefault(a.name, a)
    return arrays


def draw(arrays: dict[str, Array], rnd: random.Random) -> dict[str, list[float]]:
    out = {}
    for name, a in arrays.items():
        ranges = a.sample or ((-1.0, 1.0),) * a.size
        if a.by_value == "int":
            out[name] = [float(min(int(hi), math.floor(rnd.uniform(lo, hi + 1))))
                         for lo, hi in ranges]
        else:
            out[name] = [round(rnd.uniform(lo, hi), 6) for lo, hi in ranges]
    return out


def _real(v) -> mpmath.mpf:
    if isinstance(v, mpmath.mpc):
        if v.imag:
            raise NoReference("outside the real domain (a square root of a negative number)")
        v = v.real
    return mpmath.mpf(v)


def _add(program: Program, flat: list[sp.Expr], values: dict) -> list[int]:
    """:meth:`Program.add` of ``flat``, the parameters substituted only where compiling
    meets one. A baked unit's expressions hold no parameter (the geometry went in when the
    model was built), so they are compiled as they are first: the substitution would only
    walk every tree to give them back unchanged. Compiling fails on a symbol that is not an
    argument, and only then are the parameters substituted (a runtime-parameter unit)."""
    if not values.keys() & set(program.args):
        try:
            return program.add(flat)
        except ValueError:
            pass
    return program.add([e.xreplace(values) for e in flat])


class _Shared:
    """One program for every expression function of a unit, run through
    :class:`~derive.kinematics.numeric.Reuse`: the functions evaluated at one configuration
    share their subtrees in q, computed once (the same values as one program each)."""

    def __init__(self, unit: Unit) -> None:
        args: dict[sp.Symbol, None] = {}
        for f in unit.functions:
            if isinstance(f, ExprFunction):
                args.update(dict.fromkeys(s for a in f.inputs for s in a.symbols))
        self.program = Program([], list(args))
        self.index = {s: k for k, s in enumerate(self.program.args)}
        self.reuse = Reuse(self.program)


def _mp_evaluator(fn: ExprFunction, unit: Unit, shared: _Shared | None = None):
    """fn's outputs (flat lists of mpf; with a guard, its status last) from its unsimplified
    expressions; call inside ``mpmath.workdps(DPS)``. ``shared``: the unit's one program
    (:class:`_Shared`), made here when not given."""
    shared = shared or _Shared(unit)
    args = [shared.index[s] for a in fn.inputs for s in a.symbols]
    values = {p: v for p, v in unit.parameters.items()}
    flat = [sp.sympify(e) for _, M in fn.outputs for e in M]
    if fn.guard is not None:
        flat.append(sp.sympify(fn.guard))
    guard_tol = dict(fn.guard_tol)
    # one straight-line program over the unique subtrees, run in mpmath; nothing is
    # simplified (printing the expressions for lambdify cost seconds on a 7-joint arm)
    slots = _add(shared.program, flat, values)
    sizes = [a.size for a, _ in fn.outputs]

    def call(x: dict[str, list]) -> list[list]:
        xs = [v for a in fn.inputs for v in x[a.name]]
        vals = [_real(v) for v in shared.reuse.run(slots, dict(zip(args, xs)))]
        out, k = [], 0
        for n in sizes:
            out.append(vals[k:k + n])
            k += n
        if fn.guard is not None:
            # the emitted test is guard <= tol: SINGULAR
            if decide(vals[-1], guard_tol, f"{fn.name} guard"):
                return [[mpmath.mpf(0)] * n for n in sizes] + [[mpmath.mpf(status.SINGULAR)]]
            out.append([mpmath.mpf(status.OK)])
        return out
    return call


def unit_evaluator(unit: Unit):
    """``evaluate(name, x)``: the outputs of one function of ``unit`` (flat lists of mpf) at
    inputs ``x`` (name -> list of mpf); call it inside ``mpmath.workdps(DPS)``. Each
    expression is turned into an mpmath function once, and each (function, inputs) pair is
    evaluated once: the template references call the same Jacobian many times."""
    by_name = {f.name: f for f in unit.functions}
    exprs: dict[str, object] = {}
    memo: dict[tuple, list[list]] = {}
    shared = _Shared(unit)

    def evaluate(name: str, x: dict[str, list]) -> list[list]:
        fn = by_name[name]
        key = (name, tuple(v for a in fn.inputs for v in x[a.name]))
        if key in memo:
            return memo[key]
        if isinstance(fn, ExprFunction):
            if name not in exprs:
                exprs[name] = _mp_evaluator(fn, unit, shared)
            outs = exprs[name](x)
        else:
            outs = reference_of(fn)(fn, evaluate, x)
            if [len(o) for o in outs] != [a.size for a in fn.outputs]:
                raise ValueError(f"{name}: the reference returned outputs of sizes "
                                 f"{[len(o) for o in outs]}, not "
                                 f"{[a.size for a in fn.outputs]}")
        memo[key] = outs
        return outs
    return evaluate


NOISE = mpmath.mpf(10) ** (5 - DPS)
"""Below this magnitude a reference value is working-precision noise: an entry that is zero
in exact arithmetic evaluates to +-1e-32 or so, its digits set by the order of evaluation,
not by the robot. It is printed as 0.0, so the references do not depend on how the
evaluator happens to associate sums (the self-test's tolerance is absolute near zero)."""


def _rounded(outs: list[list]) -> list[list[float]]:
    return [[0.0 if abs(v) < NOISE else float(v) for v in o] for o in outs]


def _mp_inputs(inputs: dict[str, list[float]]) -> dict[str, list]:
    return {k: [mpmath.mpf(v) for v in vals] for k, vals in inputs.items()}


# template-function kinds whose status is a rank decision on the task Jacobian J_t (with
# lambda = 0 for dls, scheme 0 and the quaternion error for clik)
RANK_KINDS = ("inverse", "pinv", "nullspace", "dls", "manipulability", "clik")
RANK_BY_VALUE = {"lambda": 0.0, "scheme": 0.0, "orientation": 1.0}


def special_cases(unit: Unit, evaluate, rnd: random.Random) -> list[Case]:
    """The unit's :class:`SpecialCase` configurations with the functions they exercise:
    at an exact singularity, every rank-deciding function whose reference status is
    SINGULAR there (a rank ratio clear of the tolerance: see
    :func:`~.template_references.decide`); ``converges`` functions must be OK, or
    generation fails."""
    arrays = input_arrays(unit)
    by_name = {f.name: f for f in unit.functions}
    out = []
    for sc in unit.cases:
        inputs = draw(arrays, rnd)
        for name, entries in sc.inputs.items():
            for i, x in entries:
                inputs[name][i] = x
        expected = {}
        if sc.rank_singular:
            for name, x in RANK_BY_VALUE.items():
                if name in inputs:
                    inputs[name] = [x]
        x = _mp_inputs(inputs)
        with mpmath.workdps(DPS):
            if sc.rank_singular:
                for f in unit.functions:
                    if not isinstance(f, TemplateFunction):
                        continue
                    # closed chains: every function deciding the rank of K* (kstar_rcond
                    # returns 0 there)
                    kstar = f.context.get("rank") == "kstar"
                    if not (kstar or (f.returns == "int"
                                      and f.context.get("kind") in RANK_KINDS)):
                        continue
                    try:
                        got = _rounded(evaluate(f.name, x))
                    except (ZeroDivisionError, NoReference):
                        continue
                    if got[-1] == [float(status.SINGULAR)] or (
                            kstar and f.returns == "scalar" and got[-1] == [0.0]):
                        expected[f.name] = got
            for name in sc.converges:
                try:
                    got = _rounded(evaluate(name, x))
                except (ZeroDivisionError, NoReference) as e:
                    raise ValueError(f"{unit.name}: {name} has no reference at {sc.label}: "
                                     f"{e}") from None
                if got[-1] != [float(status.OK)]:
                    raise ValueError(f"{unit.name}: {name} returns status {got[-1][0]:g}, "
                                     f"not OK, at {sc.label}")
                expected[name] = got
        if expected:
            used = {a.name for name in expected for a in by_name[name].inputs}
            out.append(Case({k: v for k, v in inputs.items() if k in used}, expected,
                            sc.label))
    return out


def reference_cases(unit: Unit) -> list[Case]:
    for f in unit.functions:
        if isinstance(f, TemplateFunction):
            reference_of(f)                    # fail early on a macro without a reference
    evaluate = unit_evaluator(unit)
    arrays = input_arrays(unit)
    rnd = random.Random(SEED)
    cases: list[Case] = []
    for _ in range(50 * CASES):
        inputs = draw(arrays, rnd)
        x = _mp_inputs(inputs)
        try:
            with mpmath.workdps(DPS):
                expected = {f.name: _rounded(evaluate(f.name, x)) for f in unit.functions}
        except (ZeroDivisionError, NoReference):
            continue
        flat = [v for outs in expected.values() for o in outs for v in o]
        if all(math.isfinite(v) and abs(v) < MAX_MAGNITUDE for v in flat):
            cases.append(Case(inputs, expected))
        if len(cases) == CASES:
            return cases + special_cases(unit, evaluate, rnd)
    raise ValueError(f"{unit.name}: no configuration away from singularities for the "
                     "self-test")
